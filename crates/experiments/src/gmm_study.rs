//! The GMM study (E5): single GMM against a decomposition of GMMs, grid and random data, with
//! the number of components chosen by validation in proportion to the samples.

use kinedec_core::{Blocks, ErrorStats, LearnOptions, learn};
use kinedec_dh::{DhRobot, SimulatedRobot};
use rayon::prelude::*;

use crate::Error;
use crate::config::{Arrangement, GmmStudy, Method};
use crate::grid::{Grid, blocks_label};
use crate::learners::{Inputs, gmm_spec};
use crate::progress::Task;
use crate::results::{GmmPoint, GmmResult};
use crate::seeds::task_rng;
use crate::testset::{TestSet, learning_error};

/// One model of the study before component selection.
#[derive(Debug, Clone)]
struct Job {
    method: Method,
    arrangement: Arrangement,
    label: String,
    sizes: Vec<usize>,
    inputs: Vec<Inputs>,
}

fn jobs(study: &GmmStudy, n: usize) -> Vec<Job> {
    let mut v = Vec::new();
    for g in &study.single_grids {
        v.push(Job {
            method: Method::Single,
            arrangement: Arrangement::Grid,
            label: g.label(),
            sizes: vec![n],
            inputs: vec![Inputs::Grid(g.clone())],
        });
    }
    for gs in &study.decomposed_grids {
        v.push(Job {
            method: Method::Decomposition,
            arrangement: Arrangement::Grid,
            label: blocks_label(gs),
            sizes: gs.iter().map(Grid::dof).collect(),
            inputs: gs.iter().cloned().map(Inputs::Grid).collect(),
        });
    }
    for &m in &study.single_random {
        v.push(Job {
            method: Method::Single,
            arrangement: Arrangement::Random,
            label: format!("{m} random"),
            sizes: vec![n],
            inputs: vec![Inputs::Random(m)],
        });
    }
    for &m in &study.decomposed_random {
        v.push(Job {
            method: Method::Decomposition,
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
    stats: ErrorStats,
}

/// What every fit of a study shares: the experiment, its settings, the robot and the two
/// evaluation sets.
struct Bench<'a> {
    id: &'a str,
    study: &'a GmmStudy,
    robot: &'a DhRobot,
    validation: TestSet,
    test: TestSet,
}

/// Fits one model with `ks` components per block from the stream `seed` and scores it.
fn fit_one(bench: &Bench<'_>, job: &Job, ks: &[usize], seed: u64) -> Result<Fitted, Error> {
    let id = bench.id;
    let blocks = Blocks::from_sizes(&job.sizes).map_err(|e| learning_error(id, e))?;
    let specs: Vec<_> = job
        .inputs
        .iter()
        .zip(ks)
        .map(|(i, &k)| gmm_spec(i, k, &bench.study.em))
        .collect();
    let mut sim = SimulatedRobot::new(bench.robot.clone());
    let mut rng = task_rng(seed, &format!("{id}/learn"), 0);
    let model = learn(&mut sim, &specs, &LearnOptions::new(blocks), &mut rng)
        .map_err(|e| learning_error(id, format!("{}: {e}", job.label)))?;
    Ok(Fitted {
        samples: model.samples(),
        validation_mm: bench.validation.mean_mm(id, &model)?,
        stats: bench.test.evaluate(id, &model)?,
    })
}

/// Runs the GMM study: every (model, component count) pair is a task; per model the count
/// with the lowest validation error is reported with its test error.
pub fn run(
    id: &str,
    study: &GmmStudy,
    robot: &DhRobot,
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
    let bench = Bench {
        id,
        study,
        robot,
        validation,
        test,
    };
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
            let f = fit_one(&bench, &jobs[*j], ks, seed)?;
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
                    method: job.method,
                    arrangement: job.arrangement,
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
