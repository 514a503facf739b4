//! `cargo xtask meshio`: the dev-only interoperability check. Runs
//! `crates/io/tests/meshio_check.py`, which writes sample meshes with every
//! writer and loads them with Python's meshio (point/cell counts, cell data,
//! physical tags). Says so and succeeds when python3 or meshio is missing.

use anyhow::{bail, Result};
use std::process::Command;

/// Entry point.
pub fn run() -> Result<()> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let probe = Command::new("python3").args(["-c", "import meshio"]).output();
    match probe {
        Ok(o) if o.status.success() => {}
        _ => {
            println!("python3 with meshio is not available (pip install meshio): check skipped");
            return Ok(());
        }
    }
    let status = Command::new("python3")
        .current_dir(&root)
        .arg("crates/io/tests/meshio_check.py")
        .status()?;
    if !status.success() {
        bail!("meshio could not load some cvdt outputs (see above)");
    }
    Ok(())
}
