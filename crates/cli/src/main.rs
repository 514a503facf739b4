//! The `cvdt` command-line mesher (contract in DESIGN.md): `cvdt mesh`,
//! `cvdt quality`, `cvdt delaunay`, and `cvdt` alone for the built-in cube
//! case of Du–Wang 2003 Example 1.
//!
//! Each subcommand lives in its own `cmd_*.rs` module with a clap `Args`
//! struct and a `run(&Args) -> Result<(), CliError>` handler; `main` parses,
//! dispatches and turns the error into the exit status (0 success, 1 bad
//! input, 2 usage, 3 internal). To add a subcommand: write `cmd_name.rs`
//! with `NameArgs` and `run`, add a variant to [`Command`] and an arm to
//! [`dispatch`].

mod cmd_config;
mod cmd_delaunay;
mod cmd_mesh;
mod cmd_quality;
mod error;
mod input;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{CliError, EXIT_USAGE};

/// What `cvdt --help` says before the list of commands.
const ABOUT: &str = "cvdt: high-quality tetrahedral meshes by constrained centroidal \
Voronoi-Delaunay triangulation (Du & Wang 2003).

With no command, meshes the built-in cube case (the paper's Example 1) and \
prints its table beside the paper's.";

/// What `cvdt --help` says after the options.
const AFTER_HELP: &str = "Exit status: 0 success, 1 bad input (the message names the file, \
the defect and where), 2 usage, 3 internal error. Nothing is written unless the whole run \
succeeds.";

/// What `cvdt mesh --help` and `cvdt quality --help` say after the
/// options: the measures of the table.
const TABLE_HELP: &str = "The table (Du & Wang 2003, Tables I-III): Q = 2*sqrt(6)*rho/h_max, rho the \
inradius and h_max the longest edge of a tetrahedron (1 for the regular one, 0 for a flat one); the \
elements in four bins of Q, Q_min, bad elements (Q < 0.1) and good ones (Q > 0.4) in percent (\"0.0+\": \
some, but under 0.05%; \"100.0-\": all but under 0.05%), the average Q; then vertices, dihedral angle extremes, seconds, iterations and \
the stages' counters. cvdt mesh's columns: Initial mesh (§2), CCVDT (Lloyd's iteration, §3-4), \
the local stage after it, labelled by what ran (\"CCVDT + Local mesh\" is the paper's: \
flips only; cvdt's default is \"CCVDT + smoothing/flips + angles\"), and with --baseline the paper's \
\"Local mesh\" (smoothing and flips on the initial mesh).";

/// The command line (DESIGN.md's contract).
#[derive(Debug, Parser)]
#[command(name = "cvdt", version, about = ABOUT, after_help = AFTER_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Mesh a closed surface (or a .ron case) through the Du–Wang pipeline.
    #[command(after_help = TABLE_HELP)]
    Mesh(cmd_mesh::MeshArgs),
    /// Print the paper's table rows for an existing tetrahedral mesh.
    #[command(after_help = TABLE_HELP)]
    Quality(cmd_quality::QualityArgs),
    /// Delaunay tetrahedralization of a point set.
    Delaunay(cmd_delaunay::DelaunayArgs),
    /// Print a .ron case with every option at its default (a template).
    Config(cmd_config::ConfigArgs),
}

fn dispatch(command: Option<Command>) -> Result<(), CliError> {
    match command {
        None => cmd_mesh::run_builtin(),
        Some(Command::Mesh(args)) => cmd_mesh::run(&args),
        Some(Command::Quality(args)) => cmd_quality::run(&args),
        Some(Command::Delaunay(args)) => cmd_delaunay::run(&args),
        Some(Command::Config(args)) => cmd_config::run(&args),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version land here too, with status 0; every real
            // parse error is a usage error, status 2.
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(EXIT_USAGE)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cvdt: error: {e}");
            e.exit_code()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("cvdt").chain(args.iter().copied()))
    }

    #[test]
    fn clap_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    /// `cvdt --help` says what `cvdt` alone does and what the exit
    /// statuses mean (it used to print only the package description).
    #[test]
    fn help_explains_no_arguments_and_exit_statuses() {
        let help = Cli::command().render_help().to_string();
        assert!(
            help.contains("With no command, meshes the built-in cube case"),
            "{help}"
        );
        assert!(help.contains("1 bad input") && help.contains("2 usage"), "{help}");
        let mesh = Cli::command()
            .find_subcommand_mut("mesh")
            .expect("mesh")
            .render_long_help()
            .to_string();
        for ext in [".msh", ".poly", ".smesh"] {
            assert!(mesh.contains(ext), "{ext}: {mesh}");
        }
    }

    /// `cvdt mesh --help` defines Q, the bad and good thresholds and
    /// "0.0+", says what `--until local` and `--baseline` run and write, and
    /// when `--fixed-boundary` changes nothing; `cvdt quality --help`
    /// defines the measures too.
    #[test]
    fn help_defines_the_table_and_what_the_stages_run() {
        let help = |name: &str| {
            Cli::command()
                .find_subcommand_mut(name)
                .expect(name)
                .render_long_help()
                .to_string()
        };
        let (mesh, quality) = (help("mesh"), help("quality"));
        for text in [&mesh, &quality] {
            for want in [
                "Q = 2*sqrt(6)*rho/h_max",
                "bad elements (Q < 0.1)",
                "good ones (Q > 0.4)",
                "\"0.0+\": some",
                "\"100.0-\": all but",
            ] {
                assert!(text.contains(want), "{want}: {text}");
            }
        }
        for want in [
            "local:   CCVDT, then the local stage: the flips of §5, by default alternated with Laplacian smoothing \
             and followed by the dihedral-angle clean-up",
            "-o writes the last stage of the main run (--until), never the baseline",
            "Without it surface vertices move only within flat axis-aligned faces",
            "in the dihedral-angle clean-up",
            "\"CCVDT + Local mesh\" is the paper's: flips only",
        ] {
            assert!(mesh.contains(want), "{want}: {mesh}");
        }
    }

    #[test]
    fn no_arguments_means_builtin_case() {
        assert!(parse(&[]).unwrap().command.is_none());
    }

    #[test]
    fn mesh_accepts_the_full_contract() {
        let cli = parse(&[
            "mesh",
            "cube.stl",
            "-o",
            "out.vtu",
            "--size",
            "0.05",
            "--until",
            "ccvdt",
            "--baseline",
            "--lloyd-iters",
            "200",
            "--lloyd-tol",
            "1e-4",
            "--density-exponent",
            "5",
            "--stats-json",
            "s.json",
            "--threads",
            "2",
            "--quiet",
        ])
        .unwrap();
        let Some(Command::Mesh(m)) = cli.command else {
            panic!("not mesh: {cli:?}")
        };
        assert_eq!(m.input.to_str(), Some("cube.stl"));
        assert_eq!(m.output.as_deref().and_then(|p| p.to_str()), Some("out.vtu"));
        assert_eq!(m.size, Some(0.05));
        assert_eq!(m.until, Some(cmd_mesh::Until::Ccvdt));
        assert!(m.baseline && m.quiet);
        assert_eq!(m.lloyd_iters, Some(200));
        assert_eq!(m.lloyd_tol, Some(1e-4));
        assert_eq!(m.density_exponent, Some(5.0));
        assert_eq!(m.threads, Some(2));
        assert!(m.sizing.is_none());
    }

    #[test]
    fn mesh_leaves_the_stage_to_the_case() {
        // No --until: the case's `until` (Config's default: local) decides.
        let Some(Command::Mesh(m)) = parse(&["mesh", "a.stl"]).unwrap().command else {
            panic!("not mesh")
        };
        assert_eq!(m.until, None);
        assert!(!m.baseline);
    }

    #[test]
    fn usage_errors_are_clap_errors() {
        for args in [
            &["mesh", "a.stl", "--size", "0.1", "--sizing", "h.sol"][..],
            &["mesh", "a.stl", "--size", "-1"],
            &["mesh", "a.stl", "--until", "never"],
            &["mesh", "a.stl", "--threads", "0"],
            &["mesh"],
            &["quality"],
            &["quality", "a.mesh", "--json", "--markdown"],
            &["quality", "a.mesh", "--bogus"],
            &["delaunay"],
            &["frobnicate"],
        ] {
            let e = parse(args).unwrap_err();
            assert!(e.use_stderr(), "{args:?}");
            assert_eq!(e.exit_code(), i32::from(EXIT_USAGE), "{args:?}");
        }
    }

    #[test]
    fn delaunay_and_quality_parse() {
        let Some(Command::Delaunay(d)) =
            parse(&["delaunay", "p.xyz", "-o", "t.mesh", "--stats-json", "s.json"])
                .unwrap()
                .command
        else {
            panic!("not delaunay")
        };
        assert_eq!(d.points.to_str(), Some("p.xyz"));
        assert!(d.output.is_some() && d.stats_json.is_some());
        let Some(Command::Quality(q)) = parse(&["quality", "m.mesh", "--json"]).unwrap().command else {
            panic!("not quality")
        };
        assert!(q.json && !q.markdown);
    }

    #[test]
    fn missing_inputs_are_bad_input() {
        for args in [&["mesh", "no-such.stl"][..], &["delaunay", "no-such.xyz"]] {
            let e = dispatch(parse(args).unwrap().command).unwrap_err();
            assert_eq!(e.exit_status(), error::EXIT_BAD_INPUT, "{args:?}");
            assert!(e.to_string().contains("no-such"), "{e}");
        }
    }
}
