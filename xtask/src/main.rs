//! `cargo xtask`: project automation. It only shells out to cargo.
//!
//! - `cargo xtask reproduce [--quick | --plan FILE] [--only E1,E3] [--seed N] [--jobs N]
//!   [--out DIR]` builds the experiment harness in release mode and runs the paper's experiments
//!   (or the user's own plan file); the exit status is the harness's (1 when the hypothesis check
//!   fails, 2 on bad input such as a plan file that does not fit the schema).
//! - `cargo xtask reproduce report [--out DIR]` regenerates the figures, `REPORT.md` and
//!   `summary.json` from the result files without re-running anything.
//! - `cargo xtask fuzz [--seconds N] [TARGET...]` runs the cargo-fuzz targets of `fuzz/` for N
//!   seconds each (see `fuzz.rs`); exit status 1 when one finds a crash.

mod fuzz;

use std::process::{Command, ExitCode};

const USAGE: &str = "\
usage: cargo xtask reproduce [--quick | --plan FILE] [--only E1,E3] [--seed N] [--jobs N]
                             [--out DIR] [--plain]
       cargo xtask reproduce report [--out DIR]

Runs the paper's experiments (kinedec-experiments, release build) and writes results, SVG
figures, REPORT.md, summary.json and manifest.json to DIR (default target/reproduce).
--plan FILE runs your own plan (JSON, the schema of crates/experiments/plans/full.json); a
file that does not fit gives one line naming the file and the field, and exit status 2.";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("reproduce") => reproduce(&args[1..]),
        Some("fuzz") => fuzz::fuzz(&args[1..]),
        Some("-h" | "--help") | None => {
            println!("{USAGE}\n\n{}", fuzz::USAGE);
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("xtask: unknown task '{other}'\n\n{USAGE}");
            ExitCode::from(2)
        }
    }
}

fn reproduce(args: &[String]) -> ExitCode {
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    let (sub, rest): (&str, &[String]) = match args.first().map(String::as_str) {
        Some("report") => ("report", &args[1..]),
        Some("run") => ("run", &args[1..]),
        _ => ("run", args),
    };
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let status = Command::new(cargo)
        .args([
            "run",
            "--release",
            "--package",
            "kinedec-experiments",
            "--bin",
            "kinedec-experiments",
            "--",
            sub,
        ])
        .args(rest)
        .status();
    match status {
        Ok(s) => match s.code() {
            Some(0) => ExitCode::SUCCESS,
            Some(c) => ExitCode::from(u8::try_from(c).unwrap_or(1)),
            None => {
                eprintln!("xtask: the harness was killed by a signal");
                ExitCode::from(1)
            }
        },
        Err(e) => {
            eprintln!("xtask: could not run cargo: {e}");
            ExitCode::from(2)
        }
    }
}
