//! Tetrahedron quality (Q = 2√6 ρ/h_max, dihedral angles) and per-stage statistics in the layout of Du–Wang 2003 Tables I–III.
