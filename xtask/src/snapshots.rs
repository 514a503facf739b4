//! `cargo xtask snapshots`: regenerate the insta snapshots of
//! `tests/tests/snapshots.rs` (accepting the new values) and print what
//! changed (`git diff --stat` of the snapshot folder).

use anyhow::{bail, Result};
use std::process::Command;

/// Entry point.
pub fn run() -> Result<()> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let status = Command::new(env!("CARGO"))
        .current_dir(&root)
        .args(["test", "-p", "cvdt-tests", "--test", "snapshots"])
        .env("INSTA_UPDATE", "always")
        .env_remove("CI")
        .status()?;
    if !status.success() {
        bail!("the snapshot tests failed to run");
    }
    let diff = Command::new("git")
        .current_dir(&root)
        .args(["diff", "--stat", "--", "tests/tests/snapshots"])
        .output()?;
    let text = String::from_utf8_lossy(&diff.stdout);
    if text.trim().is_empty() {
        println!("snapshots unchanged");
    } else {
        println!("snapshots changed:\n{text}");
    }
    Ok(())
}
