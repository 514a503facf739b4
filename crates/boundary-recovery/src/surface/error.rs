//! The typed defects surface validation reports, one variant per defect,
//! each naming the first place it was found (triangle ids, vertex ids and
//! coordinates). Ids are 0-based indices into the input arrays; the
//! messages name them through [`Names`], by default ([`Ids`], the `Display`)
//! as those ids, or as the surface's file numbers them (faces and lines of
//! an OBJ or OFF file whose polygons were split into triangles, vertices
//! from 1).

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
#[derive(Clone, Debug, PartialEq)]
pub enum SurfaceError {
    /// `tri_refs` does not have one entry per triangle.
    RefCount {
        /// Number of triangles.
        triangles: usize,
        /// Number of references.
        refs: usize,
    },
    /// No triangles at all.
    Empty,
    /// A NaN, infinite or out-of-range coordinate.
    Coordinate(CoordinateError),
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The bad vertex index.
        vertex: u32,
        /// Number of points.
        num_points: usize,
    },
    /// A triangle with a repeated vertex or three exactly collinear vertices.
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
    /// The surface is open (`defect`, an open edge) and two of its vertices
    /// are within a tiny fraction of its bounding box of each other: most
    /// likely copies of one vertex that differ by rounding (an STL seam
    /// exported with float noise), which only exact welding would have
    /// closed.
    NearDuplicateVertices {
        /// The open edge found.
        defect: Box<SurfaceError>,
        /// The smaller vertex id of the closest such pair (preferring one at
        /// the open edge).
        first: u32,
        /// The other one.
        second: u32,
        /// Their coordinates.
        coords: [Xyz; 2],
        /// Their distance.
        distance: f64,
        /// Pairs closer than the tolerance in all.
        pairs: usize,
        /// The tolerance: [`super::NEAR_DUPLICATE_TOLERANCE`] times the bounding
        /// box diagonal.
        tolerance: f64,
    },
    /// Two triangles with the same vertex set.
    DuplicateTriangle {
        /// The earlier triangle.
        first: usize,
        /// The later one.
        second: usize,
        /// Their (sorted) vertices.
        verts: [u32; 3],
    },
    /// An edge with only one triangle: the surface is not closed.
    OpenEdge {
        /// The edge's vertices.
        edge: [u32; 2],
        /// Their coordinates.
        coords: [Xyz; 2],
        /// Its only triangle.
        triangle: usize,
    },
    /// An edge with three or more triangles.
    NonManifoldEdge {
        /// The edge's vertices.
        edge: [u32; 2],
        /// Their coordinates.
        coords: [Xyz; 2],
        /// All its triangles.
        triangles: Vec<usize>,
    },
    /// Both triangles of an edge traverse it in the same direction.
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
    CavityInCavity {
        /// The inner shell.
        shell: u32,
        /// Its first triangle.
        triangle: usize,
        /// The enclosing cavity shell.
        parent: u32,
    },
    /// A volume hole point of a PLC lies on the surface
    /// ([`super::orient_plc`]).
    HoleOnSurface {
        /// The hole point (0-based, in the file's order).
        hole: usize,
        /// Its coordinates.
        at: Xyz,
        /// A triangle it lies in.
        triangle: usize,
    },
    /// A volume hole point of a PLC lies inside an outermost shell and in no
    /// shell within it: it would remove the whole region that shell bounds.
    HoleInOuterRegion {
        /// The hole point (0-based).
        hole: usize,
        /// Its coordinates.
        at: Xyz,
        /// The outermost shell.
        shell: u32,
        /// Its first triangle.
        triangle: usize,
    },
    /// Two volume hole points of a PLC make a shell and the shell directly
    /// around it both cavities.
    NestedHoles {
        /// The hole point in the inner shell (0-based).
        hole: usize,
        /// The hole point in the outer one.
        outer_hole: usize,
        /// The inner shell.
        shell: u32,
        /// The outer shell.
        parent: u32,
        /// The inner shell's first triangle.
        triangle: usize,
        /// The outer shell's first triangle.
        parent_triangle: usize,
    },
    /// Exact point-in-shell classification found no usable query point (every
    /// vertex of the inner shell was degenerate with respect to the outer one).
    UndecidedNesting {
        /// The shell being classified.
        inner: u32,
        /// The candidate enclosing shell.
        outer: u32,
    },
}

/// How messages name the input's triangles and vertices (given by their
/// 0-based ids in the input arrays).
pub trait Names {
    /// Triangle `t`, e.g. `triangle 4` or `face 3 (line 9)`.
    fn triangle(&self, t: usize) -> String;
    /// The number of vertex `v` in messages.
    fn vertex(&self, v: u32) -> u64;
    /// Two triangles: `face 3 (line 9) and face 5 (line 11)`, or `two
    /// triangles of face 3 (line 9)` when both are parts of one face.
    fn pair(&self, a: usize, b: usize) -> String {
        let (x, y) = (self.triangle(a), self.triangle(b));
        if x == y {
            format!("two triangles of {x}")
        } else {
            format!("{x} and {y}")
        }
    }
    /// Several triangles, as a list in brackets.
    fn list(&self, ts: &[usize]) -> String {
        let names: Vec<String> = ts.iter().map(|&t| self.triangle(t)).collect();
        format!("[{}]", names.join(", "))
    }
}

/// Triangles and vertices named by their 0-based ids (the `Display` of
/// [`SurfaceError`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Ids;

impl Names for Ids {
    fn triangle(&self, t: usize) -> String {
        format!("triangle {t}")
    }

    fn vertex(&self, v: u32) -> u64 {
        u64::from(v)
    }

    fn pair(&self, a: usize, b: usize) -> String {
        format!("triangles {a} and {b}")
    }

    fn list(&self, ts: &[usize]) -> String {
        format!("{ts:?}")
    }
}

/// Vertex ids as named, for messages: `[1, 5, 2]`.
fn verts<const N: usize>(n: &dyn Names, v: [u32; N]) -> String {
    format!("{:?}", v.map(|v| n.vertex(v)))
}

/// A triangle named in a message with its vertices and coordinates.
fn place(n: &dyn Names, t: usize, p: &TrianglePlace) -> String {
    format!("{} {} at {:?}", n.triangle(t), verts(n, p.verts), p.coords)
}

impl SurfaceError {
    /// The message, with triangles and vertices named by `n`.
    pub fn describe(&self, n: &dyn Names) -> String {
        use SurfaceError as E;
        match self {
            E::RefCount { triangles, refs } => format!("{refs} surface references for {triangles} triangles"),
            E::Empty => "the surface has no triangles".into(),
            E::Coordinate(CoordinateError::NotFinite { point, axis, value }) => format!(
                "coordinate {axis} of point {} is not finite ({value})",
                n.vertex(*point as u32)
            ),
            E::Coordinate(CoordinateError::OutOfRange { point, axis, value }) => format!(
                "coordinate {axis} of point {} is {value:e}: magnitudes must be 0 or within [{:e}, {:e}]",
                n.vertex(*point as u32),
                cvdt_predicates::MIN_MAGNITUDE,
                cvdt_predicates::MAX_MAGNITUDE
            ),
            E::IndexOutOfRange {
                triangle,
                vertex,
                num_points,
            } => format!(
                "{} refers to vertex {}, but there are only {num_points} vertices",
                n.triangle(*triangle),
                n.vertex(*vertex)
            ),
            E::ZeroArea {
                triangle,
                verts: v,
                coords,
            } => format!(
                "{} {} has zero area (vertices {coords:?} are collinear)",
                n.triangle(*triangle),
                verts(n, *v)
            ),
            E::DuplicateVertex {
                first,
                second,
                coords,
                first_triangle,
                second_triangle,
            } => format!(
                "vertices {} and {} are at the same point {coords:?} (used by {}): weld them",
                n.vertex(*first),
                n.vertex(*second),
                n.pair(*first_triangle, *second_triangle)
            ),
            E::NearDuplicateVertices {
                defect,
                first,
                second,
                coords,
                distance,
                pairs,
                tolerance,
            } => format!(
                "{}; vertices {} at {:?} and {} at {:?} are only {distance:.1e} apart{}: copies of one vertex \
                 that differ by rounding? cvdt welds only vertices at exactly the same point: merge vertices \
                 closer than {tolerance:.1e} (the exporting tool's tolerance, or a mesh tool's merge of close \
                 vertices)",
                defect.describe(n),
                n.vertex(*first),
                coords[0],
                n.vertex(*second),
                coords[1],
                match pairs - 1 {
                    0 => String::new(),
                    1 => " (and 1 more pair that close)".into(),
                    k => format!(" (and {k} more pairs that close)"),
                }
            ),
            E::DuplicateTriangle {
                first,
                second,
                verts: v,
            } => format!("{} have the same vertices {}", n.pair(*first, *second), verts(n, *v)),
            E::OpenEdge {
                edge,
                coords,
                triangle,
            } => format!(
                "edge {} (at {coords:?}) belongs only to {}: the surface is open",
                verts(n, *edge),
                n.triangle(*triangle)
            ),
            E::NonManifoldEdge {
                edge,
                coords,
                triangles,
            } => format!(
                "edge {} (at {coords:?}) is shared by {} triangles {}: the surface is not manifold",
                verts(n, *edge),
                triangles.len(),
                n.list(triangles)
            ),
            E::InconsistentOrientation {
                edge,
                coords,
                first,
                second,
            } => format!(
                "{} both traverse edge {} (at {coords:?}) from {} to {}: inconsistent orientation (flip one of them)",
                n.pair(*first, *second),
                verts(n, *edge),
                n.vertex(edge[0]),
                n.vertex(edge[1])
            ),
            E::NonManifoldVertex {
                vertex,
                coord,
                fans,
                triangle,
            } => format!(
                "vertex {} at {coord:?} is non-manifold: its triangles form {fans} separate fans ({} is in the second)",
                n.vertex(*vertex),
                n.triangle(*triangle)
            ),
            E::SelfIntersection {
                shell,
                first,
                second,
                at,
            } => {
                let face = n.triangle(*first);
                if face == n.triangle(*second) {
                    format!(
                        "two triangles of {face} ({} at {:?} and {} at {:?}) of shell {shell} intersect",
                        verts(n, at[0].verts),
                        at[0].coords,
                        verts(n, at[1].verts),
                        at[1].coords
                    )
                } else {
                    format!(
                        "{} and {} of shell {shell} intersect",
                        place(n, *first, &at[0]),
                        place(n, *second, &at[1])
                    )
                }
            }
            E::ShellsIntersect {
                first_shell,
                second_shell,
                first,
                second,
                at,
            } => format!(
                "shells {first_shell} and {second_shell} intersect: {} meets {}",
                place(n, *first, &at[0]),
                place(n, *second, &at[1])
            ),
            E::InvertedOuterShell {
                shell,
                triangle,
                count,
                volume,
            } => format!(
                "outermost shell {shell} ({} and {count} other triangles) encloses negative volume {volume:e}: its \
                 triangles point inwards; reverse the orientation of all its triangles",
                n.triangle(*triangle)
            ),
            E::CavityInCavity {
                shell,
                triangle,
                parent,
            } => format!(
                "shell {shell} ({}) is inward-oriented (a cavity) but lies inside shell {parent}, which is also a \
                 cavity: reverse the orientation of one of them",
                n.triangle(*triangle)
            ),
            E::HoleOnSurface { hole, at, triangle } => format!(
                "volume hole {} at {at:?} lies on {}: a hole point must lie inside the region it removes",
                hole + 1,
                n.triangle(*triangle)
            ),
            E::HoleInOuterRegion {
                hole, at, triangle, ..
            } => format!(
                "volume hole {} at {at:?} lies inside the outermost shell of {} and in no shell within it: it \
                 would remove all that shell bounds, and cvdt meshes what the outermost shells enclose; leave \
                 that shell out, or move the hole point into the shell it should remove",
                hole + 1,
                n.triangle(*triangle)
            ),
            E::NestedHoles {
                hole,
                outer_hole,
                triangle,
                parent_triangle,
                ..
            } => format!(
                "volume holes {} and {} make the shell of {} and the shell of {} directly within it both holes, \
                 with only the inner shell's facets between them: cvdt does not mesh that; leave out the inner \
                 shell or volume hole {}",
                outer_hole + 1,
                hole + 1,
                n.triangle(*parent_triangle),
                n.triangle(*triangle),
                hole + 1
            ),
            E::UndecidedNesting { inner, outer } => format!(
                "could not decide whether shell {inner} lies inside shell {outer}: every vertex of it is degenerate"
            ),
        }
    }
}

impl std::fmt::Display for SurfaceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Ids))
    }
}

impl std::error::Error for SurfaceError {}

impl From<CoordinateError> for SurfaceError {
    fn from(e: CoordinateError) -> Self {
        SurfaceError::Coordinate(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Quadrilateral faces split in two, vertices from 1.
    struct Quads;

    impl Names for Quads {
        fn triangle(&self, t: usize) -> String {
            format!("face {}", t / 2 + 1)
        }

        fn vertex(&self, v: u32) -> u64 {
            u64::from(v) + 1
        }
    }

    fn place(triangle: usize, verts: [u32; 3]) -> TrianglePlace {
        TrianglePlace {
            triangle,
            verts,
            coords: [[0.0; 3]; 3],
        }
    }

    fn check(e: SurfaceError, ids: &str, quads: &str) {
        assert_eq!(e.to_string(), ids);
        assert_eq!(e.describe(&Ids), ids);
        assert_eq!(e.describe(&Quads), quads);
    }

    #[test]
    fn messages_name_triangles_and_vertices_through_names() {
        check(
            SurfaceError::OpenEdge {
                edge: [0, 3],
                coords: [[0.0; 3], [1.0; 3]],
                triangle: 5,
            },
            "edge [0, 3] (at [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]) belongs only to triangle 5: the surface is open",
            "edge [1, 4] (at [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]) belongs only to face 3: the surface is open",
        );
        check(
            SurfaceError::NonManifoldEdge {
                edge: [1, 2],
                coords: [[0.0; 3]; 2],
                triangles: vec![0, 1, 4],
            },
            "edge [1, 2] (at [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]) is shared by 3 triangles [0, 1, 4]: the surface \
             is not manifold",
            "edge [2, 3] (at [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]) is shared by 3 triangles [face 1, face 1, face 3]: \
             the surface is not manifold",
        );
        check(
            SurfaceError::DuplicateTriangle {
                first: 2,
                second: 7,
                verts: [0, 1, 2],
            },
            "triangles 2 and 7 have the same vertices [0, 1, 2]",
            "face 2 and face 4 have the same vertices [1, 2, 3]",
        );
        check(
            SurfaceError::Coordinate(CoordinateError::NotFinite {
                point: 4,
                axis: 1,
                value: f64::NAN,
            }),
            "coordinate 1 of point 4 is not finite (NaN)",
            "coordinate 1 of point 5 is not finite (NaN)",
        );
    }

    /// Two triangles of one face (a folded polygon) are named once, as parts of it.
    #[test]
    fn triangles_of_one_face_are_named_as_parts_of_it() {
        let e = SurfaceError::SelfIntersection {
            shell: 0,
            first: 6,
            second: 7,
            at: Box::new([place(6, [0, 1, 2]), place(7, [0, 2, 3])]),
        };
        let c = "[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]";
        check(
            e,
            &format!("triangle 6 [0, 1, 2] at {c} and triangle 7 [0, 2, 3] at {c} of shell 0 intersect"),
            &format!("two triangles of face 4 ([1, 2, 3] at {c} and [1, 3, 4] at {c}) of shell 0 intersect"),
        );
        let e = SurfaceError::InconsistentOrientation {
            edge: [0, 2],
            coords: [[0.0; 3]; 2],
            first: 6,
            second: 7,
        };
        assert!(e
            .describe(&Quads)
            .starts_with("two triangles of face 4 both traverse edge [1, 3]"));
    }

    /// The `Display` is the `thiserror` text it replaced for the coordinate errors.
    #[test]
    fn coordinate_messages_are_the_predicates_crates() {
        for e in [
            CoordinateError::NotFinite {
                point: 3,
                axis: 2,
                value: f64::INFINITY,
            },
            CoordinateError::OutOfRange {
                point: 0,
                axis: 0,
                value: 1e300,
            },
        ] {
            assert_eq!(SurfaceError::from(e).to_string(), e.to_string());
        }
    }
}
