//! The `kinedec-experiments` binary: `run` a plan, or regenerate the `report` from result files.
//!
//! stdout carries the hypothesis table and a short summary; stderr carries progress and
//! messages. Exit status: 0 on success, 1 when the hypothesis check fails, 2 on bad input or
//! any other error.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use kinedec_experiments::config::Plan;
use kinedec_experiments::learners::{GmmSpecs, GridSpecs};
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
        /// Master seed.
        #[arg(long, default_value_t = 2026)]
        seed: u64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Output folder.
        #[arg(long, default_value = "target/reproduce")]
        out: PathBuf,
        /// A plan as JSON instead of the built-in `full`/`quick` (see `plan`).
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
    /// Prints the built-in plan as JSON (a starting point for `run --plan`).
    Plan {
        /// The quick plan.
        #[arg(long)]
        quick: bool,
        /// Master seed.
        #[arg(long, default_value_t = 2026)]
        seed: u64,
    },
}

fn print_summary(summary: &Summary) {
    if let Some(h) = &summary.hypothesis {
        println!("Hypothesis check (E1): ln ns / ln(nd/2) at matched precision\n");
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
        Command::Plan { quick, seed } => {
            let plan = if quick {
                Plan::quick(seed)
            } else {
                Plan::full(seed)
            };
            println!("{}", serde_json::to_string_pretty(&plan)?);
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
            let mut plan = match plan {
                Some(path) => {
                    let text = std::fs::read_to_string(&path)
                        .with_context(|| format!("reading plan {}", path.display()))?;
                    serde_json::from_str::<Plan>(&text)
                        .with_context(|| format!("parsing plan {}", path.display()))?
                }
                None if quick => Plan::quick(seed),
                None => Plan::full(seed),
            };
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
            let outcome = run_plan(&plan, &GridSpecs, &GmmSpecs, &options)?;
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
