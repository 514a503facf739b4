//! Surface validation (closed, manifold, oriented, no self-intersection),
//! boundary recovery by Steiner points on the surface (Du–Wang 2003 §2.1),
//! and region classification.

pub mod folds;
pub mod recover;
pub mod refine_surface;
pub mod regions;
pub mod surface;

pub use folds::{count_folds, face_patches, open_folds};
pub use recover::{recover, OnSurface, Recovered, RecoveryError, RecoveryOptions};
pub use refine_surface::{refine_surface, RefineSurfaceError, RefinedSurface, SurfaceRefineOptions};
pub use regions::{classify_regions, RegionReport};
