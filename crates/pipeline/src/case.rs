//! Case files (`.ron`): a surface file, optional per-vertex sizes (`.sol`),
//! and the pipeline [`Config`], with paths relative to the case file.
//!
//! ```ron
//! Case(
//!     surface: "paper1_cube.mesh",
//!     config: (
//!         sizing: Some(Analytic(Ramp(from: Line(point: (0.0, 0.0, 0.0), direction: (0.0, 0.0, 1.0)),
//!                                    h_min: 0.019, slope: 0.19, h_max: 0.12))),
//!     ),
//! )
//! ```
//!
//! `sizing: Some(PerVertex("paper1_cube.sol"))` reads per-vertex sizes H_B.

use crate::{Config, Input};
use cvdt_sizing::SizingSpec;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A case file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// The surface file (.mesh, .stl, .off, .obj, .msh, .poly, .smesh; see
    /// [`crate::read_surface`]), relative to the case file.
    pub surface: PathBuf,
    /// The pipeline options.
    #[serde(default)]
    pub config: Config,
}

/// Why a case could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The case file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The case file is not valid RON for a case.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A referenced file could not be read.
    #[error(transparent)]
    Io(#[from] cvdt_io::Error),
    /// An option of the case is out of its range.
    #[error("{}: {source}", path.display())]
    Config {
        /// The case file.
        path: PathBuf,
        /// The option and its range.
        source: crate::Error,
    },
}

/// A case file naming `surface` with every option at its default, as RON
/// text with a header saying where each option is documented: the starting
/// point of a new case (`cvdt config`).
pub fn template(surface: &Path) -> String {
    let case = Case {
        surface: surface.to_path_buf(),
        config: Config::default(),
    };
    let pretty = ron::ser::PrettyConfig::new().struct_names(true);
    let body = ron::ser::to_string_pretty(&case, pretty).expect("a case always serialises");
    format!(
        "// A cvdt case: the surface (path relative to this file) and every option at\n\
         // its default. Each option is documented on its field of cvdt_pipeline::Config\n\
         // (crates/pipeline/src/lib.rs) and the types it names; delete what you keep\n\
         // at the default. `sizing: None` sizes by the surface's own edge lengths;\n\
         // e.g. `sizing: Some(Constant(0.1))` or `Some(PerVertex(\"surface.sol\"))`.\n{body}\n"
    )
}

/// Parse a case from RON text (paths stay as written).
pub fn parse(text: &str, path: &Path) -> Result<Case, CaseError> {
    ron::from_str(text).map_err(|e| CaseError::Parse {
        path: path.to_path_buf(),
        // "line L, column C: ..." like the mesh readers' "line L: ...", where RON
        // says "L:C: ..."; and the space RON leaves out in "`sizng`in `Config`"
        // and "`Rampp`in enum `Field`".
        message: format!(
            "line {}, column {}: {}",
            e.position.line,
            e.position.col,
            match e.code {
                ron::Error::Eof =>
                    "the file ends before the case does (a `)` missing, or the file truncated)".to_string(),
                code => code.to_string().replace("`in ", "` in "),
            }
        ),
    })
}

/// Load a case: parse it, read its surface and sizes (paths relative to
/// the case file). Per-vertex sizes become [`Input::point_sizes`].
pub fn load(path: &Path) -> Result<(Input, Config), CaseError> {
    load_with_notes(path).map(|(input, config, _)| (input, config))
}

/// [`load`], and the notes of [`crate::read_surface`] on what of the
/// surface file is not used (a TetGen file's regions, hole points outside
/// it), for warnings.
pub fn load_with_notes(path: &Path) -> Result<(Input, Config, Vec<String>), CaseError> {
    if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(CaseError::Read {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a folder, expected a file"),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let case = parse(&text, path)?;
    case.config.validate().map_err(|source| CaseError::Config {
        path: path.to_path_buf(),
        source,
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let surface_path = dir.join(&case.surface);
    let (mut input, notes) = crate::read_surface(&surface_path)?;
    let mut config = case.config;
    if let Some(SizingSpec::PerVertex(sol)) = &config.sizing {
        input.point_sizes = Some(cvdt_io::sol::read_sizes_for(&dir.join(sol), input.points.len())?);
        config.sizing = None;
    }
    Ok((input, config, notes))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A typo in an option names its line and column, the option, and the
    /// options there are.
    #[test]
    fn typo_names_line_column_and_the_options() {
        let text = "Case(\n  surface: \"s.mesh\",\n  config: (sizng: None),\n)";
        let msg = parse(text, Path::new("t.ron")).unwrap_err().to_string();
        assert!(msg.starts_with("t.ron: line 3, column "), "{msg}");
        assert!(
            msg.contains("`sizng` in `Config`") && msg.contains("`sizing`"),
            "{msg}"
        );
    }

    /// A misspelt variant of an enum: the space RON leaves out ("`Rampp`in
    /// enum `Field`") is put back.
    #[test]
    fn unknown_variant_message_has_its_space() {
        let text = "Case(surface: \"s.mesh\", config: (sizing: Some(Analytic(Rampp(h_min: 0.1)))))";
        let msg = parse(text, Path::new("t.ron")).unwrap_err().to_string();
        assert!(msg.contains("variant named `Rampp` in enum `Field`"), "{msg}");
        assert!(!msg.contains("`in "), "{msg}");
    }

    /// A case cut short says the file ends early, at every cut of a
    /// fixture inside its `Case(...)`.
    #[test]
    fn truncated_case_says_it_ends_early() {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper1_cube.ron"),
        )
        .unwrap();
        let open = text.find("Case(").unwrap();
        let close = text.rfind(')').unwrap();
        let mut at_line_ends = 0;
        for cut in open + 5..close {
            let msg = parse(&text[..cut], Path::new("t.ron")).unwrap_err().to_string();
            assert!(msg.starts_with("t.ron: line "), "{msg}");
            // A cut inside a string or a number may first be another error;
            // a cut after a whole field is named as the end of the file.
            if text[..cut].ends_with(",\n") {
                at_line_ends += 1;
                assert!(
                    msg.contains("the file ends before the case does"),
                    "cut {cut}: {msg}"
                );
            }
        }
        assert!(at_line_ends >= 3, "{at_line_ends}");
    }

    /// A folder named like a case is refused as a folder (the OS said "Is a directory").
    #[test]
    fn folder_case_is_named_a_folder() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("case.ron");
        std::fs::create_dir(&p).unwrap();
        let msg = load(&p).unwrap_err().to_string();
        assert_eq!(msg, format!("{}: is a folder, expected a file", p.display()));
    }

    /// The template reads back as the default configuration.
    #[test]
    fn template_round_trips_to_the_defaults() {
        let text = template(Path::new("dir/surface.mesh"));
        let case = parse(&text, Path::new("t.ron")).unwrap();
        assert_eq!(case.surface, PathBuf::from("dir/surface.mesh"));
        assert_eq!(case.config, Config::default());
    }
}
