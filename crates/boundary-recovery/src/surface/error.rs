//! The typed defects surface validation reports, one variant per defect,
//! each naming the first place it was found (triangle ids, vertex ids and
//! coordinates). Ids are 0-based indices into the input arrays.

use cvdt_predicates::CoordinateError;

/// A point, for messages.
pub type Xyz = [f64; 3];

/// A triangle named in an error: its id, vertices and their coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct TrianglePlace {
    /// The triangle id.
    pub triangle: usize,
    /// Its vertex ids.
    pub verts: [u32; 3],
    /// Their coordinates.
    pub coords: [Xyz; 3],
}

/// Why an input surface was rejected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SurfaceError {
    /// `tri_refs` does not have one entry per triangle.
    #[error("{refs} surface references for {triangles} triangles")]
    RefCount {
        /// Number of triangles.
        triangles: usize,
        /// Number of references.
        refs: usize,
    },
    /// No triangles at all.
    #[error("the surface has no triangles")]
    Empty,
    /// A NaN, infinite or out-of-range coordinate.
    #[error(transparent)]
    Coordinate(#[from] CoordinateError),
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but there are only {num_points} vertices")]
    IndexOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The bad vertex index.
        vertex: u32,
        /// Number of points.
        num_points: usize,
    },
    /// A triangle with a repeated vertex or three exactly collinear vertices.
    #[error("triangle {triangle} {verts:?} has zero area (vertices {coords:?} are collinear)")]
    ZeroArea {
        /// The triangle.
        triangle: usize,
        /// Its vertices.
        verts: [u32; 3],
        /// Their coordinates.
        coords: [Xyz; 3],
    },
    /// Two vertices used by triangles have exactly the same coordinates
    /// (an unwelded seam, typical of STL exports), and the surface is open
    /// or non-manifold (reported instead of the open edge it causes).
    #[error("vertices {first} and {second} are at the same point {coords:?} (used by triangles {first_triangle} and {second_triangle}): weld them")]
    DuplicateVertex {
        /// The smaller vertex id.
        first: u32,
        /// The other one.
        second: u32,
        /// Their coordinates.
        coords: Xyz,
        /// A triangle using `first`.
        first_triangle: usize,
        /// A triangle using `second`.
        second_triangle: usize,
    },
    /// Two triangles with the same vertex set.
    #[error("triangles {first} and {second} have the same vertices {verts:?}")]
    DuplicateTriangle {
        /// The earlier triangle.
        first: usize,
        /// The later one.
        second: usize,
        /// Their (sorted) vertices.
        verts: [u32; 3],
    },
    /// An edge with only one triangle: the surface is not closed.
    #[error("edge {edge:?} (at {coords:?}) belongs only to triangle {triangle}: the surface is open")]
    OpenEdge {
        /// The edge's vertices.
        edge: [u32; 2],
        /// Their coordinates.
        coords: [Xyz; 2],
        /// Its only triangle.
        triangle: usize,
    },
    /// An edge with three or more triangles.
    #[error("edge {edge:?} (at {coords:?}) is shared by {} triangles {triangles:?}: the surface is not manifold", triangles.len())]
    NonManifoldEdge {
        /// The edge's vertices.
        edge: [u32; 2],
        /// Their coordinates.
        coords: [Xyz; 2],
        /// All its triangles.
        triangles: Vec<usize>,
    },
    /// Both triangles of an edge traverse it in the same direction.
    #[error("triangles {first} and {second} both traverse edge {edge:?} (at {coords:?}) from {} to {}: inconsistent orientation (flip one of them)", edge[0], edge[1])]
    InconsistentOrientation {
        /// The directed edge both traverse.
        edge: [u32; 2],
        /// Its coordinates.
        coords: [Xyz; 2],
        /// The first triangle.
        first: usize,
        /// The second triangle.
        second: usize,
    },
    /// The triangles around a vertex form several fans (a bow tie).
    #[error("vertex {vertex} at {coord:?} is non-manifold: its triangles form {fans} separate fans (triangle {triangle} is in the second)")]
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
        /// Its coordinates.
        coord: Xyz,
        /// Number of fans.
        fans: usize,
        /// A triangle of a fan other than the first.
        triangle: usize,
    },
    /// Two triangles of one shell meet away from their shared vertices.
    #[error("triangles {first} {:?} at {:?} and {second} {:?} at {:?} of shell {shell} intersect", at[0].verts, at[0].coords, at[1].verts, at[1].coords)]
    SelfIntersection {
        /// The shell.
        shell: u32,
        /// The first triangle.
        first: usize,
        /// The second triangle.
        second: usize,
        /// Both triangles' vertices and coordinates.
        at: Box<[TrianglePlace; 2]>,
    },
    /// Two different shells meet.
    #[error("shells {first_shell} and {second_shell} intersect: triangle {first} {:?} at {:?} meets triangle {second} {:?} at {:?}", at[0].verts, at[0].coords, at[1].verts, at[1].coords)]
    ShellsIntersect {
        /// The first shell.
        first_shell: u32,
        /// The second shell.
        second_shell: u32,
        /// A triangle of the first shell.
        first: usize,
        /// A triangle of the second shell.
        second: usize,
        /// Both triangles' vertices and coordinates.
        at: Box<[TrianglePlace; 2]>,
    },
    /// An outermost shell encloses negative volume: its normals point inwards.
    #[error("outermost shell {shell} (triangle {triangle} and {count} others) encloses negative volume {volume:e}: its triangles point inwards; reverse the orientation of all its triangles")]
    InvertedOuterShell {
        /// The shell.
        shell: u32,
        /// Its first triangle.
        triangle: usize,
        /// Number of other triangles.
        count: usize,
        /// Its signed volume.
        volume: f64,
    },
    /// A cavity (inward shell) directly inside another cavity.
    #[error("shell {shell} (triangle {triangle}) is inward-oriented (a cavity) but lies inside shell {parent}, which is also a cavity: reverse the orientation of one of them")]
    CavityInCavity {
        /// The inner shell.
        shell: u32,
        /// Its first triangle.
        triangle: usize,
        /// The enclosing cavity shell.
        parent: u32,
    },
    /// Exact point-in-shell classification found no usable query point (every
    /// vertex of the inner shell was degenerate with respect to the outer one).
    #[error(
        "could not decide whether shell {inner} lies inside shell {outer}: every vertex of it is degenerate"
    )]
    UndecidedNesting {
        /// The shell being classified.
        inner: u32,
        /// The candidate enclosing shell.
        outer: u32,
    },
}
