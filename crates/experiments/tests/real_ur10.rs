//! R1's held-out numbers on the real UR10 (the vendored ipa Series C, split by row): a test
//! that fails when the calibration or the learned models regress against the study's goals and
//! the independent reference figures.

use kinedec_experiments::config::{ExperimentKind, ModelKind, Plan};
use kinedec_experiments::progress::{ProgressMode, Task};
use kinedec_experiments::real_study::{self, RealArmResult};

fn run(models: Vec<ModelKind>) -> RealArmResult {
    let plan = Plan::quick(2026).expect("the quick plan is valid");
    let e = plan
        .experiments
        .iter()
        .find(|e| e.id == "R1")
        .expect("the quick plan has R1");
    let ExperimentKind::RealArm(mut study) = e.kind.clone() else {
        panic!("R1 is a real-arm study");
    };
    study.models = models;
    study.transfer.clear();
    real_study::run("R1", &study, plan.seed, |n| {
        Task::new(ProgressMode::Silent, "R1", n)
    })
    .expect("R1 runs")
}

fn mean(r: &RealArmResult, kind: ModelKind, samples: usize) -> f64 {
    r.models
        .iter()
        .find(|m| m.model == kind && m.samples == samples)
        .map(|m| m.held_out.mean_mm)
        .unwrap_or_else(|| panic!("{kind:?} from {samples} rows was fitted"))
}

#[test]
fn calibration_and_learning_meet_their_held_out_goals_on_the_real_ur10() {
    let r = run(vec![
        ModelKind::NominalFrames,
        ModelKind::Calibration,
        ModelKind::CalibrationResidual,
        ModelKind::LearnedNoNominal,
    ]);
    assert_eq!((r.rows, r.training, r.test), (2773, 2080, 693));
    // The independent scipy figures on the same split: 0.913 and 0.442 mm from 2080 rows,
    // 0.462 mm from 200 (to 0.01 mm: a different optimiser, the same minimum).
    for (kind, n, reference) in [
        (ModelKind::NominalFrames, 2080, 0.913),
        (ModelKind::Calibration, 2080, 0.442),
        (ModelKind::Calibration, 200, 0.462),
    ] {
        let ours = mean(&r, kind, n);
        assert!(
            (ours - reference).abs() < 0.01,
            "{kind:?} from {n} rows: {ours:.4} mm against the reference {reference} mm"
        );
    }
    for g in &r.goals {
        assert!(
            g.holds,
            "{}: {:?} at {:.4} mm, goal {} mm",
            g.what, g.model, g.value_mm, g.goal_mm
        );
    }
    assert!(mean(&r, ModelKind::LearnedNoNominal, 2080) <= 0.442);
    assert!(mean(&r, ModelKind::LearnedNoNominal, 200) <= 0.50);
    assert!(mean(&r, ModelKind::CalibrationResidual, 2080) <= 0.40);
}
