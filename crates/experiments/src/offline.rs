//! Grid studies (E1, E2, T1–T4): offline precision against samples, single learner against a
//! decomposition, both learned and scored through the decomposition core.

use kinedec_core::{Blocks, Decomposed, LearnOptions, learn};
use kinedec_dh::{DhRobot, ObservationNoise, SimulatedRobot};
use kinedec_learners::{LocalPsomSpec, PsomModel, PsomSpec};
use rayon::prelude::*;

use crate::Error;
use crate::config::{GridBasis, GridStudy, Method, NoiseSpec, VariantLearner};
use crate::grid::{Grid, blocks_label};
use crate::hypothesis::{self, CurvePoint, samples_at_precision};
use crate::learners::{grid_spec, least_squares_spec};
use crate::progress::Task;
use crate::results::{BestMatch, GridPoint, GridStudyResult, LsSeries, VariantSeries};
use crate::seeds::{derive_seed, task_rng};
use crate::testset::{TestSet, learning_error};

/// How a model's grids are trained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Fit {
    /// One movement per node (the paper's PSOM).
    Interpolate,
    /// Least squares from this many random movements per node.
    LeastSquares(usize),
}

/// Where a model is learned: the experiment (for seeds and messages), the robot, the master
/// seed and the observation noise while learning.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Setting<'a> {
    /// Experiment id.
    pub id: &'a str,
    /// The true robot, simulated afresh for every model.
    pub robot: &'a DhRobot,
    /// Master seed.
    pub seed: u64,
    /// Observation noise while learning (`None`: exact observations).
    pub noise: Option<NoiseSpec>,
}

/// What is learned: one grid per block, the basis, and how the grids are trained.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GridModel<'a> {
    /// The per-joint basis.
    pub basis: GridBasis,
    /// One grid per block (one grid: the single map).
    pub grids: &'a [Grid],
    /// Interpolation or least squares.
    pub fit: Fit,
}

/// A learned grid model and the robot movements it took.
pub(crate) type Learned = (Decomposed<PsomModel>, usize);

/// Learns a model on a fresh simulated copy of the robot and scores it on `test`.
pub(crate) fn learn_point(
    at: &Setting<'_>,
    what: &GridModel<'_>,
    test: &TestSet,
) -> Result<GridPoint, Error> {
    let (model, samples) = learn_grids(at, what)?;
    let grids = what.grids;
    Ok(GridPoint {
        label: point_label(grids),
        grids: grids.to_vec(),
        samples,
        stats: test.evaluate(at.id, &model)?,
    })
}

/// Learns (offline, Algorithms 1 and 2) a model with one grid per block, from exact or (with
/// noise) noisy observations; the noise stream is seeded from the master seed, the grids and
/// the fit, and so is the stream of random least-squares movements.
pub(crate) fn learn_grids(at: &Setting<'_>, what: &GridModel<'_>) -> Result<Learned, Error> {
    let id = at.id;
    let grids = what.grids;
    let sizes: Vec<usize> = grids.iter().map(Grid::dof).collect();
    let blocks = Blocks::from_sizes(&sizes).map_err(|e| learning_error(id, e))?;
    let specs: Vec<PsomSpec> = grids
        .iter()
        .map(|g| {
            let spec = grid_spec(what.basis, g);
            match what.fit {
                Fit::Interpolate => spec,
                Fit::LeastSquares(k) => least_squares_spec(spec, k.saturating_mul(g.size())),
            }
        })
        .collect();
    // Interpolating models keep the streams they always had (identical result files).
    let suffix = match what.fit {
        Fit::Interpolate => String::new(),
        Fit::LeastSquares(k) => format!("/ls{k}"),
    };
    let mut sim = simulated(at, grids, &suffix)?;
    let mut rng = task_rng(at.seed, &format!("{id}/learn{suffix}"), 0);
    let model = learn(&mut sim, &specs, &LearnOptions::new(blocks), &mut rng)
        .map_err(|e| learning_error(id, e))?;
    let samples = model.samples();
    Ok((model, samples))
}

/// A fresh simulated copy of the robot, with the setting's observation noise seeded from the
/// master seed, the grids and `suffix` (the fit).
fn simulated(at: &Setting<'_>, grids: &[Grid], suffix: &str) -> Result<SimulatedRobot, Error> {
    let id = at.id;
    Ok(match at.noise {
        None => SimulatedRobot::new(at.robot.clone()),
        Some(n) => {
            let label: Vec<String> = grids.iter().map(Grid::to_string).collect();
            let noise_seed = derive_seed(
                at.seed,
                &format!("{id}/noise/{}{suffix}", label.join("+")),
                0,
            );
            SimulatedRobot::with_noise(
                at.robot.clone(),
                ObservationNoise {
                    position_sigma: n.position_mm * 1e-3,
                    orientation_sigma: n.orientation_deg.to_radians(),
                },
                noise_seed,
            )
            .map_err(|e| learning_error(id, e))?
        }
    })
}

/// Learns a local PSOM — the equidistant grids' nodes (the same movements as the PSOM on them),
/// evaluated on `window` nodes per axis — and scores it on `test`.
pub(crate) fn learn_local_point(
    at: &Setting<'_>,
    grids: &[Grid],
    window: usize,
    test: &TestSet,
) -> Result<GridPoint, Error> {
    let id = at.id;
    let sizes: Vec<usize> = grids.iter().map(Grid::dof).collect();
    let blocks = Blocks::from_sizes(&sizes).map_err(|e| learning_error(id, e))?;
    let specs = grids
        .iter()
        .map(|g| LocalPsomSpec::new(grid_spec(GridBasis::Equidistant, g), window))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| learning_error(id, e))?;
    let mut sim = simulated(at, grids, "")?;
    let mut rng = task_rng(at.seed, &format!("{id}/learn"), 0);
    let model = learn(&mut sim, &specs, &LearnOptions::new(blocks), &mut rng)
        .map_err(|e| learning_error(id, e))?;
    Ok(GridPoint {
        label: point_label(grids),
        grids: grids.to_vec(),
        samples: model.samples(),
        stats: test.evaluate(id, &model)?,
    })
}

/// `5⁵·4³` for a single grid, `4⁴+4⁴` for block grids.
fn point_label(grids: &[Grid]) -> String {
    if grids.len() == 1 {
        grids[0].label()
    } else {
        blocks_label(grids)
    }
}

/// Rough cost of learning and testing a model, for progress and scheduling.
fn cost(grids: &[Grid], test_points: usize, fit: Fit) -> u64 {
    let nodes: usize = grids.iter().map(Grid::size).sum();
    let eval: usize = grids.iter().map(Grid::size).max().unwrap_or(1);
    let base = nodes as u64 + (eval as u64).saturating_mul(test_points as u64) / 200;
    // A least-squares fit accumulates the N × N normal matrix over k·N samples per block.
    let ls: u64 = match fit {
        Fit::Interpolate => 0,
        Fit::LeastSquares(k) => grids
            .iter()
            .map(|g| (k as u64).saturating_mul((g.size() as u64).pow(2)) / 2000)
            .sum(),
    };
    base.saturating_add(ls).max(1)
}

/// Which series of a grid study a model belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Series {
    Single,
    Decomposed,
    Exact,
    LeastSquaresSingle(usize),
    LeastSquaresDecomposed(usize),
    /// Variant `v` of the study (C-PSOM, local PSOM), single map or decomposition.
    Variant(usize, Method),
}

impl Series {
    fn fit(self) -> Fit {
        match self {
            Series::LeastSquaresSingle(k) | Series::LeastSquaresDecomposed(k) => {
                Fit::LeastSquares(k)
            }
            _ => Fit::Interpolate,
        }
    }
}

/// Runs a grid study: every model is an independent task (largest first, in parallel); the
/// result lists them in configuration order.
pub fn run(
    id: &str,
    study: &GridStudy,
    robot: &DhRobot,
    master: u64,
    task_for: impl FnOnce(u64) -> Task,
) -> Result<GridStudyResult, Error> {
    let test = TestSet::new(id, robot, study.test_points, master, &format!("{id}/test"))?;
    let mut jobs: Vec<(Series, Vec<Grid>)> = study
        .single
        .iter()
        .map(|g| (Series::Single, vec![g.clone()]))
        .chain(
            study
                .decomposed
                .iter()
                .map(|gs| (Series::Decomposed, gs.clone())),
        )
        .chain(study.exact.iter().map(|gs| (Series::Exact, gs.clone())))
        .collect();
    if let Some(ls) = &study.least_squares {
        for &k in &ls.per_node {
            jobs.extend(
                ls.single
                    .iter()
                    .map(|g| (Series::LeastSquaresSingle(k), vec![g.clone()])),
            );
        }
        for &k in &ls.per_node {
            jobs.extend(
                ls.decomposed
                    .iter()
                    .map(|gs| (Series::LeastSquaresDecomposed(k), gs.clone())),
            );
        }
    }
    for (v, variant) in study.variants.iter().enumerate() {
        jobs.extend(
            variant
                .single
                .iter()
                .map(|g| (Series::Variant(v, Method::Single), vec![g.clone()])),
        );
        jobs.extend(
            variant
                .decomposed
                .iter()
                .map(|gs| (Series::Variant(v, Method::Decomposition), gs.clone())),
        );
    }
    let costs: Vec<u64> = jobs
        .iter()
        .map(|(s, g)| cost(g, study.test_points, s.fit()))
        .collect();
    let task = task_for(costs.iter().sum());
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by(|&a, &b| costs[b].cmp(&costs[a]).then(a.cmp(&b)));
    let mut done: Vec<(usize, GridPoint)> = order
        .par_iter()
        .with_max_len(1)
        .map(|&i| {
            let (series, grids) = &jobs[i];
            let basis = match series {
                Series::Exact => GridBasis::Trigonometric,
                Series::Variant(v, _)
                    if study.variants[*v].learner == VariantLearner::Chebyshev =>
                {
                    GridBasis::Chebyshev
                }
                _ => study.basis,
            };
            let at = Setting {
                id,
                robot,
                seed: master,
                noise: study.noise,
            };
            let what = GridModel {
                basis,
                grids,
                fit: series.fit(),
            };
            let point = match series {
                Series::Variant(v, _) => match study.variants[*v].learner {
                    VariantLearner::Local { window } => {
                        learn_local_point(&at, grids, window, &test)?
                    }
                    VariantLearner::Chebyshev => learn_point(&at, &what, &test)?,
                },
                _ => learn_point(&at, &what, &test)?,
            };
            let fit = match series.fit() {
                Fit::Interpolate => String::new(),
                Fit::LeastSquares(k) => format!(", least squares ×{k}"),
            };
            task.inc(
                costs[i],
                &format!(
                    "{}{fit} ({} samples): {} mm",
                    point.label,
                    point.samples,
                    crate::report::mm(point.stats.position_mean_mm())
                ),
            );
            Ok((i, point))
        })
        .collect::<Result<_, Error>>()?;
    done.sort_by_key(|(i, _)| *i);
    let (mut single, mut decomposed, mut exact) = (Vec::new(), Vec::new(), Vec::new());
    let mut least_squares: Vec<LsSeries> = Vec::new();
    let mut variants: Vec<VariantSeries> = Vec::new();
    for (i, p) in done {
        let (method, k) = match jobs[i].0 {
            Series::Variant(v, method) => {
                let learner = study.variants[v].learner;
                match variants
                    .iter_mut()
                    .find(|s| s.learner == learner && s.method == method)
                {
                    Some(s) => s.points.push(p),
                    None => variants.push(VariantSeries {
                        learner,
                        method,
                        points: vec![p],
                    }),
                }
                continue;
            }
            Series::Single => {
                single.push(p);
                continue;
            }
            Series::Decomposed => {
                decomposed.push(p);
                continue;
            }
            Series::Exact => {
                exact.push(p);
                continue;
            }
            Series::LeastSquaresSingle(k) => (Method::Single, k),
            Series::LeastSquaresDecomposed(k) => (Method::Decomposition, k),
        };
        match least_squares
            .iter_mut()
            .find(|s| s.method == method && s.per_node == k)
        {
            Some(s) => s.points.push(p),
            None => least_squares.push(LsSeries {
                method,
                per_node: k,
                points: vec![p],
            }),
        }
    }
    let curve: Vec<CurvePoint> = decomposed
        .iter()
        .map(|p| CurvePoint {
            samples: p.samples as f64,
            precision_mm: p.stats.position_mean_mm(),
        })
        .collect();
    let d = study.decomposed.first().map_or(2, Vec::len) as f64;
    let singles: Vec<(String, f64, f64)> = single
        .iter()
        .map(|p| {
            (
                p.label.clone(),
                p.samples as f64,
                p.stats.position_mean_mm(),
            )
        })
        .collect();
    let hypothesis = study
        .hypothesis
        .as_ref()
        .map(|h| hypothesis::check(&singles, &curve, d, h.min_ns, h.band, h.min_rows));
    let matched = hypothesis::check(&singles, &curve, d, f64::INFINITY, [d, d], 1).rows;
    let best_match = single
        .iter()
        .min_by(|a, b| {
            a.stats
                .position_mean_mm()
                .total_cmp(&b.stats.position_mean_mm())
        })
        .filter(|_| !curve.is_empty())
        .map(|b| BestMatch {
            grid: b.label.clone(),
            ns: b.samples,
            precision_mm: b.stats.position_mean_mm(),
            nd: samples_at_precision(&curve, b.stats.position_mean_mm()),
        });
    task.finish();
    Ok(GridStudyResult {
        single,
        decomposed,
        hypothesis,
        best_match,
        matched,
        exact,
        least_squares,
        variants,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{GridVariant, RobotSpec};
    use crate::progress::ProgressMode;

    fn grids(g: &str) -> Vec<Grid> {
        vec![g.parse().expect("grid"), g.parse().expect("grid")]
    }

    #[test]
    fn variants_are_learned_on_the_same_grids_beside_the_psom() {
        // 4 DOF paper arm, 2+2 blocks: C-PSOM and two local PSOMs on the PSOM's grids. A window
        // covering the 5-node axes is the full PSOM; a window of 2 is multilinear and coarser.
        let variant = |learner| GridVariant {
            learner,
            single: Vec::new(),
            decomposed: vec![grids("5^2")],
        };
        let study = GridStudy {
            robot: RobotSpec::PaperArm { dof: 4 },
            basis: GridBasis::Equidistant,
            test_points: 200,
            single: Vec::new(),
            decomposed: vec![grids("3^2"), grids("5^2")],
            hypothesis: None,
            noise: None,
            least_squares: None,
            exact: Vec::new(),
            variants: vec![
                variant(VariantLearner::Chebyshev),
                variant(VariantLearner::Local { window: 6 }),
                variant(VariantLearner::Local { window: 2 }),
            ],
        };
        study.validate().expect("valid");
        let robot = kinedec_dh::presets::paper_arm(4).expect("preset");
        let r = run("T", &study, &robot, 9, |n| {
            Task::new(ProgressMode::Silent, "T", n)
        })
        .expect("runs");
        let psom = &r.decomposed[1];
        assert_eq!(r.variants.len(), 3);
        let [cheb, wide, bilinear] = [0, 1, 2].map(|i| &r.variants[i].points[0]);
        for v in &r.variants {
            assert_eq!(v.method, Method::Decomposition);
            let p = &v.points[0];
            assert_eq!(p.grids, psom.grids);
            assert!(
                p.samples.abs_diff(psom.samples) <= 2,
                "{} vs {}",
                p.samples,
                psom.samples
            );
        }
        assert_eq!(wide.samples, psom.samples);
        let rel = (wide.stats.position_mean - psom.stats.position_mean).abs();
        assert!(rel < 1e-9 * psom.stats.position_mean, "{rel}");
        assert!(bilinear.stats.position_mean > 2.0 * psom.stats.position_mean);
        // Chebyshev nodes: the smaller interpolation error at the same node count.
        assert!(cheb.stats.position_mean < psom.stats.position_mean);
    }
}
