//! Mesh readers and writers: Medit .mesh/.sol, STL, VTK .vtu, TetGen .node/.ele, Gmsh .msh.
