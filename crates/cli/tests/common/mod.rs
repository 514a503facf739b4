//! Helpers shared by the CLI's integration tests (each test file is its own
//! crate, so not every file uses every helper).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run the `cvdt` binary built for these tests.
pub fn cvdt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cvdt"))
        .args(args)
        .output()
        .expect("run cvdt")
}

/// Its standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A file of the repository's `fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}
