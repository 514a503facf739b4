"""Gmsh reference meshes for `cargo xtask gmsh` (dev-only).

Meshes a fixture's own surface (discrete surfaces read from its Medit
.mesh, one volume per region of its .json) with Gmsh's 3D Delaunay and the
fixture's sizing formula as a MathEval background field, with the given
optimisation, and writes a Medit .mesh. Prints the meshing seconds (Gmsh's
`generate(3)` alone) on stdout.

usage: gmsh_reference.py FIXTURE_DIR NAME {none,opt,netgen} OUT.mesh
"""
import json
import sys
import time

import gmsh

fixtures, name, optimize, out = sys.argv[1:5]
meta = json.load(open(f"{fixtures}/{name}.json"))
gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
gmsh.merge(f"{fixtures}/{name}.mesh")
for region in meta["regions"]:
    loops = [gmsh.model.geo.addSurfaceLoop(loop) for loop in region["loops"]]
    gmsh.model.geo.addVolume(loops)
gmsh.model.geo.synchronize()
field = gmsh.model.mesh.field.add("MathEval")
gmsh.model.mesh.field.setString(field, "F", meta["sizing"]["formula"])
gmsh.model.mesh.field.setAsBackgroundMesh(field)
gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay
gmsh.option.setNumber("Mesh.Optimize", 1 if optimize in ("opt", "netgen") else 0)
gmsh.option.setNumber("Mesh.OptimizeNetgen", 1 if optimize == "netgen" else 0)
start = time.perf_counter()
gmsh.model.mesh.generate(3)
print(f"{time.perf_counter() - start:.6f}")
gmsh.write(out)
gmsh.finalize()
