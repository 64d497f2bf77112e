//! The GMM study (E5): single GMM against a decomposition of GMMs, grid and random data, with
//! the number of components chosen by validation in proportion to the samples.

use kinedec_core::{Blocks, LearnOptions, LearnerSpec, learn};
use kinedec_dh::{DhRobot, SimulatedRobot};
use rayon::prelude::*;

use crate::Error;
use crate::config::{Arrangement, EmSettings, GmmStudy};
use crate::grid::{Grid, blocks_label};
use crate::progress::Task;
use crate::results::{GmmPoint, GmmResult};
use crate::seeds::task_rng;
use crate::testset::{TestSet, learning_error};

/// Where one block's GMM takes its training inputs.
#[derive(Debug, Clone, PartialEq)]
pub enum Inputs {
    /// On a grid with these node counts.
    Grid(Grid),
    /// This many uniform random inputs.
    Random(usize),
}

impl Inputs {
    fn samples(&self) -> usize {
        match self {
            Inputs::Grid(g) => g.size(),
            Inputs::Random(n) => *n,
        }
    }
}

/// Builds GMM learner specs.
pub trait GmmMaker: Sync {
    /// The learner spec type.
    type Spec: LearnerSpec;
    /// A GMM with `components` full-covariance components fitted on `inputs`.
    fn gmm(
        &self,
        id: &str,
        inputs: &Inputs,
        components: usize,
        em: &EmSettings,
    ) -> Result<Self::Spec, Error>;
}

/// One model of the study before component selection.
#[derive(Debug, Clone)]
struct Job {
    method: &'static str,
    arrangement: Arrangement,
    label: String,
    sizes: Vec<usize>,
    inputs: Vec<Inputs>,
}

fn jobs(study: &GmmStudy, n: usize) -> Vec<Job> {
    let mut v = Vec::new();
    for g in &study.single_grids {
        v.push(Job {
            method: "single",
            arrangement: Arrangement::Grid,
            label: g.label(),
            sizes: vec![n],
            inputs: vec![Inputs::Grid(g.clone())],
        });
    }
    for gs in &study.decomposed_grids {
        v.push(Job {
            method: "decomposition",
            arrangement: Arrangement::Grid,
            label: blocks_label(gs),
            sizes: gs.iter().map(Grid::dof).collect(),
            inputs: gs.iter().cloned().map(Inputs::Grid).collect(),
        });
    }
    for &m in &study.single_random {
        v.push(Job {
            method: "single",
            arrangement: Arrangement::Random,
            label: format!("{m} random"),
            sizes: vec![n],
            inputs: vec![Inputs::Random(m)],
        });
    }
    for &m in &study.decomposed_random {
        v.push(Job {
            method: "decomposition",
            arrangement: Arrangement::Random,
            label: study
                .blocks
                .iter()
                .map(|_| format!("{m}"))
                .collect::<Vec<_>>()
                .join("+")
                + " random",
            sizes: study.blocks.clone(),
            inputs: study.blocks.iter().map(|_| Inputs::Random(m)).collect(),
        });
    }
    v
}

/// The distinct per-block component counts `K_j ≈ samples_j / ratio` over the candidate ratios.
fn candidates(study: &GmmStudy, job: &Job) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    for r in &study.samples_per_component {
        let ks: Vec<usize> = job
            .inputs
            .iter()
            .map(|i| {
                ((i.samples() as f64 / r).round() as usize)
                    .clamp(study.components[0], study.components[1])
                    .min(i.samples().max(1))
            })
            .collect();
        if !out.contains(&ks) {
            out.push(ks);
        }
    }
    out
}

struct Fitted {
    samples: usize,
    validation_mm: f64,
    stats: crate::stats::ErrorStats,
}

#[allow(clippy::too_many_arguments)]
fn fit_one<G: GmmMaker>(
    id: &str,
    maker: &G,
    robot: &DhRobot,
    job: &Job,
    ks: &[usize],
    em: &EmSettings,
    seed: u64,
    validation: &TestSet,
    test: &TestSet,
) -> Result<Fitted, Error> {
    let blocks = Blocks::from_sizes(&job.sizes).map_err(|e| learning_error(id, e))?;
    let specs = job
        .inputs
        .iter()
        .zip(ks)
        .map(|(i, &k)| maker.gmm(id, i, k, em))
        .collect::<Result<Vec<_>, _>>()?;
    let mut sim = SimulatedRobot::new(robot.clone());
    let mut rng = task_rng(seed, &format!("{id}/learn"), 0);
    let model = learn(&mut sim, &specs, &LearnOptions::new(blocks), &mut rng)
        .map_err(|e| learning_error(id, format!("{}: {e}", job.label)))?;
    Ok(Fitted {
        samples: model.samples(),
        validation_mm: validation.mean_mm(id, &model)?,
        stats: test.evaluate(id, &model)?,
    })
}

/// Runs the GMM study: every (model, component count) pair is a task; per model the count
/// with the lowest validation error is reported with its test error.
pub fn run<G: GmmMaker>(
    id: &str,
    study: &GmmStudy,
    robot: &DhRobot,
    maker: &G,
    master: u64,
    task_for: impl FnOnce(u64) -> Task,
) -> Result<GmmResult, Error> {
    let test = TestSet::new(id, robot, study.test_points, master, &format!("{id}/test"))?;
    let validation = TestSet::new(
        id,
        robot,
        study.validation_points,
        master,
        &format!("{id}/validation"),
    )?;
    let jobs = jobs(study, robot.dof());
    let tasks: Vec<(usize, Vec<usize>)> = jobs
        .iter()
        .enumerate()
        .flat_map(|(j, job)| candidates(study, job).into_iter().map(move |ks| (j, ks)))
        .collect();
    // Cost of EM ≈ samples × components.
    let costs: Vec<u64> = tasks
        .iter()
        .map(|(j, ks)| {
            jobs[*j]
                .inputs
                .iter()
                .zip(ks)
                .map(|(i, &k)| (i.samples() * k) as u64)
                .sum::<u64>()
                .max(1)
        })
        .collect();
    let task = task_for(costs.iter().sum());
    let mut order: Vec<usize> = (0..tasks.len()).collect();
    order.sort_by(|&a, &b| costs[b].cmp(&costs[a]).then(a.cmp(&b)));
    let mut fitted: Vec<(usize, Fitted)> = order
        .par_iter()
        .with_max_len(1)
        .map(|&t| {
            let (j, ks) = &tasks[t];
            let seed = crate::seeds::derive_seed(master, &format!("{id}/fit"), t as u64);
            let f = fit_one(
                id,
                maker,
                robot,
                &jobs[*j],
                ks,
                &study.em,
                seed,
                &validation,
                &test,
            )?;
            task.inc(
                costs[t],
                &format!(
                    "{} {} K={ks:?}: validation {} mm",
                    jobs[*j].method,
                    jobs[*j].label,
                    crate::report::mm(f.validation_mm)
                ),
            );
            Ok((t, f))
        })
        .collect::<Result<_, Error>>()?;
    fitted.sort_by_key(|(t, _)| *t);
    let points = jobs
        .iter()
        .enumerate()
        .filter_map(|(j, job)| {
            fitted
                .iter()
                .filter(|(t, _)| tasks[*t].0 == j)
                .min_by(|(_, a), (_, b)| a.validation_mm.total_cmp(&b.validation_mm))
                .map(|(t, f)| GmmPoint {
                    method: job.method.to_owned(),
                    arrangement: match job.arrangement {
                        Arrangement::Grid => "grid".to_owned(),
                        Arrangement::Random => "random".to_owned(),
                    },
                    label: job.label.clone(),
                    samples: f.samples,
                    components: tasks[*t].1.clone(),
                    validation_mm: f.validation_mm,
                    stats: f.stats,
                })
        })
        .collect();
    task.finish();
    Ok(GmmResult { points })
}
