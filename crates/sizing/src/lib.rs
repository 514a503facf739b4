//! Sizing fields H(p): constant, analytic (RON), control-space interpolation
//! of surface sizes (Du–Wang 2003 §2.1), and the Lloyd density
//! rho = H^-5 (§4.1).
//!
//! * [`SizingField`] is what the meshing stages query: `H` at a point (and
//!   its gradient), from `&self`, so it can be shared between threads. The
//!   control-space variant takes a per-caller point-location hint
//!   ([`SizingField::eval_hinted`]).
//! * [`Field`] is an analytic expression tree ([`Field::Ramp`] by distance to
//!   a [`Primitive`], [`Field::Min`], [`Field::Max`], [`Field::Scale`], ...)
//!   read from RON.
//! * [`ControlSpace`] is the paper's control space: the sizes `H_B` given at
//!   the boundary vertices, interpolated linearly (barycentrically) over the
//!   boundary tetrahedralization. Outside the mesh the value is clamped to the
//!   nearest hull face.
//! * [`interpolate_on_triangle`] / [`interpolate_on_segment`] give a Steiner
//!   point the size of the input triangle or edge it lies on.
//! * [`Graded`] limits the growth of any field to `g` per unit length
//!   (`min(H, E)` with `E` the largest `g`-Lipschitz function below `H`).
//! * [`limit_gradation`] optionally bounds `|H_i - H_j| <= g |x_i - x_j|` on a
//!   mesh graph.
//! * [`density`] is the Lloyd density `H^-exponent`, exponent 5 by default.
//! * [`SizingSpec`] is the serde form used in `.ron` case files.
//!
//! # The paper's three cases in RON
//!
//! These are exact transcriptions of the formulas in `fixtures/*.json`
//! (tested point by point against the formulas written in Rust); they are also
//! available as constants in [`examples`].
//!
//! Paper 1 (cube graded from the edge `x = y = 0`),
//! `min(0.12, 0.019 + 0.19 sqrt(x² + y²))`:
//!
//! ```ron
//! Ramp(
//!     from: Line(point: (0.0, 0.0, 0.0), direction: (0.0, 0.0, 1.0)),
//!     h_min: 0.019,
//!     slope: 0.19,
//!     h_max: 0.12,
//! )
//! ```
//!
//! Paper 2 (three fused tubes), `0.082 (0.85 + 0.3 min(|p|, 1))`:
//!
//! ```ron
//! Scale(0.082, Ramp(
//!     from: Point((0.0, 0.0, 0.0)),
//!     h_min: 0.85,
//!     slope: 0.3,
//!     d_max: 1.0,
//! ))
//! ```
//!
//! Paper 3 (nine spherical inclusions of radius 0.08),
//! `min(0.1, 0.02 + 0.9 min_i | |p - c_i| - 0.08 |)`:
//!
//! ```ron
//! Ramp(
//!     from: Union([
//!         Sphere(centre: (0.5, 0.5, 0.5), radius: 0.08),
//!         Sphere(centre: (0.25, 0.25, 0.25), radius: 0.08),
//!         Sphere(centre: (0.25, 0.25, 0.75), radius: 0.08),
//!         Sphere(centre: (0.25, 0.75, 0.25), radius: 0.08),
//!         Sphere(centre: (0.25, 0.75, 0.75), radius: 0.08),
//!         Sphere(centre: (0.75, 0.25, 0.25), radius: 0.08),
//!         Sphere(centre: (0.75, 0.25, 0.75), radius: 0.08),
//!         Sphere(centre: (0.75, 0.75, 0.25), radius: 0.08),
//!         Sphere(centre: (0.75, 0.75, 0.75), radius: 0.08),
//!     ]),
//!     h_min: 0.02,
//!     slope: 0.9,
//!     h_max: 0.1,
//! )
//! ```
//!
//! In a case file the field sits inside a [`SizingSpec`]:
//! `sizing: Analytic(Ramp(from: Point((0, 0, 0)), h_min: 0.05, slope: 0.2))`,
//! `sizing: Constant(0.11)` or `sizing: PerVertex("paper1_cube.sol")`.

mod control;
pub mod examples;
mod fast;
mod field;
mod gradation;
mod graded;
mod interp;

pub use control::ControlSpace;
pub use field::{Field, Primitive};
pub use gradation::{limit_gradation, limit_gradation_on_mesh, mesh_edges};
pub use graded::Graded;
pub use interp::{closest_point_on_triangle, interpolate_on_segment, interpolate_on_triangle};

use cvdt_tetmesh::TetId;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Errors of this crate: bad field descriptions and bad per-vertex data.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SizingError {
    /// The RON text does not describe a field or spec.
    #[error("cannot read sizing field: {0}")]
    Ron(String),
    /// A field with out-of-range parameters.
    #[error("invalid sizing field: {0}")]
    InvalidField(String),
    /// Per-vertex values whose count is not the number of points.
    #[error("expected {expected} per-vertex sizes, got {got}")]
    ValueCount {
        /// Number of mesh points.
        expected: usize,
        /// Number of values given.
        got: usize,
    },
    /// A per-vertex size that is not finite and positive.
    #[error("vertex {vertex} has size {value}, expected a finite positive number")]
    BadValue {
        /// The vertex.
        vertex: u32,
        /// Its value.
        value: f64,
    },
    /// A control-space mesh without a single finite tetrahedron.
    #[error("the control-space mesh has no finite tetrahedron")]
    NoTetrahedra,
    /// A control-space mesh with a missing neighbour (not closed by the
    /// vertex at infinity).
    #[error("control-space tetrahedron {tet} lacks a neighbour: the mesh must be closed by the vertex at infinity")]
    NotClosed {
        /// The tetrahedron.
        tet: u32,
    },
    /// A graph edge naming a vertex that does not exist.
    #[error("edge {edge} names vertex {vertex}, but there are {points} points")]
    BadEdge {
        /// Index of the edge.
        edge: usize,
        /// The bad vertex.
        vertex: u32,
        /// Number of points.
        points: usize,
    },
    /// A gradation bound that is not finite and non-negative.
    #[error("gradation bound {0} must be finite and >= 0")]
    BadGradation(f64),
}

/// The Lloyd density exponent of Du–Wang 2003 §4.1: `rho = H^-5`.
pub const DEFAULT_DENSITY_EXPONENT: f64 = 5.0;

/// The Lloyd density `rho = h^-exponent` (§4.1 uses exponent 5 in 3D, so
/// that the CVT's cell diameters follow `h`). Exponent 5 takes a fast path.
#[inline]
pub fn density(h: f64, exponent: f64) -> f64 {
    if exponent == DEFAULT_DENSITY_EXPONENT {
        let h2 = h * h;
        1.0 / (h2 * h2 * h)
    } else {
        h.powf(-exponent)
    }
}

/// Configurable density (serde; default exponent
/// [`DEFAULT_DENSITY_EXPONENT`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Density {
    /// `rho = H^-exponent`.
    pub exponent: f64,
}

impl Default for Density {
    fn default() -> Self {
        Density {
            exponent: DEFAULT_DENSITY_EXPONENT,
        }
    }
}

impl Density {
    /// `rho` for size `h`.
    #[inline]
    pub fn of(&self, h: f64) -> f64 {
        density(h, self.exponent)
    }
}

/// A sizing field `H(p)`, evaluated from `&self` (thread-safe).
// Built once per run and shared by reference: the size gap is harmless.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum SizingField {
    /// The same size everywhere.
    Constant(f64),
    /// A closed-form field.
    Analytic(Analytic),
    /// Linear interpolation of per-vertex sizes over a tetrahedral mesh.
    Control(ControlSpace),
    /// Another field with its growth limited ([`Graded`]).
    Graded(Box<Graded>),
}

impl From<Field> for SizingField {
    fn from(f: Field) -> Self {
        SizingField::Analytic(Analytic::new(f))
    }
}

/// A closed-form [`Field`] prepared for evaluation at many points:
/// [`Analytic::eval`] is [`Field::eval`] bit for bit, faster on ramps by
/// the distance to a union of many spheres or points (a grid lists the few
/// parts that can change `H` near each point).
#[derive(Clone, Debug)]
pub struct Analytic {
    field: Field,
    fast: fast::Compiled,
}

impl Analytic {
    /// Prepare `field` (cost: per large union, a grid of at most 48^3
    /// cells, each sphere or point tested in the cells of its reach).
    pub fn new(field: Field) -> Analytic {
        let fast = fast::Compiled::new(&field);
        Analytic { field, fast }
    }

    /// The field.
    pub fn field(&self) -> &Field {
        &self.field
    }

    /// `H(p)`: [`Field::eval`], bit for bit.
    #[inline]
    pub fn eval(&self, p: DVec3) -> f64 {
        self.fast.eval(p)
    }
}

impl From<ControlSpace> for SizingField {
    fn from(c: ControlSpace) -> Self {
        SizingField::Control(c)
    }
}

impl SizingField {
    /// `H(p)`. For a control space the walk starts from a built-in start
    /// grid; use [`SizingField::eval_hinted`] in loops over nearby points.
    pub fn eval(&self, p: DVec3) -> f64 {
        let mut hint = TetId::NONE;
        self.eval_hinted(p, &mut hint)
    }

    /// `H(p)`, starting point location at `hint` (any value, including
    /// [`TetId::NONE`]) and leaving there the tetrahedron found. Analytic
    /// fields ignore the hint.
    pub fn eval_hinted(&self, p: DVec3, hint: &mut TetId) -> f64 {
        match self {
            SizingField::Constant(h) => *h,
            SizingField::Analytic(f) => f.eval(p),
            SizingField::Control(c) => c.eval_hinted(p, hint),
            SizingField::Graded(g) => g.eval_hinted(p, hint),
        }
    }

    /// `H(p)` and its gradient (piecewise constant for a control space; a
    /// one-sided derivative on kinks).
    pub fn eval_with_gradient(&self, p: DVec3, hint: &mut TetId) -> (f64, DVec3) {
        match self {
            SizingField::Constant(h) => (*h, DVec3::ZERO),
            SizingField::Analytic(f) => f.field.eval_with_gradient(p),
            SizingField::Control(c) => c.eval_with_gradient(p, hint),
            SizingField::Graded(g) => g.eval_with_gradient(p, hint),
        }
    }

    /// The gradient of `H` at `p`.
    pub fn gradient(&self, p: DVec3) -> DVec3 {
        let mut hint = TetId::NONE;
        self.eval_with_gradient(p, &mut hint).1
    }

    /// An upper bound of the field's Lipschitz constant for the closed
    /// forms (0 for a constant, [`Field::lipschitz_bound`] for an analytic
    /// field); `None` for the others, which it would cost a pass over their
    /// values to bound.
    pub fn lipschitz_bound(&self) -> Option<f64> {
        match self {
            SizingField::Constant(_) => Some(0.0),
            SizingField::Analytic(f) => Some(f.field.lipschitz_bound()),
            SizingField::Control(_) | SizingField::Graded(_) => None,
        }
    }
}

/// How a case file gives the sizes (serde, e.g. RON
/// `sizing: Analytic(Min([...]))`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SizingSpec {
    /// A uniform size.
    Constant(f64),
    /// A closed-form [`Field`].
    Analytic(Field),
    /// Per-surface-vertex sizes in a Medit `.sol` file (path relative to the
    /// case file); the reader lives in `cvdt-io`, the interpolation in
    /// [`ControlSpace`].
    PerVertex(PathBuf),
    /// Per-surface-vertex sizes written inline, in surface vertex order.
    Values(Vec<f64>),
}

impl SizingSpec {
    /// Parse a spec from RON text and [`validate`](SizingSpec::validate) it.
    pub fn from_ron(text: &str) -> Result<SizingSpec, SizingError> {
        let s: SizingSpec = ron::from_str(text).map_err(|e| SizingError::Ron(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Check sizes are finite and positive and fields well-formed.
    pub fn validate(&self) -> Result<(), SizingError> {
        match self {
            SizingSpec::Constant(h) => Field::Constant(*h).validate(),
            SizingSpec::Analytic(f) => f.validate(),
            SizingSpec::PerVertex(_) => Ok(()),
            SizingSpec::Values(vs) => check_values(vs),
        }
    }

    /// The field for the closed-form variants; `None` for per-vertex sizes,
    /// which need the boundary mesh ([`ControlSpace::new`]).
    pub fn closed_form(&self) -> Option<SizingField> {
        match self {
            SizingSpec::Constant(h) => Some(SizingField::Constant(*h)),
            SizingSpec::Analytic(f) => Some(SizingField::from(f.clone())),
            SizingSpec::PerVertex(_) | SizingSpec::Values(_) => None,
        }
    }

    /// Sizes `H_B` at the surface `points`: sampled from a closed-form field,
    /// or the inline values (checked against the point count). `None` for
    /// [`SizingSpec::PerVertex`], whose file the caller reads.
    pub fn surface_values(&self, points: &[DVec3]) -> Option<Result<Vec<f64>, SizingError>> {
        match self {
            SizingSpec::Constant(h) => Some(Ok(vec![*h; points.len()])),
            SizingSpec::Analytic(f) => Some(Ok(points.iter().map(|&p| f.eval(p)).collect())),
            SizingSpec::PerVertex(_) => None,
            SizingSpec::Values(vs) => Some(if vs.len() == points.len() {
                Ok(vs.clone())
            } else {
                Err(SizingError::ValueCount {
                    expected: points.len(),
                    got: vs.len(),
                })
            }),
        }
    }
}

/// Every value finite and positive.
pub(crate) fn check_values(values: &[f64]) -> Result<(), SizingError> {
    match values.iter().position(|h| !(h.is_finite() && *h > 0.0)) {
        Some(i) => Err(SizingError::BadValue {
            vertex: i as u32,
            value: values[i],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_is_h_to_the_minus_exponent() {
        for h in [0.01, 0.1, 0.5, 1.0, 3.0] {
            let d = density(h, DEFAULT_DENSITY_EXPONENT);
            assert!((d - h.powf(-5.0)).abs() <= 1e-14 * d);
            assert_eq!(Density::default().of(h), d);
            assert!((density(h, 3.0) - 1.0 / (h * h * h)).abs() <= 1e-14 * density(h, 3.0));
        }
        let d: Density = ron::from_str("(exponent: 3.0)").unwrap();
        assert_eq!(d.exponent, 3.0);
        let d: Density = ron::from_str("()").unwrap();
        assert_eq!(d, Density::default());
    }

    #[test]
    fn specs_parse_from_case_file_syntax() {
        let s = SizingSpec::from_ron("Constant(0.11)").unwrap();
        assert_eq!(s.closed_form().unwrap().eval(DVec3::ONE), 0.11);
        let s = SizingSpec::from_ron(
            "Analytic(Min([Constant(0.3), Ramp(from: Point((0, 0, 0)), h_min: 0.1, slope: 1)]))",
        )
        .unwrap();
        let f = s.closed_form().unwrap();
        assert_eq!(f.eval(DVec3::new(0.1, 0.0, 0.0)), 0.1 + 0.1);
        assert_eq!(f.eval(DVec3::new(5.0, 0.0, 0.0)), 0.3);
        let pts = [DVec3::ZERO, DVec3::X];
        assert_eq!(s.surface_values(&pts).unwrap().unwrap(), vec![0.1, 0.3]);
        let s = SizingSpec::from_ron("PerVertex(\"paper1_cube.sol\")").unwrap();
        assert_eq!(s, SizingSpec::PerVertex("paper1_cube.sol".into()));
        assert!(s.closed_form().is_none() && s.surface_values(&pts).is_none());
        let s = SizingSpec::from_ron("Values([0.1, 0.2])").unwrap();
        assert_eq!(s.surface_values(&pts).unwrap().unwrap(), vec![0.1, 0.2]);
        assert_eq!(
            s.surface_values(&pts[..1]).unwrap(),
            Err(SizingError::ValueCount { expected: 1, got: 2 })
        );
        assert_eq!(
            SizingSpec::from_ron("Values([0.1, -0.2])"),
            Err(SizingError::BadValue {
                vertex: 1,
                value: -0.2
            })
        );
        assert!(matches!(
            SizingSpec::from_ron("Constant(0)"),
            Err(SizingError::InvalidField(_))
        ));
        // A struct around the spec, as in a case file.
        #[derive(Deserialize)]
        struct Case {
            sizing: SizingSpec,
        }
        let c: Case = ron::from_str(&format!("(sizing: Analytic({}))", examples::PAPER1_CUBE)).unwrap();
        assert!(matches!(c.sizing, SizingSpec::Analytic(Field::Ramp { .. })));
    }

    #[test]
    fn every_variant_answers_through_sizing_field() {
        let f = Field::from_ron(examples::PAPER2_CYLINDERS).unwrap();
        let p = DVec3::new(0.3, -0.2, 0.1);
        let analytic = SizingField::from(f.clone());
        assert_eq!(analytic.eval(p), f.eval(p));
        assert_eq!(analytic.gradient(p), f.gradient(p));
        // A control space sampled from a linear field reproduces it.
        let pts: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64))
            .collect();
        let (mesh, _) = cvdt_delaunay3d::Delaunay::from_points(&pts).unwrap();
        let lin = Field::Linear {
            at: [0.0; 3],
            value: 1.0,
            gradient: [0.1, 0.2, 0.3],
        };
        let cs = ControlSpace::sample(mesh, |q| lin.eval(q)).unwrap();
        let control = SizingField::from(cs);
        let mut hint = TetId::NONE;
        let q = DVec3::new(0.2, 0.7, 0.4);
        assert!((control.eval_hinted(q, &mut hint) - lin.eval(q)).abs() < 1e-14);
        assert_ne!(hint, TetId::NONE);
        assert!((control.gradient(q) - DVec3::new(0.1, 0.2, 0.3)).length() < 1e-12);
    }

    #[test]
    fn constant_field_has_zero_gradient() {
        let f = SizingField::Constant(0.2);
        assert_eq!(f.eval(DVec3::new(1.0, 2.0, 3.0)), 0.2);
        assert_eq!(f.gradient(DVec3::ONE), DVec3::ZERO);
    }
}
