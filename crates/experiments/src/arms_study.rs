//! The published-arms study (T6, docs/THEORY.md §8): URDF arms learned through the
//! decomposition core by a single map and by decompositions, node counts increased until a
//! target mean position error is reached or a size budget is spent.
//!
//! Each arm is a `kinedec_chain::SerialChain` loaded from its URDF and restricted to the
//! study's ranges (rotary joints `±range_deg` about the middle of their limits, about 0 when
//! continuous; prismatic joints the central `prismatic_fraction` of their travel), simulated by
//! `kinedec_chain::Simulated`: the core sees it only as a `kinedec_robot::Robot`. One curve —
//! an (arm, basis, block count) — is learned model after model, since where it stops depends on
//! what the previous model reached; the curves run in parallel, and every model's seed comes
//! from the master seed and its name, so the result file does not depend on the thread count.

use std::path::{Path, PathBuf};

use kinedec_chain::{JointType, SerialChain, Simulated};
use kinedec_core::{Blocks, LearnOptions, learn};
use kinedec_learners::{AxisKind, PsomSpec};
use rayon::prelude::*;

use crate::Error;
use crate::config::{ArmSpec, ArmsStudy, GridBasis};
use crate::grid::{Grid, blocks_label};
use crate::progress::Task;
use crate::results::{ArmJoint, ArmPoint, ArmResult, ArmSeries, ArmsResult};
use crate::seeds::task_rng;
use crate::testset::{TestSet, learning_error};

/// The kinedec repository (two levels above this crate), where the built-in plans' `robots/`
/// files live.
fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Where the URDF file named `urdf` is: as given when absolute or present relative to the
/// current directory, else relative to the kinedec repository.
pub fn resolve_urdf(urdf: &str) -> PathBuf {
    let given = PathBuf::from(urdf);
    if given.is_absolute() || given.exists() {
        given
    } else {
        repo_root().join(given)
    }
}

/// Loads an arm's chain from its URDF file and base/tip links.
pub fn load_arm(id: &str, arm: &ArmSpec) -> Result<SerialChain, Error> {
    let path = resolve_urdf(&arm.urdf);
    SerialChain::from_urdf_file(&path, arm.base.as_deref(), arm.tip.as_deref()).map_err(|e| {
        Error::Learning {
            id: id.to_owned(),
            reason: format!("arm '{}' ({}): {e}", arm.name, path.display()),
        }
    })
}

/// The study's range of one joint: rotary joints `±half_width` (radians) about the middle of
/// their limits (about 0 when unlimited), clipped to the limits; prismatic joints the central
/// `fraction` of their travel.
pub fn study_range(
    kind: JointType,
    limits: Option<(f64, f64)>,
    half_width: f64,
    fraction: f64,
) -> (f64, f64) {
    match (kind, limits) {
        (JointType::Prismatic, Some((lo, hi))) => {
            let (mid, half) = (0.5 * (lo + hi), 0.5 * fraction * (hi - lo));
            (mid - half, mid + half)
        }
        (_, Some((lo, hi))) => {
            let mid = 0.5 * (lo + hi);
            ((mid - half_width).max(lo), (mid + half_width).min(hi))
        }
        (_, None) => (-half_width, half_width),
    }
}

/// The arm restricted to the study's ranges (a continuous joint becomes a revolute joint with
/// the study's limits: the same kinematics), and its joints as the result file records them.
pub fn restrict(
    id: &str,
    name: &str,
    chain: &SerialChain,
    study: &ArmsStudy,
) -> Result<(SerialChain, Vec<ArmJoint>), Error> {
    restrict_to(
        id,
        name,
        chain,
        study.range_deg.to_radians(),
        study.prismatic_fraction,
    )
}

/// [`restrict`] with the ranges given directly: rotary joints `±half_width` (radians) about
/// the middle of their limits, prismatic joints the central `fraction` of their travel.
pub fn restrict_to(
    id: &str,
    name: &str,
    chain: &SerialChain,
    half_width: f64,
    fraction: f64,
) -> Result<(SerialChain, Vec<ArmJoint>), Error> {
    let mut desc = chain.description().clone();
    let mut joints = Vec::with_capacity(desc.joints.len());
    for j in &mut desc.joints {
        let (lo, hi) = study_range(j.kind, j.limits, half_width, fraction);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::Learning {
                id: id.to_owned(),
                reason: format!(
                    "arm '{name}': joint `{}` has no usable range ({lo}, {hi})",
                    j.name
                ),
            });
        }
        joints.push(ArmJoint {
            name: j.name.clone(),
            kind: j.kind.as_str().to_owned(),
            range: [lo, hi],
        });
        if j.kind == JointType::Continuous {
            j.kind = JointType::Revolute;
        }
        j.limits = Some((lo, hi));
    }
    let restricted = SerialChain::try_from(desc).map_err(|e| Error::Learning {
        id: id.to_owned(),
        reason: format!("arm '{name}': {e}"),
    })?;
    Ok((restricted, joints))
}

/// Nodes and axis kinds of every joint for `q` nodes per joint of `basis`: the trigonometric
/// basis gives a prismatic joint a linear axis (2 equidistant nodes), on which the kinematics
/// is exactly linear; the polynomial bases put `q` nodes on every joint.
pub fn joint_axes(basis: GridBasis, q: usize, prismatic: &[bool]) -> Vec<(usize, AxisKind)> {
    prismatic
        .iter()
        .map(|&p| match basis {
            GridBasis::Equidistant => (q, AxisKind::Equidistant),
            GridBasis::Chebyshev => (q, AxisKind::Chebyshev),
            GridBasis::Trigonometric if p => (2, AxisKind::Equidistant),
            GridBasis::Trigonometric => (q, AxisKind::Trigonometric),
        })
        .collect()
}

/// One curve to learn.
#[derive(Debug, Clone)]
struct Curve {
    arm: usize,
    basis: GridBasis,
    nodes: Vec<usize>,
    blocks: Blocks,
}

/// Nodes of all blocks for `q` nodes per joint (an upper bound of the movements).
fn grid_size(axes: &[(usize, AxisKind)], blocks: &Blocks) -> usize {
    blocks
        .ranges()
        .into_iter()
        .map(|r| {
            axes[r]
                .iter()
                .fold(1usize, |acc, (n, _)| acc.saturating_mul(*n))
        })
        .fold(0usize, usize::saturating_add)
}

/// Learns one curve on a fresh simulated copy of the arm per model.
fn run_curve(
    id: &str,
    arm_name: &str,
    chain: &SerialChain,
    test: &TestSet,
    curve: &Curve,
    study: &ArmsStudy,
    master: u64,
) -> Result<ArmSeries, Error> {
    let prismatic: Vec<bool> = chain
        .joints()
        .iter()
        .map(|j| j.kind == JointType::Prismatic)
        .collect();
    let mut series = ArmSeries {
        basis: curve.basis,
        blocks: curve.blocks.sizes().to_vec(),
        points: Vec::new(),
        over_budget: None,
    };
    let finest = study.finest_target_mm();
    for &q in &curve.nodes {
        let axes = joint_axes(curve.basis, q, &prismatic);
        if grid_size(&axes, &curve.blocks) > study.max_samples {
            series.over_budget = Some(q);
            break;
        }
        let mut specs = Vec::new();
        let mut grids = Vec::new();
        for r in curve.blocks.ranges() {
            let (nodes, kinds): (Vec<usize>, Vec<AxisKind>) = axes[r].iter().copied().unzip();
            grids.push(Grid::new(nodes.clone())?);
            specs.push(PsomSpec::per_joint(nodes, kinds));
        }
        let mut sim = Simulated::new(chain.clone());
        let stream = format!(
            "{id}/{arm_name}/{}/{}/learn",
            curve.basis.label(),
            curve.blocks.len()
        );
        let mut rng = task_rng(master, &stream, q as u64);
        let model = learn(
            &mut sim,
            &specs,
            &LearnOptions::new(curve.blocks.clone()),
            &mut rng,
        )
        .map_err(|e| learning_error(id, format!("arm '{arm_name}': {e}")))?;
        let stats = test.evaluate(id, &model)?;
        let reached = stats.position_mean_mm() <= finest;
        series.points.push(ArmPoint {
            nodes: q,
            label: blocks_label(&grids),
            samples: model.samples(),
            stats,
        });
        if reached {
            break;
        }
    }
    Ok(series)
}

/// Rough cost of a curve for scheduling and progress: the nodes of its largest model within
/// the budget.
fn curve_cost(curve: &Curve, prismatic: &[bool], budget: usize) -> u64 {
    curve
        .nodes
        .iter()
        .map(|&q| grid_size(&joint_axes(curve.basis, q, prismatic), &curve.blocks))
        .filter(|&n| n <= budget)
        .map(|n| n as u64)
        .sum::<u64>()
        .max(1)
}

/// Runs the study: every arm's curves in parallel (most expensive first); the result lists the
/// arms and their curves in plan order.
pub fn run(
    id: &str,
    study: &ArmsStudy,
    master: u64,
    task_for: impl FnOnce(u64) -> Task,
) -> Result<ArmsResult, Error> {
    let mut chains = Vec::with_capacity(study.arms.len());
    let mut tests = Vec::with_capacity(study.arms.len());
    let mut results = Vec::with_capacity(study.arms.len());
    for arm in &study.arms {
        let (chain, joints) = restrict(id, &arm.name, &load_arm(id, arm)?, study)?;
        let mut rng = task_rng(master, &format!("{id}/{}/test", arm.name), 0);
        let configs = (0..study.test_points)
            .map(|_| chain.random_configuration(&mut rng))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| learning_error(id, format!("arm '{}': {e}", arm.name)))?;
        let flat: Vec<f64> = configs.iter().flatten().copied().collect();
        let truth = chain
            .fk_many(&flat)
            .map_err(|e| learning_error(id, format!("arm '{}': {e}", arm.name)))?;
        tests.push(TestSet { configs, truth });
        results.push(ArmResult {
            name: arm.name.clone(),
            urdf: arm.urdf.clone(),
            joints,
            series: Vec::new(),
        });
        chains.push(chain);
    }
    let mut curves = Vec::new();
    for (a, chain) in chains.iter().enumerate() {
        for b in &study.bases {
            for &d in &study.blocks {
                let blocks = Blocks::paper_rule(chain.dof(), d).map_err(|e| {
                    learning_error(id, format!("arm '{}': {e}", study.arms[a].name))
                })?;
                curves.push(Curve {
                    arm: a,
                    basis: b.basis,
                    nodes: b.nodes.clone(),
                    blocks,
                });
            }
        }
    }
    let prismatic: Vec<Vec<bool>> = chains
        .iter()
        .map(|c| {
            c.joints()
                .iter()
                .map(|j| j.kind == JointType::Prismatic)
                .collect()
        })
        .collect();
    let costs: Vec<u64> = curves
        .iter()
        .map(|c| curve_cost(c, &prismatic[c.arm], study.max_samples))
        .collect();
    let task = task_for(costs.iter().sum());
    let mut order: Vec<usize> = (0..curves.len()).collect();
    order.sort_by(|&a, &b| costs[b].cmp(&costs[a]).then(a.cmp(&b)));
    let mut done: Vec<(usize, ArmSeries)> = order
        .par_iter()
        .with_max_len(1)
        .map(|&i| {
            let c = &curves[i];
            let name = &study.arms[c.arm].name;
            let series = run_curve(id, name, &chains[c.arm], &tests[c.arm], c, study, master)?;
            let last = series.points.last();
            task.inc(
                costs[i],
                &format!(
                    "{name}, {} {}: {} ({} samples) {} mm",
                    curve_name(&series),
                    series.basis.label(),
                    last.map_or("—".to_owned(), |p| p.label.clone()),
                    last.map_or(0, |p| p.samples),
                    crate::report::mm(last.map_or(f64::NAN, |p| p.stats.position_mean_mm()))
                ),
            );
            Ok((i, series))
        })
        .collect::<Result<_, Error>>()?;
    done.sort_by_key(|(i, _)| *i);
    for (i, s) in done {
        results[curves[i].arm].series.push(s);
    }
    task.finish();
    Ok(ArmsResult { arms: results })
}

/// `single map` or `2 blocks (4+3)`.
pub fn curve_name(s: &ArmSeries) -> String {
    if s.is_single() {
        "single map".to_owned()
    } else {
        let sizes: Vec<String> = s.blocks.iter().map(usize::to_string).collect();
        format!("{} blocks ({})", s.blocks.len(), sizes.join("+"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BasisSweep;
    use crate::progress::ProgressMode;

    fn arm(name: &str, urdf: &str, base: &str, tip: &str) -> ArmSpec {
        ArmSpec {
            name: name.into(),
            urdf: urdf.into(),
            base: Some(base.into()),
            tip: Some(tip.into()),
        }
    }

    fn study(arms: Vec<ArmSpec>, psom: Vec<usize>, targets_mm: Vec<f64>) -> ArmsStudy {
        ArmsStudy {
            arms,
            range_deg: 60.0,
            prismatic_fraction: 1.0 / 3.0,
            test_points: 60,
            blocks: vec![1, 2],
            bases: vec![
                BasisSweep {
                    basis: GridBasis::Equidistant,
                    nodes: psom,
                },
                BasisSweep {
                    basis: GridBasis::Trigonometric,
                    nodes: vec![3],
                },
            ],
            targets_mm,
            max_samples: 5000,
        }
    }

    fn run_quietly(s: &ArmsStudy) -> ArmsResult {
        s.validate().expect("valid study");
        run("X1", s, 7, |total| {
            Task::new(ProgressMode::Silent, "X1", total)
        })
        .expect("runs")
    }

    #[test]
    fn ranges_are_centred_clipped_and_prismatic_fractions() {
        let w = 60f64.to_radians();
        let (lo, hi) = study_range(JointType::Revolute, Some((-3.0718, -0.0698)), w, 0.5);
        assert!(
            (0.5 * (lo + hi) - (-3.0718 - 0.0698) / 2.0).abs() < 1e-12
                && (hi - lo - 2.0 * w).abs() < 1e-12
        );
        // Clipped to narrow limits.
        assert_eq!(
            study_range(JointType::Revolute, Some((-0.5, 0.5)), w, 0.5),
            (-0.5, 0.5)
        );
        // Continuous joints: about 0.
        assert_eq!(study_range(JointType::Continuous, None, w, 0.5), (-w, w));
        // Prismatic: the central fraction of the travel.
        let (lo, hi) = study_range(JointType::Prismatic, Some((0.3, 1.2)), w, 1.0 / 3.0);
        assert!(
            (lo - 0.6).abs() < 1e-12 && (hi - 0.9).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    #[test]
    fn trigonometric_grids_are_exact_and_psom_error_falls_with_nodes() {
        let s = study(
            vec![
                arm("UR5e", "robots/ur5e.urdf", "base_link", "tool0"),
                arm("Stanford arm", "robots/stanford.urdf", "base", "flange"),
            ],
            vec![2, 3, 4],
            vec![1e-3],
        );
        let r = run_quietly(&s);
        assert_eq!(r.arms.len(), 2);
        let stanford = &r.arms[1];
        assert_eq!(stanford.joints[2].kind, "prismatic");
        for a in &r.arms {
            assert_eq!(a.series.len(), 4, "{}: 2 bases × 2 splits", a.name);
            for c in &a.series {
                let means: Vec<f64> = c.points.iter().map(|p| p.stats.position_mean).collect();
                match c.basis {
                    GridBasis::Trigonometric => {
                        // 3 nodes per rotary joint (2 on the prismatic one) represent the
                        // kinematics exactly: rounding-level error, metres.
                        assert_eq!(c.points.len(), 1);
                        assert!(means[0] < 1e-9, "{}: {means:?}", a.name);
                        assert!(c.points[0].stats.orientation_mean < 1e-9);
                    }
                    _ => {
                        // 2, 3, 4 nodes per joint: each model is more precise than the last,
                        // and none reaches 1 µm, so the curve runs to the end of the sweep.
                        assert_eq!(c.points.len(), 3, "{}", a.name);
                        assert!(
                            means.windows(2).all(|w| w[1] < 0.5 * w[0]),
                            "{} {:?}: {means:?}",
                            a.name,
                            c.blocks
                        );
                        assert_eq!(c.over_budget, None);
                    }
                }
            }
            // The 2-block decomposition costs fewer movements than the single map at 4 nodes.
            let psom = |n: usize| {
                a.series
                    .iter()
                    .find(|c| c.basis == GridBasis::Equidistant && c.blocks.len() == n)
                    .and_then(|c| c.points.last())
                    .expect("a PSOM curve")
            };
            assert_eq!(psom(1).samples, 4096);
            assert!(psom(2).samples < 200, "{}", psom(2).samples);
        }
        // The prismatic joint gets 2 linear nodes under the trigonometric basis.
        let exact = stanford
            .series
            .iter()
            .find(|c| c.basis == GridBasis::Trigonometric && c.is_single())
            .expect("exact single map");
        assert_eq!(exact.points[0].samples, 3 * 3 * 2 * 27);
    }

    #[test]
    fn a_curve_stops_at_the_budget_and_at_the_finest_target() {
        let mut s = study(
            vec![arm("UR5e", "robots/ur5e.urdf", "base_link", "tool0")],
            vec![2, 3, 4, 5],
            vec![1e-3],
        );
        s.bases.truncate(1);
        s.blocks = vec![1];
        s.max_samples = 1000;
        let r = run_quietly(&s);
        let c = &r.arms[0].series[0];
        // 4⁶ = 4096 nodes exceed the budget: the curve ends at 3⁶ and says so.
        assert_eq!(c.points.iter().map(|p| p.nodes).collect::<Vec<_>>(), [2, 3]);
        assert_eq!(c.over_budget, Some(4));
        // A target the first model already meets ends the curve there.
        s.targets_mm = vec![1e6];
        let r = run_quietly(&s);
        assert_eq!(r.arms[0].series[0].points.len(), 1);
        assert_eq!(r.arms[0].series[0].over_budget, None);
    }

    #[test]
    fn a_missing_urdf_names_the_arm_and_the_file() {
        let s = study(
            vec![arm("mine", "/nonexistent/arm.urdf", "base", "tool0")],
            vec![2],
            vec![1.0],
        );
        let err =
            run("X1", &s, 7, |t| Task::new(ProgressMode::Silent, "X1", t)).expect_err("no file");
        let msg = err.to_string();
        assert!(
            msg.contains("arm 'mine'") && msg.contains("/nonexistent/arm.urdf"),
            "{msg}"
        );
        assert_eq!(resolve_urdf("/abs/x.urdf"), PathBuf::from("/abs/x.urdf"));
        assert!(resolve_urdf("robots/panda.urdf").exists());
    }
}
