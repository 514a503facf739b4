//! Delaunay kernel: spatial sort (BRIO + Hilbert), point location, incremental (constrained) Bowyer–Watson insertion.
