//! Figures, `REPORT.md` and `summary.json`, generated from the result files only.
//!
//! One module per kind of study writes that study's section ([`offline`], [`online`], [`gmm`],
//! [`ik`], [`arms`]); [`hypothesis`] prints the hypothesis table, [`references`] sets measured numbers
//! beside those of the paper or an independent implementation (the references travel in the
//! plan, with the experiment), and [`Table`] is the one Markdown table helper. Every sentence
//! that states a number or a verdict is computed from the result files; the fixed prose here
//! explains only the method.

pub mod arms;
pub mod gmm;
pub mod hypothesis;
pub mod ik;
pub mod noise;
pub mod nonrigid;
pub mod offline;
pub mod online;
pub mod real;
pub mod references;
mod table;

use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

pub use hypothesis::hypothesis_table;
pub use table::{Align, Table};

use crate::Error;
use crate::hypothesis::HypothesisCheck;
use crate::manifest::Manifest;
use crate::results::{ExperimentResult, ResultFile, write_json, write_text};

/// `summary.json`: the headline numbers of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The plan's name.
    pub plan: String,
    /// Master seed.
    pub seed: u64,
    /// The hypothesis check (absent when no experiment configured one).
    pub hypothesis: Option<HypothesisCheck>,
    /// Per experiment, one line of outcome.
    pub experiments: BTreeMap<String, String>,
    /// The noise-floor study's headline run and its command line (absent without that study).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_floor: Option<noise::NoiseFloorSummary>,
}

/// The Markdown being written and the summary being filled, passed to each study's section.
#[derive(Debug)]
pub struct Page<'a> {
    /// The output folder (figures are written there).
    pub out: &'a Path,
    /// The Markdown body.
    pub md: String,
    /// The summary.
    pub summary: Summary,
}

impl Page<'_> {
    /// Sets the experiment's summary line.
    pub fn line(&mut self, id: &str, line: String) {
        self.summary.experiments.insert(id.to_owned(), line);
    }

    /// Appends `more` to the experiment's summary line (or starts it).
    pub fn append(&mut self, id: &str, more: &str) {
        match self.summary.experiments.get_mut(id) {
            Some(line) => {
                line.push_str("; ");
                line.push_str(more);
            }
            None => self.line(id, more.to_owned()),
        }
    }
}

/// Formats a length in mm with sensible digits.
pub fn mm(v: f64) -> String {
    if !v.is_finite() {
        "—".to_owned()
    } else if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else if v >= 0.1 {
        format!("{v:.2}")
    } else {
        format!("{v:.2e}")
    }
}

/// An optional number with `digits` decimals, `—` when absent.
pub fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".to_owned(), |v| format!("{v:.digits$}"))
}

/// How `ours` compares with `theirs` (sample counts): `"2.9 times as many as"`,
/// `"about as many as"` (within 20 %), `"0.45 times as many as"`.
pub fn times_as_many(ours: f64, theirs: f64) -> String {
    let r = ours / theirs;
    if (0.8..=1.25).contains(&r) {
        format!("about as many as ({r:.2}×)")
    } else {
        format!("{} times as many as", significant(r))
    }
}

/// Two significant digits, without exponent for ordinary ratios.
pub fn significant(v: f64) -> String {
    if v >= 10.0 {
        format!("{v:.0}")
    } else if v >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// The heading of an experiment's section.
fn heading(md: &mut String, f: &ResultFile) {
    let _ = writeln!(md, "## {} — {}\n", f.experiment.id, f.experiment.title);
}

/// Regenerates the figures, `REPORT.md` and `summary.json` in `out` from the result files
/// there (and `manifest.json` when present). Returns the summary.
pub fn generate(out: &Path) -> Result<Summary, Error> {
    let files = ResultFile::read_all(out)?;
    let manifest: Option<Manifest> = std::fs::read_to_string(out.join("manifest.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let (plan, seed) = files
        .first()
        .map_or(("none".to_owned(), 0), |f| (f.plan.clone(), f.seed));
    let mut page = Page {
        out,
        md: String::new(),
        summary: Summary {
            plan: plan.clone(),
            seed,
            hypothesis: None,
            experiments: BTreeMap::new(),
            noise_floor: None,
        },
    };
    for f in &files {
        heading(&mut page.md, f);
        match &f.result {
            ExperimentResult::GridStudy(r) => offline::section(f, r, &mut page)?,
            ExperimentResult::Online(r) => online::section(f, r, &mut page)?,
            ExperimentResult::Gmm(r) => gmm::section(f, r, &mut page)?,
            ExperimentResult::Ik(r) => ik::section(f, r, &mut page)?,
            ExperimentResult::Arms(r) => arms::section(f, r, &mut page)?,
            ExperimentResult::NonRigid(r) => nonrigid::section(f, r, &mut page)?,
            ExperimentResult::NoiseFloor(r) => noise::section(f, r, &mut page)?,
            ExperimentResult::RealArm(r) => real::section(f, r, &mut page)?,
        }
    }
    let mut md = String::new();
    let _ = writeln!(md, "# kinedec — the paper's experiments, reproduced\n");
    let _ = writeln!(
        md,
        "Plan `{plan}`, master seed {seed}. Generated from the result files in this folder by \
         `kinedec-experiments report` (`cargo xtask reproduce report`); every number below is \
         read from `<id>.json` (also `<id>.csv`).\n"
    );
    if let Some(m) = &manifest {
        let _ = writeln!(
            md,
            "Git revision `{}`{}, {} threads, total wall time {:.0} s ({}).\n",
            m.git_revision.as_deref().unwrap_or("unknown"),
            if m.git_dirty == Some(true) {
                " (with uncommitted changes)"
            } else {
                ""
            },
            m.threads,
            m.total_wall_time_s,
            m.wall_time_s
                .iter()
                .map(|(k, v)| format!("{k} {v:.0} s"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = writeln!(md, "## Summary\n");
    for (id, line) in &page.summary.experiments {
        let _ = writeln!(md, "- **{id}**: {line}");
    }
    md.push('\n');
    md.push_str(METHOD);
    md.push_str(&page.md);
    write_text(&out.join("REPORT.md"), &md)?;
    write_json(&out.join("summary.json"), &page.summary)?;
    Ok(page.summary)
}

/// How our measurements are made where the paper leaves it open. Method only: what each run
/// measured is stated, computed, in the experiment's own section.
const METHOD: &str = "## How we measure, where the paper leaves it open\n\n\
- **Test sets.** The paper's test configurations are not published; ours are uniform draws \
from a seeded generator (each section gives the count). Where the paper or an independent \
implementation reports numbers, the section sets ours beside them and states the difference.\n\
- **Mixed grids.** The paper does not say which joints of a mixed grid (e.g. 5⁵·4³) get the extra \
nodes. We give them to the joints nearest the base, in the single map and in each block.\n\
- **Sample counts.** We count every movement, reference movements included, and a movement \
repeated bit for bit is observed once. With the reference at the middle of the limits, a \
decomposition `q⁴+q⁴` costs `2q⁴ − 1` movements for odd `q` (the middle node is block 1's node, \
block 2's reference and block 2's node at once) and `2q⁴ + 1` for even `q` (one extra reference \
movement); the paper counts `2q⁴`.\n\
- **Matched `nd`.** The paper reads `nd` off its curves; we interpolate ours in log–log \
coordinates between the two measured decomposition points enclosing the single map's precision, \
on the curve's lower envelope.\n\
- **Small grids.** Maps with 1 or 2 nodes per joint are constant or linear per joint, and \
Gram–Schmidt distorts 2-node grids (docs/THEORY.md §9), so their precision need not fall with \
more samples; the hypothesis check counts only single maps above a sample threshold (given with \
the check).\n\
- **Online experiments.** The paper shows one run per method; we report mean ± std over several \
seeded runs and, per method, keep the rate with the best final error among those tried (each \
section lists them), so the comparison is fair to the single map.\n\
- **Beyond the paper.** Noise, least squares, arms beyond 12 joints, IK accuracy and the \
published arms are our own studies (docs/THEORY.md §8). A least-squares fit of a map with `N` nodes from `n` noisy movements \
has a noise part that falls roughly like `σ·√(N/n)`; a single map can only be fitted on grids of \
at most 10 000 nodes (dense normal equations). IK targets lie inside a central fraction of the \
limits so that they are reachable; IK minimises the *model's* residual, so its error on the true \
robot is bounded by the model's forward error near the solution.\n\n";
