#!/usr/bin/env python3
"""DEV-ONLY check (not part of `cargo test`: CI has no Gmsh): has Gmsh (`pip install gmsh`) write
two meshes in the four MSH flavours cvdt-io reads (4.1 and 2.2, ASCII and binary) and checks, with
`cargo run -p cvdt-io --example msh_same`, that every flavour reads as the same mesh as the 4.1
ASCII file (exactly, but for the last bit of coordinates between ASCII and binary). The meshes: a unit box meshed by Gmsh with physical groups (volume 7, surfaces 3 and
4), and fixtures/paper1_cube_gmsh_volume.mesh opened by Gmsh (no physical groups: refs are the
elementary entity tags). Run from the repository root; exit status 0 when all read the same."""

import os
import subprocess
import sys
import tempfile

import gmsh

FLAVOURS = [("a41", 4.1, 0), ("b41", 4.1, 1), ("a22", 2.2, 0), ("b22", 2.2, 1)]


def write_flavours(out, stem):
    paths = []
    for name, version, binary in FLAVOURS:
        gmsh.option.setNumber("Mesh.MshFileVersion", version)
        gmsh.option.setNumber("Mesh.Binary", binary)
        path = os.path.join(out, f"{stem}_{name}.msh")
        gmsh.write(path)
        paths.append(path)
    return paths


def main() -> int:
    out = tempfile.mkdtemp(prefix="cvdt-gmsh-msh-")
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("box")
    gmsh.model.occ.addBox(0, 0, 0, 1, 1, 1)
    gmsh.model.occ.synchronize()
    gmsh.model.addPhysicalGroup(3, [1], 7)
    gmsh.model.addPhysicalGroup(2, [1, 2, 3], 3)
    gmsh.model.addPhysicalGroup(2, [4, 5, 6], 4)
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.3)
    gmsh.model.mesh.generate(3)
    groups = [write_flavours(out, "box")]
    gmsh.clear()
    gmsh.open("fixtures/paper1_cube_gmsh_volume.mesh")
    groups.append(write_flavours(out, "paper1"))
    gmsh.finalize()

    # Exactly the same within ASCII and within binary; across them, Gmsh's 16-digit ASCII
    # coordinates may differ from the binary doubles in the last bit.
    failures = 0
    for a41, b41, a22, b22 in groups:
        for tolerance, paths in [("0", [a41, a22]), ("0", [b41, b22]), ("1e-15", [a41, b41])]:
            run = subprocess.run(
                ["cargo", "run", "-q", "--release", "-p", "cvdt-io", "--example", "msh_same", "--",
                 "--tolerance", tolerance, *paths],
                capture_output=True, text=True,
            )
            print(run.stdout, end="")
            print(run.stderr, end="", file=sys.stderr)
            failures += run.returncode != 0
    print("all flavours read the same" if failures == 0 else f"{failures} comparison(s) differ")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
