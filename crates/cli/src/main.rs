//! The `kinedec` command line: argument parsing and dispatch; one module per subcommand.
//!
//! Adding a subcommand: write `src/<name>.rs` with a `#[derive(clap::Args)] pub struct
//! <Name>Args` and `pub fn run(args: <Name>Args) -> anyhow::Result<()>`, declare the module
//! below, add a variant to [`Command`] and an arm to the `match` in [`main`]. Shared
//! helpers live in [`io`] (loading robots, reading joint vectors, writing poses, errors) and
//! [`common`] (models: loading, test sets, errors against the true robot, JSON results).
//!
//! Conventions every subcommand follows: stdout carries data only, stderr messages; any
//! failure is one line `kinedec: error: …` on stderr and exit status 2 (see [`io::finish`]).

mod adapt;
mod bag;
mod chain;
mod common;
mod eval;
mod fk;
mod free;
mod ik;
mod io;
mod learn;
mod observations;
mod plan;
mod source;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// Learn robot kinematics from end-effector observations, decomposed into sub-chains.
#[derive(Debug, Parser)]
#[command(
    name = "kinedec",
    version,
    about = "Learn robot forward kinematics from end-effector observations, decomposed into sub-chains",
    long_about = "kinedec learns the forward kinematics of serial robots from end-effector pose \
observations only (no markers on intermediate links), decomposing the chain into sub-chains \
that each need far fewer samples (Ulbrich, Ruiz de Angulo, Asfour, Torras).\n\n\
Robots are JSON files (docs/THEORY.md §10: standard or modified DH, revolute and prismatic joints, \
offsets, limits, base and tool; SI units), built-in presets, the serial chain of a URDF file \
(--urdf), a live robot behind a driver (--driver, docs/DRIVER.md) or recorded observations \
(--observations). Data goes to stdout as JSON, \
messages to stderr; bad input exits with status 2 and one line saying what is wrong.",
    after_help = "Example:\n  echo '[[0,0,0,0,0,0,0,0]]' | kinedec fk --preset paper-arm-8"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands; one module each.
#[derive(Debug, Subcommand)]
enum Command {
    #[command(about = fk::ABOUT, long_about = fk::LONG_ABOUT, after_help = fk::AFTER_HELP)]
    Fk(fk::FkArgs),
    #[command(about = learn::ABOUT, long_about = learn::LONG_ABOUT, after_help = learn::AFTER_HELP)]
    Learn(learn::LearnArgs),
    #[command(about = eval::ABOUT, long_about = eval::LONG_ABOUT, after_help = eval::AFTER_HELP)]
    Eval(eval::EvalArgs),
    #[command(about = ik::ABOUT, long_about = ik::LONG_ABOUT, after_help = ik::AFTER_HELP)]
    Ik(ik::IkArgs),
    #[command(about = adapt::ABOUT, long_about = adapt::LONG_ABOUT, after_help = adapt::AFTER_HELP)]
    Adapt(adapt::AdaptArgs),
    #[command(about = plan::ABOUT, long_about = plan::LONG_ABOUT, after_help = plan::AFTER_HELP)]
    Plan(plan::PlanArgs),
    #[command(about = chain::ABOUT, long_about = chain::LONG_ABOUT, after_help = chain::AFTER_HELP)]
    Chain(chain::ChainArgs),
    #[command(about = observations::ABOUT, long_about = observations::LONG_ABOUT, after_help = observations::AFTER_HELP)]
    Observations(observations::ObservationsArgs),
}

fn main() -> ExitCode {
    io::install_panic_hook();
    // Calibration is a learner of its own crate (it needs the nominal chain): register it so
    // `--learner calib` chooses it and its model files load.
    if let Err(e) = kinedec_calib::register() {
        return io::finish(Err(e.into()));
    }
    let cli = match command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(cli) => cli,
        Err(e) => return io::clap_exit(e, &help_hint()),
    };
    let result = match cli.command {
        Command::Fk(args) => fk::run(args),
        Command::Learn(args) => learn::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Ik(args) => ik::run(args),
        Command::Adapt(args) => adapt::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Chain(args) => chain::run(args),
        Command::Observations(args) => observations::run(args),
    };
    io::finish(result)
}

/// The parser: the derived one, with `plan`'s `--out` (learn's model file) optional.
fn command() -> clap::Command {
    Cli::command().mut_subcommand("plan", |plan| {
        plan.mut_arg("out", |out| {
            out.required(false)
                .help("Write the plan to FILE instead of stdout")
        })
    })
}

/// `kinedec SUB --help` when the first argument names a subcommand, else `kinedec --help`.
fn help_hint() -> String {
    match std::env::args().nth(1) {
        Some(sub) if command().find_subcommand(&sub).is_some() => {
            format!("kinedec {sub} --help")
        }
        _ => "kinedec --help".to_owned(),
    }
}
