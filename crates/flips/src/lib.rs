//! Local optimisation (Du–Wang 2003 §5): 2-3, 3-2 and 4-4 flips that raise the worst quality, and constrained Laplacian smoothing for the LOCAL baseline.
