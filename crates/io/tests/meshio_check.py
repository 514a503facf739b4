#!/usr/bin/env python3
"""DEV-ONLY check (not part of `cargo test`): writes the sample meshes of cvdt-io with
`cargo run -p cvdt-io --example write_samples` and loads each with meshio (`pip install meshio`),
checking point/cell counts, cell data and region tags. Exit status 0 when every file loads."""

import json
import subprocess
import sys
import tempfile

import meshio
import numpy as np


def main() -> int:
    out = tempfile.mkdtemp(prefix="cvdt-io-samples-")
    run = subprocess.run(
        ["cargo", "run", "-q", "-p", "cvdt-io", "--example", "write_samples", "--", out],
        check=True, capture_output=True, text=True,
    )
    want = json.loads(run.stdout)
    failures = 0

    def check(name, ok, what):
        nonlocal failures
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {what}")
        failures += not ok

    for ext in ["msh", "vtu", "mesh"]:
        path = f"{out}/cube.{ext}"
        try:
            m = meshio.read(path)
        except Exception as e:  # noqa: BLE001 - report any loader failure
            check(ext, False, f"meshio.read raised {e!r}")
            continue
        cells = {}
        for c in m.cells:
            cells[c.type] = cells.get(c.type, 0) + len(c.data)
        check(ext, len(m.points) == want["points"], f"{len(m.points)} points")
        check(ext, cells.get("tetra", 0) == want["tets"], f"cells {cells}")
        if ext == "vtu":
            q = np.ravel(m.cell_data["quality"][0])
            check(ext, np.allclose(q, 0.5 + np.arange(want["tets"]) / 100), f"quality array {q}")
            region = np.ravel(m.cell_data["region"][0])
            check(ext, sorted(set(region.tolist())) == [1, 2], f"region array {region}")
            check(ext, np.allclose(np.ravel(m.point_data["H"]), 0.1 + m.points[:, 0]), "H point array")
        if ext == "msh":
            check(ext, cells.get("triangle", 0) == want["triangles"], "boundary triangles")
            tags = {}
            for c, d in zip(m.cells, m.cell_data["gmsh:physical"]):
                tags.setdefault(c.type, set()).update(np.ravel(d).tolist())
            check(ext, tags == {"tetra": {1, 2}, "triangle": {1, 3}}, f"physical tags {tags}")
            check(ext, set(m.field_data) >= {"region_1", "region_2", "surface_1", "surface_3"}, f"names {sorted(m.field_data)}")
        if ext == "mesh":
            check(ext, cells.get("triangle", 0) == want["triangles"], "boundary triangles")
            check(ext, np.array_equal(m.points, meshio.read(f"{out}/cube.msh").points), "same points as .msh")
    stl = meshio.read(f"{out}/cube.stl")
    check("stl", sum(len(c.data) for c in stl.cells) == want["triangles"], "triangles")
    print(f"files in {out}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
