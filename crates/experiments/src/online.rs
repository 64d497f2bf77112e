//! Online studies (E3, E4): Algorithm 3 after a deformation, against the single PSOM's NLMS.

use kinedec_core::{Decomposed, OnlineOptions, PoseModel, adapt_on};
use kinedec_dh::{DhRobot, SimulatedRobot};
use rayon::prelude::*;

use crate::Error;
use crate::config::{Deformation, GridBasis, OnlineStudy};
use crate::grid::blocks_label;
use crate::offline::{Fit, GridModel, Setting, learn_grids};
use crate::progress::Task;
use crate::report::mm;
use crate::results::{Claim, GridPoint, OnlineCurve, OnlineMethod, OnlineResult};
use crate::seeds::task_rng;
use crate::testset::{TestSet, learning_error};

/// Mean and (population) standard deviation; NaN for no values.
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// One adaptation mode: which model, which blocks learn, at which rates.
#[derive(Debug, Clone)]
struct Mode {
    method: OnlineMethod,
    rates: Vec<f64>,
}

fn modes(study: &OnlineStudy) -> Vec<Mode> {
    let mut v = vec![Mode {
        method: OnlineMethod::Decomposition,
        rates: study.rates.clone(),
    }];
    for j in 0..study.decomposed.len() {
        for &r in &study.only_rates {
            v.push(Mode {
                method: OnlineMethod::Only(j),
                rates: vec![r],
            });
        }
    }
    for &r in &study.single_rates {
        v.push(Mode {
            method: OnlineMethod::Single,
            rates: vec![r],
        });
    }
    v
}

/// The deformed robot.
pub(crate) fn deform(id: &str, robot: &DhRobot, d: Deformation) -> Result<DhRobot, Error> {
    match d {
        Deformation::ToolExtension { metres } => robot.with_tool_extension(metres),
        Deformation::EncoderOffsets { radians } => robot.with_uniform_encoder_offset(radians),
    }
    .map_err(|e| learning_error(id, e))
}

/// One run: adapt a copy of `model` on `configs` and record the test error at checkpoints.
fn run_one<M: PoseModel + Clone>(
    id: &str,
    model: &Decomposed<M>,
    deformed: &DhRobot,
    configs: &[Vec<f64>],
    mode: &Mode,
    test: &TestSet,
    every: usize,
) -> Result<Vec<f64>, Error> {
    let mut model = model.clone();
    let mut curve = vec![test.mean_mm(id, &model)?];
    let mut robot = SimulatedRobot::new(deformed.clone());
    let mut options = OnlineOptions::new().rates(mode.rates.clone());
    if let OnlineMethod::Only(j) = mode.method {
        options = options.only(vec![j]);
    }
    let mut failure: Option<Error> = None;
    adapt_on(&mut model, &mut robot, configs, &options, |step| {
        if (step.sample + 1) % every == 0 {
            match test.mean_mm(id, step.model) {
                Ok(e) => curve.push(e),
                Err(e) => failure = Some(e),
            }
        }
        Ok(())
    })
    .map_err(|e| learning_error(id, e))?;
    match failure {
        Some(e) => Err(e),
        None => Ok(curve),
    }
}

/// First checkpoint at which `curve` is at or below `level`.
fn reach(checkpoints: &[usize], curve: &[f64], level: f64) -> Option<usize> {
    checkpoints
        .iter()
        .zip(curve)
        .find(|(_, e)| **e <= level)
        .map(|(n, _)| *n)
}

fn fmt_reach(n: Option<usize>, max: usize) -> String {
    n.map_or(format!("not within {max}"), |n| n.to_string())
}

fn claims(study: &OnlineStudy, checkpoints: &[usize], curves: &[OnlineCurve]) -> Vec<Claim> {
    let chosen = |m: OnlineMethod| curves.iter().find(|c| c.chosen && c.method == m);
    let mut out = Vec::new();
    let last = checkpoints.len() - 1;
    let max = checkpoints[last];
    if let (Some(dec), Some(single)) = (
        chosen(OnlineMethod::Decomposition),
        chosen(OnlineMethod::Single),
    ) {
        // Samples each method needs to reach the single map's final error.
        let level = single.mean_mm[last];
        let nd = reach(checkpoints, &dec.mean_mm, level);
        let ns = reach(checkpoints, &single.mean_mm, level);
        let holds = match (nd, ns) {
            (Some(a), Some(b)) => 3 * a.max(1) <= b,
            _ => false,
        };
        out.push(Claim {
            claim: "the decomposition converges much faster than the single PSOM".into(),
            holds,
            evidence: format!(
                "to reach the single PSOM's final {} mm the decomposition needs {} samples, \
                 the single PSOM (best rate {}) {}; after {max} samples {} ± {} mm against {} ± {} mm",
                mm(level),
                fmt_reach(nd, max),
                single.rates[0],
                fmt_reach(ns, max),
                mm(dec.mean_mm[last]),
                mm(dec.std_mm[last]),
                mm(single.mean_mm[last]),
                mm(single.std_mm[last]),
            ),
        });
    }
    if matches!(study.deformation, Deformation::ToolExtension { .. }) {
        let third = checkpoints
            .iter()
            .position(|&n| n >= max / 3)
            .unwrap_or(last);
        if let (Some(dec), Some(n2)) = (
            chosen(OnlineMethod::Decomposition),
            chosen(OnlineMethod::Only(1)),
        ) {
            out.push(Claim {
                claim: format!(
                    "N2 alone after {} samples beats both networks after {max}",
                    checkpoints[third]
                ),
                holds: n2.mean_mm[third] < dec.mean_mm[last],
                evidence: format!(
                    "N2 only (rate {}) {} ± {} mm after {}; both networks {} ± {} mm after {max}",
                    n2.rates[0],
                    mm(n2.mean_mm[third]),
                    mm(n2.std_mm[third]),
                    checkpoints[third],
                    mm(dec.mean_mm[last]),
                    mm(dec.std_mm[last]),
                ),
            });
        }
        if let (Some(n1), Some(n2)) = (chosen(OnlineMethod::Only(0)), chosen(OnlineMethod::Only(1)))
        {
            out.push(Claim {
                claim: "N1 alone cannot compensate the longer tool".into(),
                holds: n1.mean_mm[last] > 5.0 * n2.mean_mm[last]
                    && n1.mean_mm[last] > 0.05 * n1.mean_mm[0],
                evidence: format!(
                    "after {max} samples N1 only (best rate {}) {} mm (from {} mm) against N2 only {} mm",
                    n1.rates[0],
                    mm(n1.mean_mm[last]),
                    mm(n1.mean_mm[0]),
                    mm(n2.mean_mm[last]),
                ),
            });
        }
    }
    out
}

/// Runs an online study.
pub fn run(
    id: &str,
    study: &OnlineStudy,
    robot: &DhRobot,
    master: u64,
    task_for: impl FnOnce(u64) -> Task,
) -> Result<OnlineResult, Error> {
    let intact_test = TestSet::new(id, robot, study.test_points, master, &format!("{id}/test"))?;
    let single_grids = vec![study.single.clone()];
    let at = Setting {
        id,
        robot,
        seed: master,
        noise: None,
    };
    let interpolating = |grids| GridModel {
        basis: GridBasis::Equidistant,
        grids,
        fit: Fit::Interpolate,
    };
    let (single, ns) = learn_grids(&at, &interpolating(&single_grids))?;
    let (decomposed, nd) = learn_grids(&at, &interpolating(&study.decomposed))?;
    let intact_single = GridPoint {
        label: study.single.label(),
        grids: single_grids,
        samples: ns,
        stats: intact_test.evaluate(id, &single)?,
    };
    let intact_decomposed = GridPoint {
        label: blocks_label(&study.decomposed),
        grids: study.decomposed.clone(),
        samples: nd,
        stats: intact_test.evaluate(id, &decomposed)?,
    };
    let deformed = deform(id, robot, study.deformation)?;
    let test = intact_test.with_robot(id, &deformed)?;
    let sequences: Vec<Vec<Vec<f64>>> = (0..study.seeds)
        .map(|s| {
            let mut rng = task_rng(master, &format!("{id}/samples"), s as u64);
            robot
                .random_configurations(study.samples, &mut rng)
                .map_err(|e| learning_error(id, e))
        })
        .collect::<Result<_, _>>()?;
    let modes = modes(study);
    let jobs: Vec<(usize, usize)> = (0..modes.len())
        .flat_map(|m| (0..study.seeds).map(move |s| (m, s)))
        .collect();
    let task = task_for(jobs.len() as u64);
    let runs: Vec<Vec<f64>> = jobs
        .par_iter()
        .with_max_len(1)
        .map(|&(m, s)| {
            let mode = &modes[m];
            let model = if mode.method == OnlineMethod::Single {
                &single
            } else {
                &decomposed
            };
            let curve = run_one(
                id,
                model,
                &deformed,
                &sequences[s],
                mode,
                &test,
                study.eval_every,
            );
            task.inc(1, &format!("{} rate {:?} run {s}", mode.method, mode.rates));
            curve
        })
        .collect::<Result<_, Error>>()?;
    let checkpoints: Vec<usize> = (0..=study.samples / study.eval_every)
        .map(|k| k * study.eval_every)
        .collect();
    let mut curves: Vec<OnlineCurve> = modes
        .iter()
        .enumerate()
        .map(|(m, mode)| {
            let mine: Vec<&Vec<f64>> = jobs
                .iter()
                .zip(&runs)
                .filter(|((mm, _), _)| *mm == m)
                .map(|(_, r)| r)
                .collect();
            let (mean_mm, std_mm): (Vec<f64>, Vec<f64>) = (0..checkpoints.len())
                .map(|k| {
                    let xs: Vec<f64> = mine.iter().filter_map(|r| r.get(k).copied()).collect();
                    mean_std(&xs)
                })
                .unzip();
            OnlineCurve {
                method: mode.method,
                rates: mode.rates.clone(),
                chosen: false,
                mean_mm,
                std_mm,
            }
        })
        .collect();
    // Per method, the rate with the lowest final mean error is the one shown.
    let methods: Vec<OnlineMethod> = curves.iter().map(|c| c.method).collect();
    for method in &methods {
        let best = curves
            .iter()
            .enumerate()
            .filter(|(_, c)| c.method == *method)
            .min_by(|(_, a), (_, b)| {
                let fa = a.mean_mm.last().copied().unwrap_or(f64::INFINITY);
                let fb = b.mean_mm.last().copied().unwrap_or(f64::INFINITY);
                fa.total_cmp(&fb)
            })
            .map(|(i, _)| i);
        if let Some(i) = best {
            curves[i].chosen = true;
        }
    }
    let claims = claims(study, &checkpoints, &curves);
    task.finish();
    Ok(OnlineResult {
        intact_single,
        intact_decomposed,
        checkpoints,
        curves,
        claims,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ExperimentKind, Plan};

    fn curve(method: &str, mean_mm: Vec<f64>) -> OnlineCurve {
        OnlineCurve {
            method: OnlineMethod::try_from(method.to_owned()).expect("a method"),
            rates: vec![0.5],
            chosen: true,
            std_mm: vec![0.0; mean_mm.len()],
            mean_mm,
        }
    }

    #[test]
    fn claims_follow_the_curves() {
        let plan = Plan::full(1).expect("valid");
        let ExperimentKind::Online(study) = &plan.experiments[2].kind else {
            panic!("E3 is online")
        };
        let checkpoints = [0, 500, 1000, 1500];
        let good = [
            curve("decomposition", vec![400.0, 40.0, 20.0, 12.0]),
            curve("N1 only", vec![400.0, 280.0, 270.0, 260.0]),
            curve("N2 only", vec![400.0, 10.0, 5.0, 2.0]),
            curve("single", vec![400.0, 300.0, 240.0, 200.0]),
        ];
        let c = claims(study, &checkpoints, &good);
        assert_eq!(c.len(), 3);
        assert!(c.iter().all(|c| c.holds), "{c:?}");
        // A single map as fast as the decomposition, and an N1 that learns the tool.
        let bad = [
            curve("decomposition", vec![400.0, 40.0, 20.0, 12.0]),
            curve("N1 only", vec![400.0, 10.0, 5.0, 2.0]),
            curve("N2 only", vec![400.0, 30.0, 15.0, 2.0]),
            curve("single", vec![400.0, 40.0, 20.0, 12.0]),
        ];
        let c = claims(study, &checkpoints, &bad);
        assert!(c.iter().all(|c| !c.holds), "{c:?}");
    }

    #[test]
    fn mean_and_population_std() {
        assert_eq!(mean_std(&[1.0, 3.0]), (2.0, 1.0));
        assert_eq!(mean_std(&[5.0]), (5.0, 0.0));
        let (m, s) = mean_std(&[]);
        assert!(m.is_nan() && s.is_nan());
    }

    #[test]
    fn reach_finds_the_first_checkpoint_below_a_level() {
        let cp = [0, 50, 100];
        assert_eq!(reach(&cp, &[10.0, 5.0, 1.0], 5.0), Some(50));
        assert_eq!(reach(&cp, &[10.0, 5.0, 1.0], 0.5), None);
    }
}
