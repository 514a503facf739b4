//! Pipeline errors in the surface file's own terms: an OBJ or OFF file's
//! polygons are split into triangles before validation, so a surface
//! defect found on triangle ids is named by the file's face, counted from
//! one, and that face's line, and its vertices as the format numbers them
//! (OBJ from 1, OFF from 0), with the convention said in the message.

use cvdt_boundary_recovery::surface::Names;
use cvdt_io::FaceMap;

use crate::Error;

/// The names of a file's faces and vertices.
pub(crate) struct FileNames<'a>(pub(crate) &'a FaceMap);

impl Names for FileNames<'_> {
    fn triangle(&self, t: usize) -> String {
        self.0.name(t)
    }

    fn vertex(&self, v: u32) -> u64 {
        self.0.vertex(v)
    }
}

impl Error {
    /// The message, naming the surface's triangles and vertices as its
    /// file does when `faces` says where they are (the input's
    /// [`crate::Input::faces`]); the `Display` names them by their 0-based
    /// ids in the input arrays.
    pub fn describe(&self, faces: Option<&FaceMap>) -> String {
        match (self, faces) {
            (Error::Surface(e), Some(f)) => format!(
                "invalid surface ({}): {}",
                f.convention(),
                e.describe(&FileNames(f))
            ),
            _ => self.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{run, Config, Input};

    /// The pipeline's message on `s`, with and without its face map.
    fn messages((s, faces): (cvdt_io::SurfaceMesh, FaceMap)) -> (String, String) {
        let input = Input {
            points: s.points,
            triangles: s.triangles,
            tri_refs: s.tri_refs,
            point_sizes: None,
            faces: Some(faces),
        };
        let e = run(&input, &Config::default(), &mut |_| {}).unwrap_err();
        assert!(matches!(e, Error::Surface(_)), "{e}");
        assert_eq!(e.describe(None), e.to_string());
        (e.describe(input.faces.as_ref()), e.to_string())
    }

    /// The unit cube as quadrilaterals with its x = 0 side missing (an open
    /// box): the error names the face and line of the file and its vertex
    /// numbers, not the split triangles' ids.
    #[test]
    fn surface_errors_name_faces_and_lines() {
        let obj = "# an open box\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
                   f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\n";
        let (named, ids) =
            messages(cvdt_io::obj::parse_obj_with_faces(obj.as_bytes(), "box.obj".as_ref()).unwrap());
        let edge = "(at [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])";
        assert_eq!(
            named,
            format!(
                "invalid surface (faces count from 1 in file order, vertices from 1 as OBJ numbers them): \
                 edge [1, 4] {edge} belongs only to face 1 (line 10): the surface is open"
            )
        );
        assert_eq!(
            ids,
            format!(
                "invalid surface (triangle and vertex numbers count from 0 in file order): \
                 edge [0, 3] {edge} belongs only to triangle 0: the surface is open"
            )
        );
        let off = "OFF\n8 5 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n\
                   # the bottom is the last face\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 0 3 2 1\n";
        let (named, _) =
            messages(cvdt_io::off::parse_off_with_faces(off.as_bytes(), "box.off".as_ref()).unwrap());
        assert_eq!(
            named,
            format!(
                "invalid surface (faces count from 1 in file order, vertices from 0 as OFF numbers them): \
                 edge [0, 3] {edge} belongs only to face 5 (line 16): the surface is open"
            )
        );
    }
}
