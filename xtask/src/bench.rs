//! `cargo xtask bench delaunay`: throughput and memory of the Delaunay
//! kernel on the issue's point sets, timed in release with a plain timer,
//! and side by side, on the same points in the same invocation, with
//! scipy's Qhull when a Python with scipy is on the PATH and with the
//! TetGen command-line program when one is found (`$CVDT_TETGEN`, else
//! `tetgen` on the PATH; README.md shows how to build it from the sources
//! in the `tetgen` Python package's sdist). TetGen is timed by its own
//! "Delaunay seconds" line, which excludes reading and writing files, as
//! cvdt's time excludes generating the points. (The `tetgen` Python
//! wrapper's point-set entry crashes here, so the program is used instead.)

use anyhow::{bail, Result};
use cvdt_delaunay3d::Delaunay;
use glam::DVec3;
use std::io::Write;
use std::time::Instant;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn cube(n: usize, seed: u64) -> Vec<DVec3> {
    let mut r = Rng(seed);
    (0..n).map(|_| DVec3::new(r.next(), r.next(), r.next())).collect()
}

fn sphere(n: usize, seed: u64) -> Vec<DVec3> {
    let mut r = Rng(seed);
    (0..n)
        .map(|_| loop {
            let p = DVec3::new(r.next(), r.next(), r.next()) * 2.0 - 1.0;
            let l = p.length();
            if l > 0.1 && l <= 1.0 {
                break p / l;
            }
        })
        .collect()
}

fn lattice(n: usize) -> Vec<DVec3> {
    let mut v = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                v.push(DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    v
}

/// Peak resident memory of this process in bytes (Linux `VmHWM`).
fn peak_rss() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn python_ratio(name: &str, pts: &[DVec3], ours: f64, limit: std::time::Duration) -> Result<()> {
    let dir = std::env::temp_dir().join("cvdt-bench");
    std::fs::create_dir_all(&dir)?;
    let path = dir.join(format!("{name}.bin"));
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
    for p in pts {
        for c in p.to_array() {
            f.write_all(&c.to_le_bytes())?;
        }
    }
    drop(f);
    let script = r#"
import sys, time, numpy as np
pts = np.fromfile(sys.argv[1], dtype='<f8').reshape(-1, 3)
try:
    from scipy.spatial import Delaunay
    t = time.perf_counter(); d = Delaunay(pts); s = time.perf_counter() - t
    print(f"qhull {s:.4f} {len(d.simplices)}")
except Exception as e:
    print("qhull none", e)
"#;
    let child = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&path)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => {
            let _ = std::fs::remove_file(&path);
            println!("    qhull: cannot run python3 ({e}): no comparison");
            return Ok(());
        }
    };
    // Qhull takes many minutes on the sphere and the lattice: stopped after
    // `limit`, the ratio is then a lower bound.
    let start = Instant::now();
    let finished = loop {
        if child.try_wait()?.is_some() {
            break true;
        }
        if start.elapsed() >= limit {
            let _ = child.kill();
            let _ = child.wait();
            break false;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let _ = std::fs::remove_file(&path);
    if !finished {
        let s = limit.as_secs_f64();
        println!(
            "    qhull: stopped after {s:.1} s  -> cvdt is > {:.1}x faster",
            s / ours
        );
        return Ok(());
    }
    // The status is kept by the `try_wait` above; this reads the pipes.
    let out = child.wait_with_output()?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let last = stderr.lines().last().unwrap_or("").trim();
        println!(
            "    qhull: python3 failed ({}: {last}): no comparison",
            out.status
        );
        return Ok(());
    }
    for line in stdout.lines() {
        let mut w = line.split_whitespace();
        match (w.next(), w.next()) {
            (Some(tool), Some("none")) => {
                println!("    {tool}: not available ({})", w.collect::<Vec<_>>().join(" "))
            }
            (Some(tool), Some(secs)) => {
                let s: f64 = secs.parse().unwrap_or(f64::NAN);
                println!("    {tool}: {s:.3} s  -> cvdt is {:.2}x faster", s / ours);
            }
            _ => {}
        }
    }
    Ok(())
}

/// The TetGen program to compare with: `$CVDT_TETGEN`, else `tetgen` on
/// the PATH, if it runs.
fn tetgen_program() -> Option<std::path::PathBuf> {
    let candidate = std::env::var_os("CVDT_TETGEN")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| "tetgen".into());
    let ok = std::process::Command::new(&candidate)
        .arg("-h")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok();
    ok.then_some(candidate)
}

/// Time TetGen's Delaunay tetrahedralization of `pts` (written as a
/// `.node` file with round-trip exact coordinates): its "Delaunay
/// seconds" and tetrahedron count.
fn tetgen_ratio(program: &std::path::Path, name: &str, pts: &[DVec3], ours: f64) -> Result<()> {
    let dir = std::env::temp_dir().join("cvdt-bench");
    std::fs::create_dir_all(&dir)?;
    let path = dir.join(format!("{}.node", name.replace([' ', '^'], "_")));
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
    writeln!(f, "{} 3 0 0", pts.len())?;
    for (i, p) in pts.iter().enumerate() {
        // `{}` of an f64 is the shortest string that reads back exactly.
        writeln!(f, "{} {} {} {}", i + 1, p.x, p.y, p.z)?;
    }
    drop(f);
    // -N -E -F -I: write no output files (only the tetrahedralization).
    let out = std::process::Command::new(program)
        .arg("-NEFI")
        .arg(&path)
        .output();
    let _ = std::fs::remove_file(&path);
    let text = match out {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        Ok(o) => {
            println!("    tetgen: failed ({})", o.status);
            return Ok(());
        }
        Err(e) => {
            println!("    tetgen: could not run ({e})");
            return Ok(());
        }
    };
    let field = |key: &str| {
        text.lines()
            .find_map(|l| l.trim().strip_prefix(key))
            .and_then(|v| v.trim().parse::<f64>().ok())
    };
    match (field("Delaunay seconds:"), field("Mesh tetrahedra:")) {
        (Some(s), tets) => println!(
            "    tetgen: {s:.3} s ({} tets)  -> cvdt is {:.2}x faster",
            tets.map_or("?".into(), |t| format!("{t:.0}")),
            s / ours
        ),
        (None, _) => println!("    tetgen: no \"Delaunay seconds\" line in its output"),
    }
    Ok(())
}

/// Which other programs to run on the same points.
#[derive(Clone, Copy)]
struct Compare {
    qhull: bool,
    tetgen: bool,
    /// Qhull is stopped after this long.
    qhull_limit: std::time::Duration,
}

fn run_case(name: &str, pts: Vec<DVec3>, compare: Compare) -> Result<()> {
    let t = Instant::now();
    let (mesh, report) = Delaunay::from_points(&pts)?;
    let secs = t.elapsed().as_secs_f64();
    let tets = mesh.finite_tets().count();
    let bytes = mesh.heap_bytes();
    println!(
        "{name:>16}: {:>9} pts {:>10} tets {:7.3} s  {:6.3} M pts/s  {:6.3} M tets/s  mesh {:5.1} B/tet  peak RSS {:.0} MB",
        report.inserted,
        tets,
        secs,
        report.inserted as f64 / secs / 1e6,
        tets as f64 / secs / 1e6,
        bytes as f64 / mesh.num_live_tets() as f64,
        peak_rss().unwrap_or(0) as f64 / 1e6
    );
    if compare.qhull {
        python_ratio(name, &pts, secs, compare.qhull_limit)?;
    }
    if compare.tetgen {
        match tetgen_program() {
            Some(program) => tetgen_ratio(&program, name, &pts, secs)?,
            None => {
                println!("    tetgen: no program (set CVDT_TETGEN or put tetgen on the PATH): no comparison")
            }
        }
    }
    Ok(())
}

/// Entry point: `cargo xtask bench delaunay [--quick] [--no-compare]
/// [--no-qhull] [--qhull-timeout SECONDS]` (Qhull takes many minutes on the
/// sphere and lattice cases: it is stopped after SECONDS, default 600, and
/// the ratio printed as a lower bound).
pub fn run(args: &[String]) -> Result<()> {
    match args.first().map(String::as_str) {
        Some("delaunay") | None => {}
        Some(other) => bail!("unknown bench `{other}` (known: delaunay)"),
    }
    let quick = args.iter().any(|a| a == "--quick");
    let has = |flag: &str| args.iter().any(|a| a == flag);
    let qhull_limit = match args.iter().position(|a| a == "--qhull-timeout") {
        Some(k) => {
            let v = args.get(k + 1).map(String::as_str).unwrap_or("");
            match v.parse::<f64>() {
                Ok(s) if s > 0.0 && s.is_finite() => std::time::Duration::from_secs_f64(s),
                _ => bail!("--qhull-timeout needs a number of seconds > 0, got `{v}`"),
            }
        }
        None => std::time::Duration::from_secs(600),
    };
    let compare = Compare {
        qhull: !has("--no-compare") && !has("--no-qhull"),
        tetgen: !has("--no-compare"),
        qhull_limit,
    };
    let none = Compare {
        qhull: false,
        tetgen: false,
        qhull_limit,
    };
    println!("Delaunay kernel, single thread (cargo xtask bench delaunay):");
    run_case("cube 1e5", cube(100_000, 1), compare)?;
    if quick {
        return Ok(());
    }
    run_case("cube 1e6", cube(1_000_000, 2), compare)?;
    run_case("cube 4e6", cube(4_000_000, 3), none)?;
    run_case("sphere 1e6", sphere(1_000_000, 4), compare)?;
    run_case("lattice 100^3", lattice(100), compare)?;
    Ok(())
}
