//! The CLI's error type and its mapping to the exit statuses of DESIGN.md's
//! command-line contract: 1 bad input (the message names the file, the
//! defect and where), 2 usage, 3 internal failure. clap's own parse errors
//! exit 2 before any handler runs (see `main.rs`).

use std::path::Path;
use std::process::ExitCode;

/// Exit status for a bad input file.
pub const EXIT_BAD_INPUT: u8 = 1;
/// Exit status for a usage error (clap's own errors use the same value).
pub const EXIT_USAGE: u8 = 2;
/// Exit status for an internal failure (a bug, or a stage not built yet).
pub const EXIT_INTERNAL: u8 = 3;

/// Why a subcommand failed; the message is printed after `cvdt: error: `.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The input is unusable; the message names the file, the defect and
    /// where.
    #[error("{0}")]
    BadInput(String),
    /// The arguments are inconsistent in a way clap cannot check.
    #[error("{0}")]
    Usage(String),
    /// A bug or an unfinished part of cvdt.
    #[error("internal error: {0}")]
    Internal(String),
}

impl CliError {
    /// Bad input in `path`: `defect` says what is wrong and where.
    pub fn bad_input(path: &Path, defect: impl std::fmt::Display) -> CliError {
        CliError::BadInput(format!("{}: {defect}", path.display()))
    }

    /// The process exit status for this error.
    pub fn exit_status(&self) -> u8 {
        match self {
            CliError::BadInput(_) => EXIT_BAD_INPUT,
            CliError::Usage(_) => EXIT_USAGE,
            CliError::Internal(_) => EXIT_INTERNAL,
        }
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> ExitCode {
        ExitCode::from(self.exit_status())
    }
}

/// Print `text` on standard output. `print!` panicked (exit 101) when
/// stdout was a pipe closed early (`cvdt quality m.mesh | head -1`, or a
/// reader that quits) or a full disk: a closed pipe now ends the output
/// quietly, as for the usual Unix tools, and any other failure is an error
/// naming standard output (exit 1, like an unwritable OUT).
pub fn print(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::BadInput(format!("standard output: cannot write: {e}"))),
    }
}

/// `n` things, singular or plural: `1 tetrahedron`, `2 tetrahedra`.
pub fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl From<cvdt_io::Error> for CliError {
    /// Reader and writer errors already name the file and the place. A
    /// writer refusing inconsistent data is our bug; everything else
    /// (missing file, bad syntax, unsupported extension, unwritable output)
    /// is the user's input.
    fn from(e: cvdt_io::Error) -> CliError {
        match e {
            cvdt_io::Error::InvalidData { .. } => CliError::Internal(e.to_string()),
            _ => CliError::BadInput(e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_statuses_follow_the_contract() {
        assert_eq!(CliError::bad_input(Path::new("a.mesh"), "x").exit_status(), 1);
        assert_eq!(CliError::Usage("x".into()).exit_status(), 2);
        assert_eq!(CliError::Internal("x".into()).exit_status(), 3);
    }

    #[test]
    fn messages_name_the_file() {
        let e = CliError::bad_input(Path::new("dir/a.mesh"), "line 4: expected a number");
        assert_eq!(e.to_string(), "dir/a.mesh: line 4: expected a number");
        let e = CliError::Internal("the ccvdt mesh is invalid".into());
        assert_eq!(e.to_string(), "internal error: the ccvdt mesh is invalid");
    }

    #[test]
    fn io_errors_map_to_bad_input_or_internal() {
        let missing = cvdt_io::Error::Io {
            path: "nope.mesh".into(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        };
        let e = CliError::from(missing);
        assert_eq!(e.exit_status(), EXIT_BAD_INPUT);
        assert!(e.to_string().contains("nope.mesh"), "{e}");
        let refused = cvdt_io::Error::InvalidData {
            path: "out.mesh".into(),
            what: "bad".into(),
        };
        assert_eq!(CliError::from(refused).exit_status(), EXIT_INTERNAL);
    }
}
