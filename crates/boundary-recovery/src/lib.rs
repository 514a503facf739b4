//! Surface validation (closed, manifold, oriented, no self-intersection), boundary recovery by flips and Steiner points (Du–Wang 2003 §2.1), region classification.

pub mod surface;
