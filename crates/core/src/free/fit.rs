//! [`fit_free`] and [`fit_free_from_data`]: the checks, the start(s), the fit and the report.

use std::ops::Range;

use kinedec_lie::{Projection, Se3};
use nalgebra::{DMatrix, DVector};
use rand::Rng;

use super::solve::{Problem, Target, cost, fit_block, levenberg_marquardt, prediction, residuals};
use super::start::random_start;
use super::sweep::Sweeper;
use super::{FreeFitOptions, FreeObservations, Measured, Observed};
use crate::{CoreError, Decomposed, OutputProjection, PoseModel, Result};

/// A joint whose values over all samples differ by at most this much (radians or metres)
/// never moved: the data cannot tell what moving it does.
pub const STATIC_TOLERANCE: f64 = 1e-9;

/// Sweeps after which a start still above [`STALL_FACTOR`] times the best start's RMS residual
/// is abandoned.
const STALL_SWEEPS: usize = 30;
/// See [`STALL_SWEEPS`].
const STALL_FACTOR: f64 = 5.0;

/// Two starts whose RMS residuals differ by at most this much (m) agree whatever
/// [`FreeFitOptions::agreement`] says: a micrometre is below any measurement, and noise-free
/// data leave residuals of rounding size that differ by large factors.
const AGREEMENT_FLOOR: f64 = 1e-6;

/// How one start of a fit went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartOutcome {
    /// RMS residual per measured point at the start (m; rotation entries of pose samples
    /// scaled by the rotation weight, samples by their standard deviations).
    pub rms_before: f64,
    /// RMS residual after the fit from this start.
    pub rms_after: f64,
    /// Alternating least-squares sweeps made.
    pub sweeps: usize,
    /// Levenberg–Marquardt iterations made.
    pub iterations: usize,
    /// Abandoned early: still far above the best start's residual after its first iterations.
    pub stalled: bool,
}

/// What a free fit did.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeReport {
    /// Samples fitted.
    pub samples: usize,
    /// Scalar equations (rows per sample × samples).
    pub equations: usize,
    /// Weights fitted (with the last block as reflector points for positions-only data).
    pub parameters: usize,
    /// Directions of the weights that do not change the product (12 per junction of blocks).
    pub gauge: usize,
    /// Every start tried, in order ([`fit_free`]: the one given).
    pub starts: Vec<StartOutcome>,
    /// The index in [`FreeReport::starts`] of the start kept.
    pub chosen: usize,
    /// RMS residual of the kept start before its fit (m, as [`StartOutcome::rms_before`]).
    pub rms_before: f64,
    /// RMS residual after (m).
    pub rms_after: f64,
    /// Per sample: the distance between measured and predicted position (m; the mean over the
    /// reflectors for positions-only data).
    pub position_errors: Vec<f64>,
    /// Per sample: the rotation angle between measured and predicted orientation (rad), for
    /// pose data.
    pub rotation_errors: Option<Vec<f64>>,
    /// What the model now records as observed ([`Decomposed::observed`]).
    pub observed: Observed,
}

impl FreeReport {
    /// `parameters − gauge`: what the data must determine.
    pub fn identifiable(&self) -> usize {
        self.parameters.saturating_sub(self.gauge)
    }
}

/// The fixed data of the fit and how to turn its parameters back into the model.
struct Setup {
    pb: Problem,
    ranges: Vec<Range<usize>>,
    gauge: usize,
}

fn setup<M: PoseModel>(
    model: &Decomposed<M>,
    data: &FreeObservations,
    options: &FreeFitOptions,
) -> Result<Setup> {
    options.check()?;
    if data.dof() != model.dof() {
        return Err(CoreError::WrongLength {
            what: "the observations' joint vectors".into(),
            got: data.dof(),
            expected: model.dof(),
        });
    }
    let ranges: Vec<Range<usize>> = model.blocks().ranges_iter().collect();
    let n = data.len();
    let mut p = Vec::with_capacity(ranges.len());
    let mut phi = Vec::with_capacity(ranges.len());
    for (j, r) in ranges.iter().enumerate() {
        let m = &model.models()[j];
        let mut rows = Vec::new();
        let mut len = None;
        for (i, q) in data.joints().iter().enumerate() {
            let Some(row) = m
                .linear_basis(&q[r.clone()])
                .map_err(|e| e.at_sample(i).in_block(j))?
            else {
                return Err(CoreError::InvalidModel(format!(
                    "block {} is not linear in its weights; a free fit needs a basis learner \
                     (Fourier or PSOM)",
                    j + 1
                )));
            };
            match len {
                None => {
                    len = Some(row.len());
                    rows.reserve(n * row.len());
                }
                Some(l) if l != row.len() => {
                    return Err(CoreError::InvalidModel(format!(
                        "block {} gave basis rows of {l} and {} entries",
                        j + 1,
                        row.len()
                    )));
                }
                _ => {}
            }
            rows.extend_from_slice(&row);
        }
        p.push(len.unwrap_or(0));
        phi.push(rows);
    }
    // A joint that never moves: refused when its block's basis depends on it.
    let spans = data.joint_spans();
    for (joint, &(lo, hi)) in spans.iter().enumerate() {
        if hi - lo > STATIC_TOLERANCE {
            continue;
        }
        let j = ranges.iter().position(|r| r.contains(&joint)).unwrap_or(0);
        let r = ranges[j].clone();
        let q0 = data.joints()[0][r.clone()].to_vec();
        let mut q1 = q0.clone();
        q1[joint - r.start] += 1.0;
        let m = &model.models()[j];
        let (a, b) = (m.linear_basis(&q0)?, m.linear_basis(&q1)?);
        if let (Some(a), Some(b)) = (a, b)
            && a.iter()
                .zip(&b)
                .any(|(x, y)| (x - y).abs() > 1e-12 * (1.0 + x.abs()))
        {
            return Err(CoreError::StaticJoint { joint, value: lo });
        }
    }
    let target = match data.measured() {
        Measured::Poses(poses) => Target::Pose(poses.iter().map(Se3::to_vec12).collect()),
        Measured::Points { reflectors, points } => Target::Points {
            reflectors: *reflectors,
            points: points.iter().map(|x| [x[0], x[1], x[2]]).collect(),
        },
    };
    let sw = match data.sigmas() {
        None => vec![1.0; n],
        Some(s) => {
            let w: Vec<f64> = s.iter().map(|s| 1.0 / (s * s)).collect();
            let mean = w.iter().sum::<f64>() / n as f64;
            w.iter().map(|x| x / mean).collect()
        }
    };
    let pb = Problem {
        n,
        p,
        phi,
        target,
        sw,
        rot_w: options.rotation_weight,
    };
    let parameters: usize = (0..pb.d()).map(|j| pb.len(j)).sum();
    let gauge = 12 * (pb.d() - 1);
    let identifiable = parameters.saturating_sub(gauge);
    let equations = n * pb.rows();
    if equations < identifiable {
        return Err(CoreError::TooFewSamples {
            samples: n,
            equations,
            parameters,
            gauge,
            identifiable,
            needed: identifiable.div_ceil(pb.rows()),
        });
    }
    Ok(Setup { pb, ranges, gauge })
}

/// RMS residual per measured point.
fn rms(pb: &Problem, w: &[Vec<f64>]) -> f64 {
    let points = pb.n * pb.reflectors().unwrap_or(1);
    (residuals(pb, w).iter().sum::<f64>() / points as f64).sqrt()
}

/// Anderson mixing depth of the accelerated sweeps (docs/THEORY.md §12).
const ANDERSON_DEPTH: usize = 6;

fn flatten(w: &[Vec<f64>]) -> Vec<f64> {
    w.iter().flatten().copied().collect()
}

fn unflatten(x: &[f64], w: &mut [Vec<f64>]) {
    let mut o = 0;
    for b in w.iter_mut() {
        let n = b.len();
        b.copy_from_slice(&x[o..o + n]);
        o += n;
    }
}

/// Anderson's extrapolation of the sweep map from its last iterates `g` and residuals
/// `f = g(x) − x`: `g_k − ΔG·γ` with `γ = argmin ‖f_k − ΔF·γ‖`.
fn anderson(g: &[Vec<f64>], f: &[Vec<f64>]) -> Option<Vec<f64>> {
    let k = g.len();
    if k < 2 {
        return None;
    }
    let n = g[0].len();
    let cols = k - 1;
    let df = DMatrix::<f64>::from_fn(n, cols, |r, c| f[c + 1][r] - f[c][r]);
    let fk = DVector::<f64>::from_column_slice(&f[k - 1]);
    let mut h = df.transpose() * &df;
    let scale = (0..cols).map(|c| h[(c, c)]).fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for c in 0..cols {
        h[(c, c)] += 1e-12 * scale;
    }
    let gamma = h.cholesky()?.solve(&(df.transpose() * fk));
    let mut x = g[k - 1].clone();
    for c in 0..cols {
        for (r, xr) in x.iter_mut().enumerate() {
            *xr -= gamma[c] * (g[c + 1][r] - g[c][r]);
        }
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Fits from `w` (the start) in place: alternating least-squares sweeps accelerated by Anderson
/// mixing (an extrapolated iterate is kept only when it lowers the cost, so the cost never
/// rises), then the joint polish. `stall`: `(sweeps, cost)`, give up when the cost is still
/// above `cost` after that many sweeps.
fn run(
    pb: &Problem,
    w: &mut [Vec<f64>],
    options: &FreeFitOptions,
    stall: Option<(usize, f64)>,
) -> Result<StartOutcome> {
    let w0 = w.to_vec();
    let mut sweeper = Sweeper::new(pb, w);
    let lam: Vec<f64> = sweeper.scales().iter().map(|s| options.ridge * s).collect();
    let rms_before = rms(pb, w);
    let mut last = cost(pb, w, &w0, &lam);
    let mut sweeps = 0;
    let mut quiet = 0;
    let mut x = flatten(w);
    let (mut gs, mut fs): (Vec<Vec<f64>>, Vec<Vec<f64>>) = (Vec::new(), Vec::new());
    let mut stalled = false;
    while sweeps < options.sweeps {
        if let Some((after, level)) = stall
            && sweeps >= after
            && last > level
        {
            stalled = true;
            break;
        }
        sweeper.sweep(w, &w0, &lam)?;
        sweeps += 1;
        let g = flatten(w);
        let cg = cost(pb, w, &w0, &lam);
        fs.push(g.iter().zip(&x).map(|(a, b)| a - b).collect());
        gs.push(g.clone());
        if gs.len() > ANDERSON_DEPTH + 1 {
            gs.remove(0);
            fs.remove(0);
        }
        let mut c = cg;
        x = g;
        if let Some(xa) = anderson(&gs, &fs) {
            let mut trial = w.to_vec();
            unflatten(&xa, &mut trial);
            let ca = cost(pb, &trial, &w0, &lam);
            if ca.is_finite() && ca < cg {
                w.clone_from_slice(&trial);
                sweeper.reset(w);
                x = xa;
                c = ca;
            }
        }
        quiet = if last - c <= options.tolerance * last {
            quiet + 1
        } else {
            0
        };
        last = c;
        if quiet >= 3 {
            break;
        }
    }
    let iterations = if stalled || options.max_iterations == 0 {
        0
    } else {
        levenberg_marquardt(pb, w, &w0, &lam, options.max_iterations, options.tolerance)?
    };
    let rms_after = rms(pb, w);
    if !rms_after.is_finite() {
        return Err(CoreError::NonFinite {
            what: "free-fit residual".into(),
            value: rms_after,
        });
    }
    Ok(StartOutcome {
        rms_before,
        rms_after,
        sweeps,
        iterations,
        stalled,
    })
}

/// Every block's weights recovered from the model's own outputs at the samples (exact for a
/// model linear in the basis it reports), 12 per basis function.
fn current_weights<M: PoseModel>(
    model: &Decomposed<M>,
    data: &FreeObservations,
    s: &Setup,
) -> Result<Vec<Vec<f64>>> {
    let mut out = Vec::with_capacity(s.ranges.len());
    for (j, r) in s.ranges.iter().enumerate() {
        let m = &model.models()[j];
        let targets: Vec<[f64; 12]> = data
            .joints()
            .iter()
            .map(|q| m.predict_raw(&q[r.clone()]))
            .collect::<Result<_>>()
            .map_err(|e| e.in_block(j))?;
        let w = fit_block_full(&s.pb, j, &targets)?;
        out.push(w);
    }
    Ok(out)
}

/// Least squares of a full affine block (12 per basis function), even for the point block.
pub(super) fn fit_block_full(pb: &Problem, j: usize, targets: &[[f64; 12]]) -> Result<Vec<f64>> {
    // `fit_block` uses the block's own `q`; a full block needs 12: fit each of the 12 entries.
    let p = pb.p[j];
    let q = pb.q(j);
    if q == 12 {
        return fit_block(pb, j, targets, 1e-12);
    }
    let mut w = vec![0.0; 12 * p];
    for part in 0..12usize.div_ceil(q) {
        let cols: Vec<usize> = (part * q..((part + 1) * q).min(12)).collect();
        let t: Vec<[f64; 12]> = targets
            .iter()
            .map(|t| std::array::from_fn(|k| cols.get(k).map_or(0.0, |&c| t[c])))
            .collect();
        let x = fit_block(pb, j, &t, 1e-12)?;
        for a in 0..p {
            for (k, &c) in cols.iter().enumerate() {
                w[a * 12 + c] = x[a * q + k];
            }
        }
    }
    Ok(w)
}

/// The point block's parameters from a full block: reflector `r` at `offsets[r]` in the
/// block's frame (`c_{a,r} = M_a·o_r + t_a`, exact in the basis).
pub(super) fn points_from_block(pb: &Problem, full: &[f64], offsets: &[[f64; 3]]) -> Vec<f64> {
    let p = pb.p[pb.d() - 1];
    let q = 3 * offsets.len();
    let mut c = vec![0.0; p * q];
    for a in 0..p {
        let wa = &full[a * 12..(a + 1) * 12];
        for (r, o) in offsets.iter().enumerate() {
            for m in 0..3 {
                c[a * q + 3 * r + m] =
                    wa[3 * m] * o[0] + wa[3 * m + 1] * o[1] + wa[3 * m + 2] * o[2] + wa[9 + m];
            }
        }
    }
    c
}

/// The reflectors' offsets in the last block's frame from their measured distances (the
/// gauge of module notes): `[0, 0, 0]`, `[s, 0, 0]`, `[x3, y3, 0]`.
fn reflector_offsets(data: &FreeObservations) -> Result<Vec<[f64; 3]>> {
    let Measured::Points { reflectors, points } = data.measured() else {
        return Ok(vec![[0.0; 3]]);
    };
    let r = *reflectors;
    let dist = |a: usize, b: usize| {
        (0..data.len())
            .map(|i| (points[i * r + a] - points[i * r + b]).norm())
            .sum::<f64>()
            / data.len() as f64
    };
    let mut out = vec![[0.0; 3]];
    if r >= 2 {
        let s = dist(0, 1);
        if s <= 1e-6 {
            return Err(CoreError::InvalidParameter(format!(
                "reflectors 1 and 2 are {s} m apart on average: they must be distinct points"
            )));
        }
        out.push([s, 0.0, 0.0]);
        if r == 3 {
            let (d13, d23) = (dist(0, 2), dist(1, 2));
            let x3 = (s * s + d13 * d13 - d23 * d23) / (2.0 * s);
            let y3 = (d13 * d13 - x3 * x3).max(0.0).sqrt();
            if y3 <= 1e-6 {
                return Err(CoreError::InvalidParameter(format!(
                    "the three reflectors are collinear (reflector 3 is {y3} m off the line \
                     through 1 and 2): two reflectors give the same information"
                )));
            }
            out.push([x3, y3, 0.0]);
        }
    }
    Ok(out)
}

/// Writes the fitted parameters into the model and builds the report.
fn finish<M: PoseModel>(
    model: &mut Decomposed<M>,
    data: &FreeObservations,
    s: &Setup,
    w: &[Vec<f64>],
    last_full: Vec<f64>,
    starts: Vec<StartOutcome>,
    chosen: usize,
) -> Result<FreeReport> {
    let pb = &s.pb;
    let d = pb.d();
    let offsets = reflector_offsets(data)?;
    for (j, wj) in w.iter().enumerate().take(d) {
        let weights = if pb.is_point_block(j) {
            let q = pb.q(j);
            let mut full = last_full.clone();
            let o = &offsets;
            for a in 0..pb.p[j] {
                let c = |r: usize, m: usize| wj[a * q + 3 * r + m];
                for m in 0..3 {
                    full[a * 12 + 9 + m] = c(0, m);
                }
                if o.len() >= 2 {
                    for m in 0..3 {
                        full[a * 12 + 3 * m] = (c(1, m) - c(0, m)) / o[1][0];
                    }
                }
                if o.len() == 3 {
                    for m in 0..3 {
                        let x = full[a * 12 + 3 * m];
                        full[a * 12 + 3 * m + 1] = (c(2, m) - c(0, m) - o[2][0] * x) / o[2][1];
                    }
                }
            }
            full
        } else {
            wj.clone()
        };
        model.models_mut()[j]
            .set_linear_weights(weights)
            .map_err(|e| e.in_block(j))?;
    }
    model.set_projection(OutputProjection::None);
    let observed = match data.reflectors() {
        None => Observed::Pose,
        Some(_) => Observed::positions(&offsets),
    };
    model.set_observed(observed.clone())?;
    let mut position_errors = Vec::with_capacity(data.len());
    let mut rotation_errors = Vec::new();
    for i in 0..data.len() {
        let pred = prediction(pb, w, i);
        match data.measured() {
            Measured::Poses(poses) => {
                let t = poses[i];
                let predicted = Se3::from_vec12(&pred, Projection::GramSchmidt)?;
                position_errors.push(predicted.translation_distance(&t));
                rotation_errors.push(predicted.rotation_angle(&t));
            }
            Measured::Points { reflectors, points } => {
                let r = *reflectors;
                let e: f64 = (0..r)
                    .map(|k| {
                        let x = points[i * r + k];
                        ((pred[3 * k] - x[0]).powi(2)
                            + (pred[3 * k + 1] - x[1]).powi(2)
                            + (pred[3 * k + 2] - x[2]).powi(2))
                        .sqrt()
                    })
                    .sum();
                position_errors.push(e / r as f64);
            }
        }
    }
    let parameters = (0..d).map(|j| pb.len(j)).sum();
    let kept = starts[chosen];
    Ok(FreeReport {
        samples: data.len(),
        equations: data.len() * pb.rows(),
        parameters,
        gauge: s.gauge,
        starts,
        chosen,
        rms_before: kept.rms_before,
        rms_after: kept.rms_after,
        position_errors,
        rotation_errors: data.reflectors().is_none().then_some(rotation_errors),
        observed,
    })
}

/// Fits every block of `model` jointly to free observations, starting from the model's current
/// weights — for example each block's exact conversion from a nominal robot (module notes,
/// docs/THEORY.md §12).
///
/// Every block must be linear in its weights ([`PoseModel::linear_basis`]). Afterwards the
/// model composes raw affine blocks ([`OutputProjection::None`]) and records what was observed
/// ([`Decomposed::observed`]; for positions-only data the reflectors' offsets, and for one
/// reflector the last block's rotation stays as the start had it: it is not learned).
///
/// Refused up front, naming the numbers: joint vectors of the wrong length, fewer equations
/// than identifiable parameters ([`CoreError::TooFewSamples`]), a joint that never moves while
/// its block's basis depends on it ([`CoreError::StaticJoint`]); and bad options. Singular
/// normal equations or non-finite results are errors.
pub fn fit_free<M: PoseModel>(
    model: &mut Decomposed<M>,
    data: &FreeObservations,
    options: &FreeFitOptions,
) -> Result<FreeReport> {
    let s = setup(model, data, options)?;
    let mut full = current_weights(model, data, &s)?;
    let last_full = full[s.pb.d() - 1].clone();
    if let Some(r) = s.pb.reflectors() {
        let d = s.pb.d();
        full[d - 1] = points_from_block(&s.pb, &last_full, &vec![[0.0; 3]; r]);
    }
    let outcome = run(&s.pb, &mut full, options, None)?;
    finish(model, data, &s, &full, last_full, vec![outcome], 0)
}

/// Fits every block of `model` jointly to free observations **without any model of the robot**:
/// the model's current weights are not used, only its bases. Seeded random starts (each block a
/// rigid motion about random axes, fitted into its basis; docs/THEORY.md §12) are tried in
/// rounds of two, each fitted as by [`fit_free`]; a start still far above the best one after
/// ten joint iterations is abandoned. The search stops when the two best starts agree
/// ([`FreeFitOptions::agreement`]) or one reaches [`FreeFitOptions::accept_rms`], and keeps the
/// best.
///
/// When no start is accepted within [`FreeFitOptions::starts`], the model is left unchanged
/// and [`CoreError::NoStart`] names the best residual reached. The same seed gives the same
/// model whatever the thread count. Other errors as [`fit_free`].
pub fn fit_free_from_data<M: PoseModel>(
    model: &mut Decomposed<M>,
    data: &FreeObservations,
    options: &FreeFitOptions,
    rng: &mut dyn Rng,
) -> Result<FreeReport> {
    let s = setup(model, data, options)?;
    let seeds: Vec<u64> = (0..options.starts).map(|_| rng.next_u64()).collect();
    let points = s.pb.n * s.pb.reflectors().unwrap_or(1);
    let mut results: Vec<(StartOutcome, Vec<Vec<f64>>, Vec<f64>)> = Vec::new();
    let one = |seed: u64, best: Option<f64>| -> Result<(StartOutcome, Vec<Vec<f64>>, Vec<f64>)> {
        let (mut w, last_full) = random_start(&s.pb, data, &s.ranges, seed)?;
        let stall = best.map(|b| (STALL_SWEEPS, (STALL_FACTOR * b).powi(2) * points as f64));
        let outcome = run(&s.pb, &mut w, options, stall)?;
        Ok((outcome, w, last_full))
    };
    let mut accepted = None;
    for round in seeds.chunks(2) {
        let best = results
            .iter()
            .filter(|r| !r.0.stalled)
            .map(|r| r.0.rms_after)
            .fold(None, |acc: Option<f64>, x| {
                Some(acc.map_or(x, |a| a.min(x)))
            });
        let outcomes = match round {
            [a, b] => {
                let (x, y) = rayon::join(|| one(*a, best), || one(*b, best));
                vec![x?, y?]
            }
            [a] => vec![one(*a, best)?],
            _ => Vec::new(),
        };
        results.extend(outcomes);
        let mut order: Vec<usize> = (0..results.len())
            .filter(|&i| !results[i].0.stalled)
            .collect();
        order.sort_by(|&a, &b| results[a].0.rms_after.total_cmp(&results[b].0.rms_after));
        let Some(&first) = order.first() else {
            continue;
        };
        let best = results[first].0.rms_after;
        if options.accept_rms.is_some_and(|a| best <= a) {
            accepted = Some(first);
            break;
        }
        if let Some(&second) = order.get(1)
            && results[second].0.rms_after - best <= options.agreement * best + AGREEMENT_FLOOR
        {
            accepted = Some(first);
            break;
        }
    }
    let starts: Vec<StartOutcome> = results.iter().map(|r| r.0).collect();
    let Some(chosen) = accepted else {
        let mut finished: Vec<f64> = starts
            .iter()
            .filter(|o| !o.stalled)
            .map(|o| o.rms_after)
            .collect();
        finished.sort_by(f64::total_cmp);
        let best = starts
            .iter()
            .map(|o| o.rms_after)
            .fold(f64::INFINITY, f64::min);
        let detail = match finished.get(1) {
            Some(next) => format!(
                " and the next best {:.3} mm: no two starts agreed within {} %",
                next * 1e3,
                options.agreement * 100.0
            ),
            None => " and no second start finished to confirm it".into(),
        };
        return Err(CoreError::NoStart {
            starts: starts.len(),
            best_rms_mm: best * 1e3,
            detail,
        });
    };
    let (_, w, last_full) = results.swap_remove(chosen);
    finish(model, data, &s, &w, last_full, starts, chosen)
}

/// Weights and gauge of `model` for data with `reflectors` points per sample (`None`: poses):
/// `(parameters, gauge)`, what [`fit_free`] refuses too few samples for.
pub fn parameter_count<M: PoseModel>(
    model: &Decomposed<M>,
    data: &FreeObservations,
) -> Result<(usize, usize)> {
    let s = setup(model, data, &FreeFitOptions::default())?;
    let parameters = (0..s.pb.d()).map(|j| s.pb.len(j)).sum();
    Ok((parameters, s.gauge))
}
