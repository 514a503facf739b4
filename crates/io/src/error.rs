//! The crate's one error type: every variant names the file and, for parse errors, where
//! (line for text formats, byte offset for binary ones) and what was expected.

use std::fmt;
use std::path::PathBuf;

/// Where in a file an error was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number of a text file.
    Line(usize),
    /// 0-based byte offset of a binary file.
    Byte(u64),
    /// The end of the file.
    End,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::End => write!(f, "end of file"),
        }
    }
}

/// Errors of every reader and writer of this crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The operating system refused a read, write or rename.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file holds nothing (only whitespace or comments).
    #[error("{}: empty file, expected {expected}", path.display())]
    Empty { path: PathBuf, expected: String },
    /// The file ends before the data it announces.
    #[error("{}: {at}: file ends early, expected {expected}", path.display())]
    Truncated {
        path: PathBuf,
        at: Location,
        expected: String,
    },
    /// A token is not what the grammar asks for at this place.
    #[error("{}: {at}: expected {expected}, found `{found}`", path.display())]
    Syntax {
        path: PathBuf,
        at: Location,
        expected: String,
        found: String,
    },
    /// A declared count disagrees with the data (fewer entries, trailing data, wrong size).
    #[error("{}: {at}: wrong count: {what}", path.display())]
    Count {
        path: PathBuf,
        at: Location,
        what: String,
    },
    /// A coordinate or value is NaN or infinite.
    #[error("{}: {at}: value `{found}` is not finite", path.display())]
    NonFinite {
        path: PathBuf,
        at: Location,
        found: String,
    },
    /// A vertex index outside `min..=max`.
    #[error("{}: {at}: vertex index {index} out of range {min}..={max}", path.display())]
    IndexOutOfRange {
        path: PathBuf,
        at: Location,
        index: i64,
        min: i64,
        max: i64,
    },
    /// A section keyword this reader does not know.
    #[error("{}: {at}: unknown keyword `{keyword}`", path.display())]
    UnknownKeyword {
        path: PathBuf,
        at: Location,
        keyword: String,
    },
    /// The file is not of the expected format at all (or a variant this crate does not read).
    #[error("{}: not a valid {format} file: {why}", path.display())]
    WrongFormat {
        path: PathBuf,
        format: &'static str,
        why: String,
    },
    /// No reader or writer for this file extension.
    #[error("{}: unsupported file extension, expected one of {supported}", path.display())]
    UnsupportedExtension { path: PathBuf, supported: &'static str },
    /// A writer was handed inconsistent data (nothing was written).
    #[error("{}: refusing to write invalid mesh: {what}", path.display())]
    InvalidData { path: PathBuf, what: String },
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
