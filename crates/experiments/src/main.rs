//! The `kinedec-experiments` binary: `run` a plan, or regenerate the `report` from result files.
//!
//! stdout carries the hypothesis table and a short summary; stderr carries progress and
//! messages. Exit status: 0 on success, 1 when the hypothesis check fails, 2 on bad input or
//! any other error.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use kinedec_experiments::config::{Builtin, Plan};
use kinedec_experiments::progress::ProgressMode;
use kinedec_experiments::report::{self, Summary};
use kinedec_experiments::runner::{RunOptions, run_plan};

#[derive(Parser)]
#[command(
    name = "kinedec-experiments",
    version,
    about = "The paper's experiments: run, check, report"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs the experiments, writes results, figures, REPORT.md and checks the hypothesis.
    Run {
        /// The small plan (under 2 minutes) instead of the full one.
        #[arg(long)]
        quick: bool,
        /// Only these experiments, comma-separated (E1,E2,E3,E4,E5,T1).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Master seed (default: the plan's own, 2026 for the built-in plans).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Output folder.
        #[arg(long, default_value = "target/reproduce")]
        out: PathBuf,
        /// Your own plan file (JSON, the schema of `plans/full.json`) instead of the built-in
        /// `full`/`quick`; `plan --plan FILE` checks one without running it.
        #[arg(long, conflicts_with = "quick")]
        plan: Option<PathBuf>,
        /// Progress as plain lines even on a terminal.
        #[arg(long)]
        plain: bool,
    },
    /// Regenerates figures, REPORT.md and summary.json from the result files in `--out`.
    Report {
        /// The folder holding the result files.
        #[arg(long, default_value = "target/reproduce")]
        out: PathBuf,
    },
    /// Prints a plan as JSON: the built-in one (a starting point for `run --plan`), or a plan
    /// file checked and in canonical form.
    Plan {
        /// The quick plan.
        #[arg(long)]
        quick: bool,
        /// Master seed (default: the plan's own).
        #[arg(long)]
        seed: Option<u64>,
        /// Check and print this plan file instead of a built-in one.
        #[arg(long, conflicts_with = "quick")]
        plan: Option<PathBuf>,
    },
}

fn print_summary(summary: &Summary) {
    if let Some(h) = &summary.hypothesis {
        println!("Hypothesis check: ln ns / ln(nd/d) at matched precision\n");
        print!("{}", report::hypothesis_table(h));
        println!();
    }
    for (id, line) in &summary.experiments {
        println!("{id}: {line}");
    }
}

fn exit_for(summary: &Summary) -> ExitCode {
    match &summary.hypothesis {
        Some(h) if !h.holds => ExitCode::from(1),
        _ => ExitCode::SUCCESS,
    }
}

/// A plan file, or the built-in quick or full plan; `seed` replaces the plan's own.
fn choose_plan(
    file: Option<&std::path::Path>,
    quick: bool,
    seed: Option<u64>,
) -> anyhow::Result<Plan> {
    let plan = match file {
        Some(path) => Plan::load(path)?,
        None if quick => Plan::builtin(Builtin::Quick)?,
        None => Plan::builtin(Builtin::Full)?,
    };
    Ok(match seed {
        Some(s) => plan.with_seed(s),
        None => plan,
    })
}

fn main() -> ExitCode {
    match real_main() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("kinedec-experiments: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn real_main() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Command::Plan { quick, seed, plan } => {
            let plan = choose_plan(plan.as_deref(), quick, seed)?;
            println!("{}", plan.to_json());
            Ok(ExitCode::SUCCESS)
        }
        Command::Report { out } => {
            let summary = report::generate(&out)?;
            eprintln!("report written to {}", out.join("REPORT.md").display());
            print_summary(&summary);
            Ok(exit_for(&summary))
        }
        Command::Run {
            quick,
            only,
            seed,
            jobs,
            out,
            plan,
            plain,
        } => {
            let mut plan = choose_plan(plan.as_deref(), quick, seed)?;
            if !only.is_empty() {
                plan = plan.only(&only)?;
            }
            if let Some(j) = jobs {
                anyhow::ensure!(j >= 1, "--jobs must be at least 1");
                rayon::ThreadPoolBuilder::new()
                    .num_threads(j)
                    .build_global()
                    .context("setting up the thread pool")?;
            }
            let progress = if plain {
                ProgressMode::Lines
            } else {
                ProgressMode::detect()
            };
            eprintln!(
                "running plan '{}' (seed {}, {} threads): {} → {}",
                plan.name,
                plan.seed,
                rayon::current_num_threads(),
                plan.experiments
                    .iter()
                    .map(|e| e.id.as_str())
                    .collect::<Vec<_>>()
                    .join(","),
                out.display()
            );
            let options = RunOptions {
                out: out.clone(),
                progress,
                report: true,
            };
            let outcome = run_plan(&plan, &options)?;
            let total: f64 = outcome.wall_time_s.values().sum();
            eprintln!(
                "done in {total:.0} s; report: {}",
                out.join("REPORT.md").display()
            );
            match &outcome.summary {
                Some(s) => {
                    print_summary(s);
                    Ok(exit_for(s))
                }
                None => Ok(ExitCode::SUCCESS),
            }
        }
    }
}
