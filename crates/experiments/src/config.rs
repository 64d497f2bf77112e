//! The experiments as data: serde configurations with the paper's parameters, `full` and `quick`.

use serde::{Deserialize, Serialize};

use crate::Error;
use crate::grid::Grid;

/// A whole run: a master seed and the experiments to run, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// `full` or `quick` (or a user's name for a custom plan).
    pub name: String,
    /// Master seed; every task's seed is derived from it ([`crate::seeds`]).
    pub seed: u64,
    /// The experiments.
    pub experiments: Vec<Experiment>,
}

/// One experiment: an id (`E1` …), a title, and what to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Experiment {
    /// Short id used for file names and `--only`, e.g. `E1`.
    pub id: String,
    /// Human-readable title, e.g. `Table I, Figs 2–5: 8 DOF offline`.
    pub title: String,
    /// What to run.
    pub kind: ExperimentKind,
}

/// The kinds of experiment the runner knows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExperimentKind {
    /// Offline precision against samples, single grid learner against a decomposition (E1, E2,
    /// and the trigonometric-basis study).
    GridStudy(GridStudy),
    /// Online adaptation to a deformed robot (E3, E4).
    Online(OnlineStudy),
    /// Gaussian mixtures, single against decomposition (E5).
    Gmm(GmmStudy),
    /// Inverse kinematics on learned models, scored on the true robot (SPEC §3).
    Ik(IkStudy),
}

/// Inverse kinematics (full pose) on learned decompositions: targets are the true poses of
/// random configurations inside a fraction of the limits (so they are reachable), and the
/// solution is scored on the *true* robot, `‖K(θ_ik) − T‖`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkStudy {
    /// The robot.
    pub robot: RobotSpec,
    /// The decompositions (block grids), one model each.
    pub decomposed: Vec<Vec<Grid>>,
    /// Number of targets.
    pub targets: usize,
    /// Targets come from configurations uniform in this fraction of each joint's range,
    /// centred (e.g. 0.8).
    pub target_fraction: f64,
    /// Uniform random test configurations for the model's own forward error.
    pub test_points: usize,
    /// IK starts per target (the first at the middle of the ranges).
    pub starts: usize,
    /// Levenberg–Marquardt iterations per start.
    pub max_iterations: usize,
}

/// Which simulated robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotSpec {
    /// `n` segments with α = 90°, a = 200 mm, d = 0, joints ±45° (SPEC §7).
    PaperArm {
        /// Number of joints.
        dof: usize,
    },
    /// The GMM variant: a = 100 mm, joints ±22.5°.
    PaperGmmArm {
        /// Number of joints.
        dof: usize,
    },
}

impl RobotSpec {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        match *self {
            RobotSpec::PaperArm { dof } | RobotSpec::PaperGmmArm { dof } => dof,
        }
    }

    /// A label for reports.
    pub fn label(&self) -> String {
        match *self {
            RobotSpec::PaperArm { dof } => {
                format!("paper arm, {dof} DOF (a = 200 mm, α = 90°, ±45°)")
            }
            RobotSpec::PaperGmmArm { dof } => {
                format!("paper GMM arm, {dof} DOF (a = 100 mm, α = 90°, ±22.5°)")
            }
        }
    }
}

/// The per-joint basis of a grid learner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GridBasis {
    /// The paper's PSOM: Lagrange polynomials on equidistant nodes, ends included.
    Equidistant,
    /// C-PSOM: Lagrange polynomials on Chebyshev zeros.
    Chebyshev,
    /// The exact trigonometric basis `1, cos θ, sin θ` (SPEC §8).
    Trigonometric,
}

impl GridBasis {
    /// A label for reports.
    pub fn label(&self) -> &'static str {
        match self {
            GridBasis::Equidistant => "PSOM",
            GridBasis::Chebyshev => "C-PSOM",
            GridBasis::Trigonometric => "trigonometric grid",
        }
    }
}

/// Settings of the hypothesis check (SPEC §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HypothesisSpec {
    /// Only single grids with at least this many samples count.
    pub min_ns: f64,
    /// Accepted band of the mean ratio.
    pub band: [f64; 2],
    /// Fewest counted rows for the check to be meaningful.
    pub min_rows: usize,
}

/// Offline precision against samples: a single grid learner over `single` grids, and a
/// decomposition over `decomposed` (one grid per block; block sizes are the grids' lengths).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridStudy {
    /// The robot.
    pub robot: RobotSpec,
    /// The learner's basis.
    pub basis: GridBasis,
    /// Uniform random test configurations.
    pub test_points: usize,
    /// The single learner's grids (each over all joints).
    pub single: Vec<Grid>,
    /// The decomposition's grids, one list of block grids per point of the curve.
    pub decomposed: Vec<Vec<Grid>>,
    /// Run the hypothesis check on the two curves (E1).
    pub hypothesis: Option<HypothesisSpec>,
    /// Gaussian observation noise on the training movements (the test set stays exact).
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// Least-squares fits from more random movements than nodes, besides the interpolating
    /// grids above (SPEC §8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub least_squares: Option<LeastSquaresSpec>,
    /// Decompositions learned with the exact trigonometric basis (SPEC §8), besides the
    /// study's own basis (block grids, normally 3 nodes per revolute joint).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exact: Vec<Vec<Grid>>,
}

/// Least-squares PSOM fits (SPEC §8): every block (or the single map) is fitted from
/// `per_node × nodes` uniformly random movements instead of one movement per node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeastSquaresSpec {
    /// Movements per node, e.g. 4 and 16: one series of models per entry.
    pub per_node: Vec<usize>,
    /// Single grids (at most 10 000 nodes: the fit is a dense `N × N` solve).
    pub single: Vec<Grid>,
    /// Decompositions (block grids).
    pub decomposed: Vec<Vec<Grid>>,
}

/// Gaussian observation noise of the simulated robot while learning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseSpec {
    /// Standard deviation of the position noise per axis, mm.
    pub position_mm: f64,
    /// Standard deviation of the orientation noise, degrees.
    pub orientation_deg: f64,
}

/// A deformation of the robot after the offline models were learned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Deformation {
    /// The last link (tool) longer by this many metres along its x axis (E3: 0.4 m).
    ToolExtension {
        /// Extra length, metres.
        metres: f64,
    },
    /// The same constant offset on every encoder (E4: 10° = 0.1745 rad).
    EncoderOffsets {
        /// Offset, radians.
        radians: f64,
    },
}

impl Deformation {
    /// A label for reports.
    pub fn label(&self) -> String {
        match *self {
            Deformation::ToolExtension { metres } => {
                format!("last link {:+.0} mm", metres * 1e3)
            }
            Deformation::EncoderOffsets { radians } => {
                format!("{:+.1}° on every encoder", radians.to_degrees())
            }
        }
    }
}

/// Online adaptation (Algorithm 3) after a deformation, against the single learner's NLMS.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OnlineStudy {
    /// The intact robot the offline models are learned on.
    pub robot: RobotSpec,
    /// What changes afterwards.
    pub deformation: Deformation,
    /// The single PSOM's grid (paper: 5⁵).
    pub single: Grid,
    /// The decomposition's block grids (paper: 5³ + 5²).
    pub decomposed: Vec<Grid>,
    /// Online samples per run (paper: 1500).
    pub samples: usize,
    /// Evaluate the test error every this many samples.
    pub eval_every: usize,
    /// Uniform random test configurations.
    pub test_points: usize,
    /// Independent runs (sample sequences); curves are mean ± std over them.
    pub seeds: usize,
    /// Per-block rates of Algorithm 3 with all blocks learning (paper: 0.5, 0.5).
    pub rates: Vec<f64>,
    /// Rates tried when only one block learns (best reported).
    pub only_rates: Vec<f64>,
    /// Rates tried for the single PSOM's NLMS (paper's fairness: best of 0.25, 0.5, 1).
    pub single_rates: Vec<f64>,
}

/// How the GMM training inputs are arranged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arrangement {
    /// On a grid (as the paper's Fig. 10).
    Grid,
    /// Uniform random inside the limits.
    Random,
}

/// EM settings of the GMM fits (iterations and tolerance are `kinedec-gmm`'s defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmSettings {
    /// Added to covariance diagonals.
    pub reg_covar: f64,
    /// Restarts.
    pub n_init: usize,
}

/// Single GMM against a decomposition of GMMs (E5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GmmStudy {
    /// The robot (paper: 8 DOF, a = 100 mm, ±22.5°).
    pub robot: RobotSpec,
    /// Uniform random test configurations.
    pub test_points: usize,
    /// Uniform random validation configurations for choosing the component count.
    pub validation_points: usize,
    /// Grid-arranged single GMMs.
    pub single_grids: Vec<Grid>,
    /// Grid-arranged decompositions (block grids).
    pub decomposed_grids: Vec<Vec<Grid>>,
    /// Random-arranged single GMMs: sample counts.
    pub single_random: Vec<usize>,
    /// Random-arranged decompositions: samples per block, with these block sizes.
    pub decomposed_random: Vec<usize>,
    /// Block sizes of the random-arranged decomposition (paper: 4, 4).
    pub blocks: Vec<usize>,
    /// Candidate samples-per-component ratios; the count `K ≈ samples / ratio` is chosen by
    /// validation error among them.
    pub samples_per_component: Vec<f64>,
    /// Bounds on `K`.
    pub components: [usize; 2],
    /// EM settings.
    pub em: EmSettings,
}

fn grids(specs: &[&str]) -> Vec<Grid> {
    specs
        .iter()
        .map(|s| s.parse().unwrap_or_else(|e| panic!("preset grid {s}: {e}")))
        .collect()
}

/// `count` identical block grids of `q + 1` nodes on the first `k` of `size` joints and `q`
/// on the rest, for the `(q, k)` pairs given.
fn block_series(pairs: &[(usize, usize)], size: usize, count: usize) -> Vec<Vec<Grid>> {
    pairs
        .iter()
        .map(|&(q, k)| {
            let g = Grid::mixed(q, k, size).unwrap_or_else(|e| panic!("preset {q},{k}: {e}"));
            vec![g; count]
        })
        .collect()
}

/// `(q, k)` for q in `lo..hi` and k in `0..4`, then `(hi, 0)`: every mixed block grid between
/// `lo⁴` and `hi⁴`.
fn mixed_pairs(lo: usize, hi: usize, step_k: usize) -> Vec<(usize, usize)> {
    let mut v: Vec<(usize, usize)> = (lo..hi)
        .flat_map(|q| (0..4).step_by(step_k).map(move |k| (q, k)))
        .collect();
    v.push((hi, 0));
    v
}

const E1_TITLE: &str = "Table I, Figs 2–5: 8 DOF, single PSOM against the 4+4 decomposition";
const E2_TITLE: &str = "Fig. 6: 12 DOF, single PSOM against the recursive 4+4+4 decomposition";
const E3_TITLE: &str = "Figs 7–8: 5 DOF online adaptation to a 400 mm longer last link";
const E4_TITLE: &str = "Fig. 9: 5 DOF online adaptation to +10° on every encoder";
const E5_TITLE: &str = "Fig. 10: GMM, 8 DOF (a = 100 mm, ±22.5°), single against 4+4";
const T1_TITLE: &str =
    "Beyond the paper: the exact trigonometric basis on the 8 DOF arm, 2, 4 and 8 blocks";
const T2_TITLE: &str = "Beyond the paper: C-PSOM (Chebyshev nodes) on the 8 DOF arm";
const T3_TITLE: &str = "Beyond the paper: noisy observations (σ = 1 mm per axis, 0.1°) on the \
                        8 DOF arm, interpolation and least squares";
const T4_TITLE: &str = "Beyond the paper: a hyper-redundant 24 DOF arm, recursive decompositions into 6, 8 and 12 blocks";
const T5_TITLE: &str =
    "Beyond the paper: inverse kinematics on learned 4+4 models, error on the true 8 DOF robot";

/// The noisy study: interpolating grids plus least-squares fits from `per_node` random
/// movements per node on `ls_single` and `ls_pairs`.
fn noisy(
    single: &[&str],
    pairs: &[(usize, usize)],
    ls: (&[usize], &[&str], &[(usize, usize)]),
    test_points: usize,
) -> Experiment {
    Experiment {
        id: "T3".into(),
        title: T3_TITLE.into(),
        kind: ExperimentKind::GridStudy(GridStudy {
            robot: RobotSpec::PaperArm { dof: 8 },
            basis: GridBasis::Equidistant,
            test_points,
            single: grids(single),
            decomposed: block_series(pairs, 4, 2),
            hypothesis: None,
            noise: Some(NoiseSpec {
                position_mm: 1.0,
                orientation_deg: 0.1,
            }),
            least_squares: Some(LeastSquaresSpec {
                per_node: ls.0.to_vec(),
                single: grids(ls.1),
                decomposed: block_series(ls.2, 4, 2),
            }),
            exact: Vec::new(),
        }),
    }
}

/// The 24 DOF study: `q` nodes per joint for each `q` in `nodes`, in `d` blocks of `24/d`
/// joints for each `d` in `splits`; the exact trigonometric basis on the same splits.
fn hyper(nodes: &[usize], splits: &[usize], test_points: usize) -> Experiment {
    const N: usize = 24;
    let uniform = |q: usize, d: usize| {
        let g = Grid::mixed(q, 0, N / d).unwrap_or_else(|e| panic!("preset {q}, {d}: {e}"));
        vec![g; d]
    };
    Experiment {
        id: "T4".into(),
        title: T4_TITLE.into(),
        kind: ExperimentKind::GridStudy(GridStudy {
            robot: RobotSpec::PaperArm { dof: N },
            basis: GridBasis::Equidistant,
            test_points,
            single: Vec::new(),
            decomposed: splits
                .iter()
                .flat_map(|&d| nodes.iter().map(move |&q| uniform(q, d)))
                .collect(),
            hypothesis: None,
            noise: None,
            least_squares: None,
            exact: splits.iter().map(|&d| uniform(3, d)).collect(),
        }),
    }
}

/// The IK study on the 8 DOF arm: 4+4 decompositions with `q⁴` blocks for each `q`.
fn ik(nodes: &[usize], targets: usize, test_points: usize) -> Experiment {
    Experiment {
        id: "T5".into(),
        title: T5_TITLE.into(),
        kind: ExperimentKind::Ik(IkStudy {
            robot: RobotSpec::PaperArm { dof: 8 },
            decomposed: block_series(&nodes.iter().map(|&q| (q, 0)).collect::<Vec<_>>(), 4, 2),
            targets,
            target_fraction: 0.8,
            test_points,
            starts: 4,
            max_iterations: 200,
        }),
    }
}

fn e1(
    single: &[&str],
    pairs: &[(usize, usize)],
    test_points: usize,
    min_rows: usize,
) -> Experiment {
    Experiment {
        id: "E1".into(),
        title: E1_TITLE.into(),
        kind: ExperimentKind::GridStudy(GridStudy {
            robot: RobotSpec::PaperArm { dof: 8 },
            basis: GridBasis::Equidistant,
            test_points,
            single: grids(single),
            decomposed: block_series(pairs, 4, 2),
            hypothesis: Some(HypothesisSpec {
                min_ns: 1000.0,
                band: [1.8, 2.2],
                min_rows,
            }),
            noise: None,
            least_squares: None,
            exact: Vec::new(),
        }),
    }
}

fn e2(single: &[&str], pairs: &[(usize, usize)], test_points: usize) -> Experiment {
    Experiment {
        id: "E2".into(),
        title: E2_TITLE.into(),
        kind: ExperimentKind::GridStudy(GridStudy {
            robot: RobotSpec::PaperArm { dof: 12 },
            basis: GridBasis::Equidistant,
            test_points,
            single: grids(single),
            decomposed: block_series(pairs, 4, 3),
            hypothesis: None,
            noise: None,
            least_squares: None,
            exact: Vec::new(),
        }),
    }
}

fn online(
    id: &str,
    deformation: Deformation,
    samples: usize,
    seeds: usize,
    test: usize,
) -> Experiment {
    Experiment {
        id: id.into(),
        title: if id == "E3" { E3_TITLE } else { E4_TITLE }.into(),
        kind: ExperimentKind::Online(OnlineStudy {
            robot: RobotSpec::PaperArm { dof: 5 },
            deformation,
            single: grids(&["5^5"]).remove(0),
            decomposed: grids(&["5^3", "5^2"]),
            samples,
            eval_every: 50,
            test_points: test,
            seeds,
            rates: vec![0.5, 0.5],
            only_rates: vec![0.5, 1.0],
            single_rates: vec![0.25, 0.5, 1.0],
        }),
    }
}

const TOOL: Deformation = Deformation::ToolExtension { metres: 0.4 };
const ENCODERS: Deformation = Deformation::EncoderOffsets {
    radians: std::f64::consts::PI / 18.0,
};

fn trig(test_points: usize) -> Experiment {
    Experiment {
        id: "T1".into(),
        title: T1_TITLE.into(),
        kind: ExperimentKind::GridStudy(GridStudy {
            robot: RobotSpec::PaperArm { dof: 8 },
            basis: GridBasis::Trigonometric,
            test_points,
            single: grids(&["3^8"]),
            decomposed: vec![
                grids(&["3^4", "3^4"]),
                grids(&["3^2", "3^2", "3^2", "3^2"]),
                grids(&["3"; 8]),
            ],
            hypothesis: None,
            noise: None,
            least_squares: None,
            exact: Vec::new(),
        }),
    }
}

fn chebyshev(single: &[&str], pairs: &[(usize, usize)], test_points: usize) -> Experiment {
    Experiment {
        id: "T2".into(),
        title: T2_TITLE.into(),
        kind: ExperimentKind::GridStudy(GridStudy {
            robot: RobotSpec::PaperArm { dof: 8 },
            basis: GridBasis::Chebyshev,
            test_points,
            single: grids(single),
            decomposed: block_series(pairs, 4, 2),
            hypothesis: None,
            noise: None,
            least_squares: None,
            exact: Vec::new(),
        }),
    }
}

impl Plan {
    /// The paper's settings (SPEC §7), sized to finish in under 15 minutes on 2 cores.
    pub fn full(seed: u64) -> Self {
        let e1_single = [
            "1^8", "2^4*1^4", "2^8", "3^2*2^6", "3^3*2^5", "3^4*2^4", "3^6*2^2", "3^8", "4*3^7",
            "4^2*3^6", "4^4*3^4", "4^6*3^2", "4^8", "5^2*4^6", "5^4*4^4", "5^5*4^3", "5^8",
            "6^4*5^4", "6^8", "7^8",
        ];
        let e2_single = [
            "1^12", "2^6*1^6", "2^12", "3^4*2^8", "3^6*2^6", "3^8*2^4", "3^10*2^2", "3^12",
            "4*3^11", "4^2*3^10", "4^3*3^9",
        ];
        Self {
            name: "full".into(),
            seed,
            experiments: vec![
                e1(&e1_single, &mixed_pairs(1, 8, 1), 1000, 5),
                e2(&e2_single, &mixed_pairs(1, 6, 1), 1000),
                online("E3", TOOL, 1500, 20, 500),
                online("E4", ENCODERS, 1500, 20, 500),
                Experiment {
                    id: "E5".into(),
                    title: E5_TITLE.into(),
                    kind: ExperimentKind::Gmm(GmmStudy {
                        robot: RobotSpec::PaperGmmArm { dof: 8 },
                        test_points: 1000,
                        validation_points: 300,
                        single_grids: grids(&["2^8", "3^2*2^6", "3^4*2^4", "3^6*2^2", "3^8"]),
                        decomposed_grids: block_series(&mixed_pairs(2, 6, 2), 4, 2),
                        single_random: vec![256, 576, 1296, 2916, 4096, 8192],
                        decomposed_random: vec![16, 50, 100, 200, 400, 625, 1296],
                        blocks: vec![4, 4],
                        samples_per_component: vec![16.0, 32.0, 64.0, 128.0],
                        components: [1, 128],
                        em: EmSettings {
                            reg_covar: 1e-8,
                            n_init: 1,
                        },
                    }),
                },
                trig(1000),
                chebyshev(
                    &["2^8", "3^4*2^4", "3^8", "4^4*3^4", "4^8", "5^4*4^4", "5^8"],
                    &mixed_pairs(2, 7, 2),
                    1000,
                ),
                noisy(
                    &["3^8", "4^4*3^4", "4^8", "5^4*4^4", "5^8"],
                    &mixed_pairs(3, 8, 2),
                    (
                        &[4, 16],
                        &["2^8", "3^4*2^4", "3^6*2^2"],
                        &[(3, 0), (4, 0), (5, 0), (6, 0), (7, 0)],
                    ),
                    1000,
                ),
                hyper(&[3, 4, 5], &[6, 8, 12], 1000),
                ik(&[4, 5, 6], 200, 1000),
            ],
        }
    }

    /// The same pipeline on smaller grids and fewer seeds: under 2 minutes on 2 cores, and
    /// still enough single grids with `ns ≥ 1000` for a meaningful hypothesis check.
    pub fn quick(seed: u64) -> Self {
        let e1_single = [
            "1^8", "2^4*1^4", "2^8", "3^2*2^6", "3^4*2^4", "3^6*2^2", "3^8", "4^2*3^6", "4^4*3^4",
            "4^6*3^2", "4^8", "5^5*4^3",
        ];
        let e2_single = ["1^12", "2^6*1^6", "2^12", "3^4*2^8", "3^8*2^4"];
        Self {
            name: "quick".into(),
            seed,
            experiments: vec![
                e1(&e1_single, &mixed_pairs(1, 6, 1), 500, 5),
                e2(&e2_single, &mixed_pairs(1, 4, 2), 300),
                online("E3", TOOL, 900, 5, 200),
                online("E4", ENCODERS, 900, 5, 200),
                Experiment {
                    id: "E5".into(),
                    title: E5_TITLE.into(),
                    kind: ExperimentKind::Gmm(GmmStudy {
                        robot: RobotSpec::PaperGmmArm { dof: 8 },
                        test_points: 300,
                        validation_points: 100,
                        single_grids: grids(&["2^8", "3^2*2^6"]),
                        decomposed_grids: block_series(&[(2, 0), (3, 0)], 4, 2),
                        single_random: vec![256, 576],
                        decomposed_random: vec![16, 81],
                        blocks: vec![4, 4],
                        samples_per_component: vec![16.0, 32.0],
                        components: [1, 16],
                        em: EmSettings {
                            reg_covar: 1e-8,
                            n_init: 1,
                        },
                    }),
                },
                trig(300),
                chebyshev(&["3^8", "4^8"], &[(3, 0), (4, 0), (5, 0)], 300),
                noisy(
                    &["3^8", "4^8"],
                    &[(3, 0), (4, 0), (5, 0)],
                    (&[4, 16], &["2^8", "3^4*2^4"], &[(3, 0), (4, 0)]),
                    300,
                ),
                hyper(&[3, 4], &[6, 12], 300),
                ik(&[4, 5], 40, 300),
            ],
        }
    }

    /// Keeps only the experiments whose ids are listed (case-insensitive), in plan order.
    pub fn only(mut self, ids: &[String]) -> Result<Self, Error> {
        let known: Vec<String> = self.experiments.iter().map(|e| e.id.clone()).collect();
        for id in ids {
            if !known.iter().any(|k| k.eq_ignore_ascii_case(id)) {
                return Err(Error::UnknownExperiment {
                    id: id.clone(),
                    known: known.join(","),
                });
            }
        }
        self.experiments
            .retain(|e| ids.iter().any(|id| id.eq_ignore_ascii_case(&e.id)));
        Ok(self)
    }

    /// Checks every experiment for consistency (grid lengths against the robot, rates, sizes).
    pub fn validate(&self) -> Result<(), Error> {
        for e in &self.experiments {
            e.validate()?;
        }
        Ok(())
    }
}

impl Experiment {
    fn bad(&self, reason: String) -> Error {
        Error::BadConfig {
            id: self.id.clone(),
            reason,
        }
    }

    /// Checks this experiment's parameters.
    pub fn validate(&self) -> Result<(), Error> {
        let check_blocks = |gs: &[Grid], n: usize| -> Result<(), Error> {
            let total: usize = gs.iter().map(Grid::dof).sum();
            if total != n {
                return Err(self.bad(format!(
                    "block grids {} cover {total} joints, the robot has {n}",
                    crate::grid::blocks_label(gs)
                )));
            }
            Ok(())
        };
        match &self.kind {
            ExperimentKind::GridStudy(s) => {
                let n = s.robot.dof();
                if s.test_points == 0 {
                    return Err(self.bad("test_points must be positive".into()));
                }
                for g in &s.single {
                    if g.dof() != n {
                        return Err(self.bad(format!(
                            "single grid {g} has {} joints, the robot has {n}",
                            g.dof()
                        )));
                    }
                }
                for gs in s.decomposed.iter().chain(&s.exact) {
                    check_blocks(gs, n)?;
                }
                if let Some(ls) = &s.least_squares {
                    if ls.per_node.contains(&0) {
                        return Err(self.bad("least_squares.per_node must be positive".into()));
                    }
                    for g in &ls.single {
                        if g.dof() != n {
                            return Err(self.bad(format!(
                                "least-squares single grid {g} has {} joints, the robot has {n}",
                                g.dof()
                            )));
                        }
                    }
                    for gs in &ls.decomposed {
                        check_blocks(gs, n)?;
                    }
                }
            }
            ExperimentKind::Ik(s) => {
                let n = s.robot.dof();
                for gs in &s.decomposed {
                    check_blocks(gs, n)?;
                }
                if s.targets == 0 || s.test_points == 0 || s.starts == 0 || s.max_iterations == 0 {
                    return Err(self.bad(
                        "targets, test_points, starts and max_iterations must be positive".into(),
                    ));
                }
                if !(s.target_fraction > 0.0 && s.target_fraction <= 1.0) {
                    return Err(self.bad(format!(
                        "target_fraction {} is outside (0, 1]",
                        s.target_fraction
                    )));
                }
            }
            ExperimentKind::Online(s) => {
                let n = s.robot.dof();
                if s.single.dof() != n {
                    return Err(self.bad(format!("single grid {} has the wrong length", s.single)));
                }
                check_blocks(&s.decomposed, n)?;
                if s.rates.len() != s.decomposed.len() {
                    return Err(self.bad(format!(
                        "{} rates for {} blocks",
                        s.rates.len(),
                        s.decomposed.len()
                    )));
                }
                if s.eval_every == 0 || s.seeds == 0 || s.test_points == 0 {
                    return Err(
                        self.bad("eval_every, seeds and test_points must be positive".into())
                    );
                }
                let all = s.rates.iter().chain(&s.only_rates).chain(&s.single_rates);
                if let Some(r) = all.into_iter().find(|r| !(**r > 0.0 && **r <= 1.0)) {
                    return Err(self.bad(format!("rate {r} is outside (0, 1]")));
                }
            }
            ExperimentKind::Gmm(s) => {
                let n = s.robot.dof();
                for g in &s.single_grids {
                    if g.dof() != n {
                        return Err(self.bad(format!("single grid {g} has the wrong length")));
                    }
                }
                for gs in &s.decomposed_grids {
                    check_blocks(gs, n)?;
                }
                if s.blocks.iter().sum::<usize>() != n {
                    return Err(self.bad(format!("blocks {:?} do not cover {n} joints", s.blocks)));
                }
                if s.samples_per_component.is_empty()
                    || s.samples_per_component
                        .iter()
                        .any(|r| r.is_nan() || *r <= 0.0)
                {
                    return Err(self.bad("samples_per_component must be positive".into()));
                }
                if s.components[0] == 0 || s.components[0] > s.components[1] {
                    return Err(self.bad(format!("components {:?} is not a range", s.components)));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_round_trip_through_json() {
        for plan in [Plan::full(1), Plan::quick(1)] {
            plan.validate().expect("preset is valid");
            let json = serde_json::to_string_pretty(&plan).expect("serialise");
            let back: Plan = serde_json::from_str(&json).expect("deserialise");
            assert_eq!(back, plan);
        }
    }

    #[test]
    fn e1_full_has_the_papers_grids() {
        let plan = Plan::full(1);
        let ExperimentKind::GridStudy(e1) = &plan.experiments[0].kind else {
            panic!("E1 is a grid study")
        };
        let sizes: Vec<usize> = e1.single.iter().map(Grid::size).collect();
        for ns in [
            16, 576, 864, 1296, 2916, 8748, 11664, 20736, 36864, 65536, 200_000, 390_625,
        ] {
            assert!(sizes.contains(&ns), "paper's ns = {ns} missing");
        }
        let nd: Vec<usize> = e1
            .decomposed
            .iter()
            .map(|gs| gs.iter().map(Grid::size).sum())
            .collect();
        for n in [2, 32, 162, 512, 1250, 2 * 7usize.pow(4)] {
            assert!(nd.contains(&n), "decomposition with {n} samples missing");
        }
    }

    #[test]
    fn only_filters_and_rejects_unknown_ids() {
        let p = Plan::quick(1)
            .only(&["e1".into(), "E3".into()])
            .expect("known");
        let ids: Vec<&str> = p.experiments.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids, ["E1", "E3"]);
        let e = Plan::quick(1).only(&["E9".into()]).expect_err("unknown");
        assert!(e.to_string().contains("E9"), "{e}");
    }

    #[test]
    fn studies_beyond_the_paper_have_their_settings() {
        let plan = Plan::full(1);
        let find = |id: &str| {
            plan.experiments
                .iter()
                .find(|e| e.id == id)
                .map(|e| e.kind.clone())
        };
        let Some(ExperimentKind::GridStudy(t3)) = find("T3") else {
            panic!("T3 is a grid study")
        };
        let ls = t3.least_squares.expect("T3 fits by least squares");
        assert_eq!(ls.per_node, [4, 16]);
        assert!(ls.single.iter().all(|g| g.size() <= 10_000));
        let Some(ExperimentKind::GridStudy(t4)) = find("T4") else {
            panic!("T4 is a grid study")
        };
        assert_eq!(t4.robot.dof(), 24);
        assert!(t4.single.is_empty(), "no single map over 24 joints");
        let splits: Vec<usize> = t4.exact.iter().map(Vec::len).collect();
        assert_eq!(splits, [6, 8, 12]);
        let exact: Vec<usize> = t4
            .exact
            .iter()
            .map(|gs| gs.iter().map(Grid::size).sum())
            .collect();
        assert_eq!(exact, [6 * 81, 8 * 27, 12 * 9]);
        let Some(ExperimentKind::Ik(t5)) = find("T5") else {
            panic!("T5 is an IK study")
        };
        assert_eq!(
            (t5.robot.dof(), t5.targets, t5.decomposed.len()),
            (8, 200, 3)
        );
    }

    #[test]
    fn bad_least_squares_and_ik_settings_are_rejected() {
        let mut plan = Plan::quick(1)
            .only(&["T3".into(), "T5".into()])
            .expect("known");
        plan.validate().expect("preset is valid");
        for e in &mut plan.experiments {
            match &mut e.kind {
                ExperimentKind::GridStudy(s) => {
                    if let Some(ls) = &mut s.least_squares {
                        ls.per_node.push(0);
                    }
                }
                ExperimentKind::Ik(s) => s.target_fraction = 1.5,
                _ => {}
            }
            let err = e.validate().expect_err("rejected");
            assert!(err.to_string().contains(&e.id), "{err}");
        }
    }

    #[test]
    fn inconsistent_configs_are_rejected() {
        let mut plan = Plan::quick(1).only(&["E3".into()]).expect("known");
        if let ExperimentKind::Online(s) = &mut plan.experiments[0].kind {
            s.rates = vec![0.5];
        }
        assert!(plan.validate().is_err());
    }
}
