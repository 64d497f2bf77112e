//! What an experiment produces: serde result types, written as JSON and CSV per experiment.
//!
//! The result files are the single source of the figures and the report: `report` reads them
//! back and regenerates everything else without re-running anything.

use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use kinedec_core::ErrorStats;

use crate::Error;
use crate::config::{Arrangement, Experiment, Method, is_experiment_id};
use crate::grid::Grid;
use crate::hypothesis::{HypothesisCheck, Matched};

/// One experiment's results with the configuration that produced them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultFile {
    /// The plan's name (`full`, `quick`, …).
    pub plan: String,
    /// The master seed.
    pub seed: u64,
    /// The experiment's configuration.
    pub experiment: Experiment,
    /// What it measured.
    pub result: ExperimentResult,
}

/// The measured results, by experiment kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExperimentResult {
    /// Precision against samples (E1, E2, T1).
    GridStudy(GridStudyResult),
    /// Online learning curves (E3, E4).
    Online(OnlineResult),
    /// GMM precision against samples (E5).
    Gmm(GmmResult),
    /// Inverse kinematics scored on the true robot (T5).
    Ik(IkResult),
    /// The published arms: samples against precision per arm, basis and block count (T6).
    Arms(ArmsResult),
    /// Arms that are not rigid, calibration against learning.
    NonRigid(crate::nonrigid_study::NonRigidResult),
    /// Precision against movements under noise (docs/THEORY.md §11).
    NoiseFloor(crate::noise_study::NoiseFloorResult),
    /// A real robot's campaign: calibration against learning, held out by row (R1).
    RealArm(crate::real_study::RealArmResult),
}

/// One learned model and its test error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// Label, e.g. `5⁵·4³` or `4⁴+4⁴`.
    pub label: String,
    /// The grids, one per block (one for the single learner).
    pub grids: Vec<Grid>,
    /// Robot movements used, reference movements included.
    pub samples: usize,
    /// Test error (serialised in mm and degrees).
    pub stats: ErrorStats,
}

/// The samples the decomposition needs for the single learner's best precision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestMatch {
    /// The single learner's most precise grid.
    pub grid: String,
    /// Its samples.
    pub ns: usize,
    /// Its precision, mm.
    pub precision_mm: f64,
    /// Where that precision falls on the decomposition's curve.
    pub nd: Matched,
}

/// Results of a grid study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridStudyResult {
    /// Single-learner points, in config order.
    pub single: Vec<GridPoint>,
    /// Decomposition points, in config order.
    pub decomposed: Vec<GridPoint>,
    /// The hypothesis check, when configured.
    pub hypothesis: Option<HypothesisCheck>,
    /// The decomposition's samples at the single learner's best precision.
    pub best_match: Option<BestMatch>,
    /// For every single grid, the decomposition's interpolated samples at its precision and
    /// `ln ns / ln(nd/d)` for the study's `d` blocks (the hypothesis rows, for any `d`).
    pub matched: Vec<crate::hypothesis::HypothesisRow>,
    /// Decompositions with the exact trigonometric basis, in config order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exact: Vec<GridPoint>,
    /// Least-squares series: one per method and movements-per-node count.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub least_squares: Vec<LsSeries>,
    /// The other grid learners (C-PSOM, local PSOM): one series per learner and method.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<VariantSeries>,
}

/// Models of another grid learner on grids of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantSeries {
    /// The learner.
    pub learner: crate::config::VariantLearner,
    /// Single map or decomposition.
    pub method: Method,
    /// The models, in config order.
    pub points: Vec<GridPoint>,
}

/// Least-squares models fitted from `per_node` random movements per node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LsSeries {
    /// Single map or decomposition.
    pub method: Method,
    /// Random movements per node.
    pub per_node: usize,
    /// The models, in config order.
    pub points: Vec<GridPoint>,
}

/// Quantiles of a per-target quantity (mm, degrees or iterations).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    /// Mean.
    pub mean: f64,
    /// Median.
    pub q50: f64,
    /// 90 % quantile.
    pub q90: f64,
    /// 99 % quantile.
    pub q99: f64,
    /// Largest value.
    pub max: f64,
}

impl Quantiles {
    /// The quantiles of `values` (any order; NaN fields when empty).
    pub fn of(values: &[f64]) -> Self {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let q = |p| kinedec_core::quantile(&v, p);
        Self {
            mean: v.iter().sum::<f64>() / v.len() as f64,
            q50: q(0.5),
            q90: q(0.9),
            q99: q(0.99),
            max: q(1.0),
        }
    }
}

/// Inverse kinematics through one learned model: its own forward error, and the IK solutions
/// scored on the true robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkPoint {
    /// Label, e.g. `PSOM 5⁴+5⁴`.
    pub label: String,
    /// The learner: `PSOM`, `C-PSOM`, `trigonometric grid` or `GMM`.
    pub learner: String,
    /// Single map or decomposition.
    pub method: Method,
    /// Robot movements used to learn the model.
    pub samples: usize,
    /// The model's own forward error on the uniform test set.
    pub model: ErrorStats,
    /// `‖K(θ_ik) − T‖` on the true robot over the targets.
    pub true_robot: ErrorStats,
    /// Position error on the true robot per target, mm.
    pub position_mm: Quantiles,
    /// Orientation error on the true robot per target, degrees.
    pub orientation_deg: Quantiles,
    /// Levenberg–Marquardt iterations per target, over all its starts.
    pub iterations: Quantiles,
    /// Starts per target.
    pub starts: Quantiles,
    /// Mean residual of the IK solution on the model, mm (how well IK solved the model).
    pub model_residual_mean_mm: f64,
    /// Targets whose solve met the tolerances on the model.
    pub converged: usize,
    /// Targets solved on the true robot within the study's success bounds.
    pub successes: usize,
    /// Targets.
    pub targets: usize,
}

/// The IK study's models on one robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkRobotResult {
    /// The robot's name.
    pub name: String,
    /// Its joints.
    pub dof: usize,
    /// One entry per model, in config order.
    pub points: Vec<IkPoint>,
}

/// Results of an IK study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkResult {
    /// One entry per robot, in config order.
    pub robots: Vec<IkRobotResult>,
}

/// One joint of a published arm as the arms study moves it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmJoint {
    /// The URDF joint name.
    pub name: String,
    /// `revolute`, `continuous` or `prismatic` (as the URDF states it).
    pub kind: String,
    /// The range the study uses, `[lo, hi]` (radians or metres).
    pub range: [f64; 2],
}

/// One learned model of an arm and its test error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmPoint {
    /// Nodes per joint of the sweep (rotary joints; see the basis for prismatic ones).
    pub nodes: usize,
    /// Label of the block grids, e.g. `5⁴+5³`.
    pub label: String,
    /// Robot movements used, reference movements included.
    pub samples: usize,
    /// Test error (serialised in mm and degrees).
    pub stats: ErrorStats,
}

/// One curve of the arms study: one basis, one block split, node counts increasing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmSeries {
    /// The per-joint basis.
    pub basis: crate::config::GridBasis,
    /// Joints per block (one entry: the single map).
    pub blocks: Vec<usize>,
    /// The models, nodes increasing.
    pub points: Vec<ArmPoint>,
    /// Nodes of the next grid of the sweep when it was not learned because it exceeds the
    /// size budget (`None`: the curve ended at the finest target or at the end of the sweep).
    pub over_budget: Option<usize>,
}

impl ArmSeries {
    /// The first model of the curve whose mean position error is at most `target_mm`.
    pub fn first_reaching(&self, target_mm: f64) -> Option<&ArmPoint> {
        self.points
            .iter()
            .find(|p| p.stats.position_mean_mm() <= target_mm)
    }

    /// Whether the curve is the single map.
    pub fn is_single(&self) -> bool {
        self.blocks.len() == 1
    }
}

/// One published arm: its joints as used, and every curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmResult {
    /// The arm's name from the plan.
    pub name: String,
    /// The URDF file as the plan names it.
    pub urdf: String,
    /// The chain's joints, base first, with the study's ranges.
    pub joints: Vec<ArmJoint>,
    /// The curves, in plan order (bases outer, block counts inner).
    pub series: Vec<ArmSeries>,
}

/// Results of the published-arms study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmsResult {
    /// One entry per arm, in plan order.
    pub arms: Vec<ArmResult>,
}

/// One learning curve: mean ± std over the runs at each checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OnlineCurve {
    /// Which model adapts, and which of its blocks.
    pub method: OnlineMethod,
    /// Per-block (or the single learner's) rates.
    pub rates: Vec<f64>,
    /// Whether this is the rate chosen (best final error) for its method.
    pub chosen: bool,
    /// Mean over runs of the test mean position error, mm, per checkpoint.
    pub mean_mm: Vec<f64>,
    /// Standard deviation over runs, mm, per checkpoint.
    pub std_mm: Vec<f64>,
}

/// Who adapts in an online run: every block of the decomposition, one block only, or the
/// single map. Written as `decomposition`, `N1 only` (block 1, counted from the base) and
/// `single`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum OnlineMethod {
    /// Algorithm 3 with all blocks learning.
    Decomposition,
    /// Algorithm 3 with only this block (0-based) learning.
    Only(usize),
    /// The single map's NLMS.
    Single,
}

impl std::fmt::Display for OnlineMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OnlineMethod::Decomposition => f.write_str("decomposition"),
            OnlineMethod::Only(j) => write!(f, "N{} only", j + 1),
            OnlineMethod::Single => f.write_str("single"),
        }
    }
}

impl TryFrom<String> for OnlineMethod {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        match s.as_str() {
            "decomposition" => Ok(Self::Decomposition),
            "single" => Ok(Self::Single),
            _ => s
                .strip_prefix('N')
                .and_then(|r| r.strip_suffix(" only"))
                .and_then(|n| n.parse::<usize>().ok())
                .filter(|n| *n >= 1)
                .map(|n| Self::Only(n - 1))
                .ok_or_else(|| {
                    format!("'{s}' is not an online method (decomposition, N1 only, …, single)")
                }),
        }
    }
}

impl From<OnlineMethod> for String {
    fn from(m: OnlineMethod) -> String {
        m.to_string()
    }
}

/// A qualitative claim of the paper and whether our numbers support it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    /// The claim.
    pub claim: String,
    /// Whether it holds here.
    pub holds: bool,
    /// The numbers behind the verdict.
    pub evidence: String,
}

/// Results of an online study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OnlineResult {
    /// Offline model of the intact robot, tested on the intact robot: single.
    pub intact_single: GridPoint,
    /// Offline model of the intact robot, tested on the intact robot: decomposition.
    pub intact_decomposed: GridPoint,
    /// Online samples at each checkpoint (0 = before adaptation, on the deformed robot).
    pub checkpoints: Vec<usize>,
    /// The curves.
    pub curves: Vec<OnlineCurve>,
    /// The paper's claims checked.
    pub claims: Vec<Claim>,
}

/// One GMM model and its test error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GmmPoint {
    /// Single GMM or decomposition.
    pub method: Method,
    /// How the training inputs were arranged.
    pub arrangement: Arrangement,
    /// Label: grid(s) or sample counts.
    pub label: String,
    /// Robot movements used.
    pub samples: usize,
    /// Components chosen by validation, per block.
    pub components: Vec<usize>,
    /// Validation mean position error of the chosen count, mm.
    pub validation_mm: f64,
    /// Test error.
    pub stats: ErrorStats,
}

/// Results of a GMM study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GmmResult {
    /// All points.
    pub points: Vec<GmmPoint>,
}

fn stats_header() -> &'static str {
    "mean_mm,std_mm,p95_mm,max_mm,mean_deg,p95_deg,max_deg"
}

fn stats_csv(s: &ErrorStats) -> String {
    format!(
        "{},{},{},{},{},{},{}",
        s.position_mean_mm(),
        s.position_std_mm(),
        s.position_q95_mm(),
        s.position_max_mm(),
        s.orientation_mean_deg(),
        s.orientation_q95_deg(),
        s.orientation_max_deg()
    )
}

impl ResultFile {
    /// The CSV form: one row per model (grid studies, GMM) or per checkpoint and curve (online).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        match &self.result {
            ExperimentResult::GridStudy(r) => {
                let _ = writeln!(out, "method,grids,samples,{}", stats_header());
                let ls: Vec<(String, &Vec<GridPoint>)> = r
                    .least_squares
                    .iter()
                    .map(|l| (format!("{} LS x{}", l.method, l.per_node), &l.points))
                    .chain(
                        r.variants
                            .iter()
                            .map(|v| (format!("{} {}", v.method, v.learner.label()), &v.points)),
                    )
                    .collect();
                let all = [
                    ("single".to_owned(), &r.single),
                    ("decomposition".to_owned(), &r.decomposed),
                    ("exact decomposition".to_owned(), &r.exact),
                ];
                for (method, pts) in all.into_iter().chain(ls) {
                    for p in pts {
                        let grids: Vec<String> = p.grids.iter().map(Grid::to_string).collect();
                        let _ = writeln!(
                            out,
                            "{method},{},{},{}",
                            grids.join("+"),
                            p.samples,
                            stats_csv(&p.stats)
                        );
                    }
                }
            }
            ExperimentResult::Ik(r) => {
                let _ = writeln!(
                    out,
                    "robot,model,learner,method,samples,targets,successes,converged,\
                     iterations_mean,iterations_max,starts_mean,true_position_q50_mm,\
                     true_position_q99_mm,true_orientation_q50_deg,true_orientation_q99_deg,\
                     model_residual_mean_mm,model_{},true_{}",
                    stats_header().replace(',', ",model_"),
                    stats_header().replace(',', ",true_")
                );
                for rb in &r.robots {
                    for p in &rb.points {
                        let _ = writeln!(
                            out,
                            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                            rb.name.replace(',', ";"),
                            p.label,
                            p.learner,
                            p.method,
                            p.samples,
                            p.targets,
                            p.successes,
                            p.converged,
                            p.iterations.mean,
                            p.iterations.max,
                            p.starts.mean,
                            p.position_mm.q50,
                            p.position_mm.q99,
                            p.orientation_deg.q50,
                            p.orientation_deg.q99,
                            p.model_residual_mean_mm,
                            stats_csv(&p.model),
                            stats_csv(&p.true_robot)
                        );
                    }
                }
            }
            ExperimentResult::Online(r) => {
                let _ = writeln!(out, "method,rates,chosen,samples,mean_mm,std_mm");
                for c in &r.curves {
                    let rates: Vec<String> = c.rates.iter().map(f64::to_string).collect();
                    for (i, n) in r.checkpoints.iter().enumerate() {
                        let _ = writeln!(
                            out,
                            "{},{},{},{n},{},{}",
                            c.method,
                            rates.join("/"),
                            c.chosen,
                            c.mean_mm.get(i).copied().unwrap_or(f64::NAN),
                            c.std_mm.get(i).copied().unwrap_or(f64::NAN)
                        );
                    }
                }
            }
            ExperimentResult::NoiseFloor(r) => out.push_str(&r.to_csv()),
            ExperimentResult::RealArm(r) => out.push_str(&r.to_csv()),
            ExperimentResult::Arms(r) => {
                let _ = writeln!(
                    out,
                    "arm,basis,blocks,nodes,grids,samples,{}",
                    stats_header()
                );
                for a in &r.arms {
                    for s in &a.series {
                        let blocks: Vec<String> = s.blocks.iter().map(usize::to_string).collect();
                        for p in &s.points {
                            let _ = writeln!(
                                out,
                                "{},{},{},{},{},{},{}",
                                a.name,
                                s.basis.label(),
                                blocks.join("+"),
                                p.nodes,
                                p.label,
                                p.samples,
                                stats_csv(&p.stats)
                            );
                        }
                    }
                }
            }
            ExperimentResult::NonRigid(r) => out.push_str(&r.to_csv()),
            ExperimentResult::Gmm(r) => {
                let _ = writeln!(
                    out,
                    "method,arrangement,label,samples,components,validation_mm,{}",
                    stats_header()
                );
                for p in &r.points {
                    let k: Vec<String> = p.components.iter().map(usize::to_string).collect();
                    let _ = writeln!(
                        out,
                        "{},{},{},{},{},{},{}",
                        p.method,
                        p.arrangement,
                        p.label,
                        p.samples,
                        k.join("+"),
                        p.validation_mm,
                        stats_csv(&p.stats)
                    );
                }
            }
        }
        out
    }

    /// Writes `<id>.json` and `<id>.csv` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        let id = &self.experiment.id;
        write_json(&dir.join(format!("{id}.json")), self)?;
        write_text(&dir.join(format!("{id}.csv")), &self.to_csv())
    }

    /// Reads every `E*.json` / `T*.json` result file in `dir`, sorted by file name.
    pub fn read_all(dir: &Path) -> Result<Vec<ResultFile>, Error> {
        let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
            path: dir.to_owned(),
            source,
        })?;
        let mut paths: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|x| x == "json")
                    && p.file_stem()
                        .and_then(|s| s.to_str())
                        .is_some_and(is_experiment_id)
            })
            .collect();
        paths.sort();
        paths
            .iter()
            .map(|p| {
                let text = std::fs::read_to_string(p).map_err(|source| Error::Io {
                    path: p.clone(),
                    source,
                })?;
                serde_json::from_str(&text).map_err(|source| Error::Json {
                    path: p.clone(),
                    source,
                })
            })
            .collect()
    }
}

/// Writes `value` as pretty JSON (plus a final newline).
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), Error> {
    let mut text = serde_json::to_string_pretty(value).map_err(|source| Error::Json {
        path: path.to_owned(),
        source,
    })?;
    text.push('\n');
    write_text(path, &text)
}

/// Writes a text file atomically (`kinedec_core::atomic::write_atomic`: a temporary file beside it,
/// synced, renamed over it), creating its directory; an interrupted or failed write leaves the
/// old file as it was. Every file the harness writes goes through here.
pub fn write_text(path: &Path, text: &str) -> Result<(), Error> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_owned(),
            source,
        })?;
    }
    kinedec_core::atomic::write_atomic(path, text.as_bytes()).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn online_methods_read_and_write_their_names() {
        for (m, name) in [
            (OnlineMethod::Decomposition, "\"decomposition\""),
            (OnlineMethod::Only(0), "\"N1 only\""),
            (OnlineMethod::Only(11), "\"N12 only\""),
            (OnlineMethod::Single, "\"single\""),
        ] {
            assert_eq!(serde_json::to_string(&m).expect("serialise"), name);
            assert_eq!(
                serde_json::from_str::<OnlineMethod>(name).expect("parse"),
                m
            );
        }
        for bad in ["\"N0 only\"", "\"N1\"", "\"both\""] {
            assert!(serde_json::from_str::<OnlineMethod>(bad).is_err(), "{bad}");
        }
    }
}
