//! The experiment harness of kinedec: the paper's results, regenerated, plotted and checked.
//!
//! The paper ("General Robot Kinematics Decomposition without Intermediate Markers") makes a
//! quantitative claim — a 2-way decomposition needs about `2·√ns` samples where a single
//! learner needs `ns` — and several qualitative ones about online adaptation. A claim like that
//! is only worth something when anyone can re-run the measurement and get the same numbers, so
//! this crate treats the experiments as *data*:
//!
//! * [`config`] is the plan schema, one module per kind of study (offline grid studies, online
//!   adaptation, Gaussian mixtures, inverse kinematics, the published arms) with that study's
//!   validation; the paper's parameters are the data files `plans/full.json` and
//!   `plans/quick.json`, and a user's own plan file goes through the same loader;
//! * [`runner`] runs any plan through the decomposition core (`kinedec-core`) — the harness
//!   never re-implements the decomposition — in parallel, with per-task seeds derived from the
//!   master seed ([`seeds`]) so the result files are byte-identical whatever the thread count;
//! * [`results`] are the JSON/CSV files each experiment writes, and the *only* input of
//!   [`report`], which draws the SVG figures ([`plot`]), writes `REPORT.md` beside the paper's
//!   numbers and `summary.json`;
//! * [`hypothesis`] is the check of docs/THEORY.md §7: the ratio `ln ns / ln(nd/2)` at matched precision,
//!   which must average to `2 ± 0.2`.
//!
//! `cargo xtask reproduce` drives the `kinedec-experiments` binary built from this crate.
#![deny(missing_docs)]

pub mod arms_study;
pub mod config;
mod error;
pub mod gmm_study;
pub mod grid;
pub mod hypothesis;
pub mod ik_study;
pub mod learners;
pub mod manifest;
pub mod noise_study;
pub mod nonrigid_study;
pub mod offline;
pub mod online;
pub mod plot;
pub mod progress;
pub mod real_study;
pub mod report;
pub mod results;
pub mod runner;
pub mod seeds;
pub mod testset;

pub use error::Error;
