//! Online learning is fault-tolerant (Algorithm 3, docs/THEORY.md §4): a NaN or wildly wrong
//! observation at a random place in the stream is rejected with an error naming the sample,
//! leaving the model as it was before that sample — or, with an outlier threshold, skipped and
//! counted, leaving the model bit for bit as if the sample had not been in the stream.

use kinedec_core::{
    Blocks, Decomposed, LearnOptions, OnlineOptions, adapt_on, learn, seeded_rng, uniform_configs,
};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_learners::{PsomModel, PsomSpec};
use kinedec_lie::{Se3, Vector3};
use kinedec_robot::{Robot, RobotError};
use proptest::prelude::*;

/// What the faulty robot returns at its faulty sample.
#[derive(Debug, Clone, Copy)]
enum Fault {
    /// A translation entry NaN.
    Nan,
    /// The true pose moved by 10 m and turned by 2 rad.
    Outlier,
}

/// A simulated arm whose observation number `at` (from 0) is faulty.
struct Faulty {
    inner: SimulatedRobot,
    at: usize,
    fault: Fault,
    seen: usize,
}

impl Robot for Faulty {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn limits(&self) -> Vec<(f64, f64)> {
        self.inner.limits()
    }
    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        let pose = self.inner.move_and_observe(q)?;
        let i = self.seen;
        self.seen += 1;
        if i != self.at {
            return Ok(pose);
        }
        Ok(match self.fault {
            Fault::Nan => {
                Se3::from_parts_unchecked(*pose.rotation(), Vector3::new(f64::NAN, 0.0, 0.0))
            }
            Fault::Outlier => {
                Se3::from_translation(Vector3::new(10.0, 0.0, 0.0))
                    * Se3::from_rotation_x(2.0)
                    * pose
            }
        })
    }
    fn movements(&self) -> usize {
        self.inner.movements()
    }
}

fn arm() -> SimulatedRobot {
    SimulatedRobot::new(presets::paper_arm(4).unwrap())
}

/// A coarse model of the 4-joint paper arm (3 nodes per joint, blocks 2 + 2).
fn model() -> Decomposed<PsomModel> {
    let options = LearnOptions::new(Blocks::from_sizes(&[2, 2]).unwrap());
    learn(
        &mut arm(),
        &[PsomSpec::equidistant(3)],
        &options,
        &mut seeded_rng(7),
    )
    .unwrap()
}

/// Every weight of every block, as bits.
fn weights(model: &Decomposed<PsomModel>) -> Vec<u64> {
    model
        .models()
        .iter()
        .flat_map(|m| m.psom.weights().iter().map(|w| w.to_bits()))
        .collect()
}

const SAMPLES: usize = 24;

fn stream(seed: u64) -> Vec<Vec<f64>> {
    uniform_configs(&arm().limits(), SAMPLES, &mut seeded_rng(seed)).unwrap()
}

fn threshold() -> OnlineOptions {
    // Far above the coarse model's error (< 0.1 m, < 0.3 rad here), far below the outliers.
    OnlineOptions::new().with_outlier_threshold(1.0, 1.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn a_skipped_fault_leaves_the_model_as_without_that_sample(
        at in 0..SAMPLES, nan in any::<bool>(), seed in 0u64..1000,
    ) {
        let fault = if nan { Fault::Nan } else { Fault::Outlier };
        let configs = stream(seed);
        let mut faulty_model = model();
        let mut robot = Faulty { inner: arm(), at, fault, seen: 0 };
        let report = adapt_on(&mut faulty_model, &mut robot, &configs, &threshold(), |_| Ok(()))
            .unwrap();
        prop_assert_eq!(&report.skipped, &vec![at]);
        prop_assert_eq!(report.samples, SAMPLES);
        prop_assert_eq!(report.position_errors.len(), SAMPLES - 1);

        let mut without: Vec<Vec<f64>> = configs.clone();
        without.remove(at);
        let mut clean_model = model();
        let clean = adapt_on(&mut clean_model, &mut arm(), &without, &threshold(), |_| Ok(()))
            .unwrap();
        prop_assert!(clean.skipped.is_empty());
        prop_assert!(weights(&faulty_model) == weights(&clean_model));
        prop_assert!(weights(&faulty_model) != weights(&model()));
    }

    #[test]
    fn a_rejected_nan_names_the_sample_and_keeps_the_model_before_it(
        at in 0..SAMPLES, seed in 0u64..1000,
    ) {
        let configs = stream(seed);
        let mut faulty_model = model();
        let mut robot = Faulty { inner: arm(), at, fault: Fault::Nan, seen: 0 };
        let e = adapt_on(&mut faulty_model, &mut robot, &configs, &OnlineOptions::new(), |_| Ok(()))
            .unwrap_err();
        let text = e.to_string();
        let expected = format!("sample {at}: observed pose: translation entry 0 is not finite (NaN)");
        prop_assert_eq!(&text, &expected);

        let mut before = model();
        adapt_on(&mut before, &mut arm(), &configs[..at], &OnlineOptions::new(), |_| Ok(()))
            .unwrap();
        prop_assert!(weights(&faulty_model) == weights(&before));
    }
}

#[test]
fn an_outlier_without_threshold_is_learned_and_thresholds_are_validated() {
    // Without a threshold a finite outlier is data: the run succeeds (the caller chose so).
    let configs = stream(1);
    let mut m = model();
    let mut robot = Faulty {
        inner: arm(),
        at: 3,
        fault: Fault::Outlier,
        seen: 0,
    };
    let report = adapt_on(&mut m, &mut robot, &configs, &OnlineOptions::new(), |_| {
        Ok(())
    })
    .unwrap();
    assert!(report.skipped.is_empty());
    assert!(
        report.position_errors[3] > 9.0,
        "{}",
        report.position_errors[3]
    );
    for bad in [
        (0.0, 1.0),
        (1.0, f64::NAN),
        (-1.0, 1.0),
        (f64::INFINITY, 1.0),
    ] {
        let e = adapt_on(
            &mut model(),
            &mut arm(),
            &configs,
            &OnlineOptions::new().with_outlier_threshold(bad.0, bad.1),
            |_| Ok(()),
        )
        .unwrap_err();
        assert!(e.to_string().contains("outlier threshold"), "{e}");
    }
}

#[test]
fn an_absurd_sample_count_is_refused_before_moving() {
    let mut m = model();
    let mut robot = arm();
    let e = kinedec_core::adapt(
        &mut m,
        &mut robot,
        usize::MAX,
        &OnlineOptions::new(),
        &mut seeded_rng(2),
        |_| Ok(()),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("1.8e19 random joint vectors needs"),
        "{e}"
    );
    assert_eq!(robot.movements(), 0);
    assert!(weights(&m) == weights(&model()));
    // 100 vectors of 4 joints take 5600 bytes: refused under a 1000-byte budget, not under 1 MB.
    for (bytes, ok) in [(1000, false), (1 << 20, true)] {
        let options = OnlineOptions::new().max_memory(kinedec_core::MemoryBudget::new(bytes));
        let r = kinedec_core::adapt(
            &mut m,
            &mut robot,
            100,
            &options,
            &mut seeded_rng(2),
            |_| Ok(()),
        );
        assert_eq!(r.is_ok(), ok, "{bytes}: {r:?}");
    }
    assert_eq!(robot.movements(), 100);
}
