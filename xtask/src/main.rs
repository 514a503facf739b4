//! Developer commands, run as `cargo xtask <task>` (alias in `.cargo/config.toml`).
//!
//! A plain subcommand match in the rust-analyzer style: each task is a function.

use anyhow::{bail, Result};

mod ablation;
mod bench;
mod coarse;
mod fig1;
mod gmsh;
mod meshio;
mod snapshots;
mod tables;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("help") | None => {
            println!("cargo xtask <task>\n\ntasks:\n  bench delaunay [--quick] [--no-compare] [--no-qhull] [--qhull-timeout S]   kernel throughput and memory, against Qhull and TetGen\n  fig1    planar CVDTs of Figure 1 -> docs/fig1-*.svg\n  tables [--quick]   Tables I-III of the paper -> docs/tables.md\n  snapshots          regenerate the insta snapshots and show what changed\n  ablation           density exponent 2..6 on paper1_cube -> docs/ablation.md\n  meshio             load every output format with Python's meshio (dev-only)\n  gmsh               cvdt against Gmsh (pip gmsh) on the paper cases -> docs/gmsh.md\n  coarse             coarse, tilted and curved surfaces, refined and kept -> docs/coarse.md\n  help    this text");
            Ok(())
        }
        Some("bench") => bench::run(&args[1..]),
        Some("fig1") => fig1::run(),
        Some("tables") => tables::run_tables(&args[1..]),
        Some("snapshots") => snapshots::run(),
        Some("ablation") => ablation::run_ablation(),
        Some("meshio") => meshio::run(),
        Some("gmsh") => gmsh::run_gmsh(),
        Some("coarse") => coarse::run_coarse(),
        Some(other) => bail!("unknown xtask `{other}`; run `cargo xtask help`"),
    }
}
