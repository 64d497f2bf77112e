//! A change of reference (Appendix A, eq. 24) on learned PSOMs, saved and loaded as one
//! `Decomposed<AnyModel>` file: the re-expressed model predicts what it did, and its blocks are
//! (for exact trigonometric PSOMs, to 1e-9) the ones learning at the new reference gives.

use kinedec_core::{Blocks, Decomposed, LearnOptions, learn, seeded_rng};
use kinedec_learners::{AnyModel, PsomSpec};
use kinedec_lie::{Se3, Vector3};
use kinedec_robot::{Robot, RobotError};

/// A spatial 3R arm (z, x, z axes, offset links), observed at the end effector only.
struct Arm {
    moves: usize,
}

impl Arm {
    fn fk(q: &[f64]) -> Se3 {
        Se3::from_rotation_z(q[0])
            * Se3::from_translation(Vector3::new(0.4, 0.0, 0.1))
            * Se3::from_rotation_x(q[1])
            * Se3::from_translation(Vector3::new(0.0, 0.3, 0.0))
            * Se3::from_rotation_z(q[2])
            * Se3::from_translation(Vector3::new(0.2, 0.0, -0.1))
    }
}

impl Robot for Arm {
    fn dof(&self) -> usize {
        3
    }
    fn limits(&self) -> Vec<(f64, f64)> {
        vec![(-1.0, 1.0), (-0.8, 0.9), (-1.2, 0.7)]
    }
    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        kinedec_robot::check_joints(q, &self.limits())?;
        self.moves += 1;
        Ok(Arm::fk(q))
    }
    fn movements(&self) -> usize {
        self.moves
    }
}

fn learned(reference: &[f64]) -> Decomposed<AnyModel> {
    let mut arm = Arm { moves: 0 };
    let options =
        LearnOptions::new(Blocks::from_sizes(&[1, 2]).unwrap()).reference(reference.to_vec());
    learn(
        &mut arm,
        &[PsomSpec::trigonometric(3)],
        &options,
        &mut seeded_rng(1),
    )
    .unwrap()
    .map_models(AnyModel::from)
    .unwrap()
}

fn gap(a: &Se3, b: &Se3) -> f64 {
    a.to_vec12()
        .iter()
        .zip(b.to_vec12())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_re_referenced_model_saves_loads_and_matches_learning_at_the_new_reference() {
    let (r, r2) = ([0.0, 0.0, 0.0], [0.5, -0.6, 0.3]);
    let model = learned(&r);
    let samples = model.samples();
    let moved: Decomposed<AnyModel> = model
        .with_reference(&r2)
        .unwrap()
        .map_models(AnyModel::from)
        .unwrap();
    assert_eq!(moved.samples(), samples, "no movement is spent");
    let json = moved.to_json().unwrap();
    assert!(json.contains(r#""kind": "gauged""#));
    let back = Decomposed::<AnyModel>::from_json(&json).unwrap();
    assert_eq!(back.reference(), &r2);
    assert_eq!(back.models()[1].kind(), "gauged");
    let direct = learned(&r2);
    for q in [[0.3, 0.2, -0.9], [-0.7, 0.8, 0.1], [0.0, -0.5, 0.6]] {
        let truth = Arm::fk(&q);
        assert!(gap(&back.predict(&q).unwrap(), &truth) < 1e-12);
        for (j, (a, b)) in back
            .block_poses(&q)
            .unwrap()
            .iter()
            .zip(direct.block_poses(&q).unwrap())
            .enumerate()
        {
            assert!(gap(a, &b) < 1e-9, "block {j}: {:e}", gap(a, &b));
        }
        // The Jacobian survives the round trip too.
        let (jb, jd) = (back.jacobian(&q).unwrap(), direct.jacobian(&q).unwrap());
        assert!((jb.jacobian - jd.jacobian).amax() < 1e-9);
    }
    // The block after the first is the identity at the new reference (eq. 20).
    assert!(gap(&back.block_poses(&r2).unwrap()[1], &Se3::identity()) < 1e-12);
}
