//! The learning request and the registry: `FIELDS` is the request's field list, a request
//! round-trips through JSON, validation speaks the caller's spelling, and the registry finds
//! learners by name and kind and refuses what it does not know.

use kinedec_learners::{
    AnyModel, AnySpec, FourierJoint, FourierSpec, LearnRequest, LocalPsomSpec, PsomSpec,
    Registration, RobotFacts, Spelling, by_kind, register, registered,
};

fn full_request() -> LearnRequest {
    let mut r = LearnRequest::default();
    r.learner = "psom".into();
    r.nodes = Some(vec![3]);
    r.blocks = Some(vec![2, 1]);
    r.chains = Some(2);
    r.reference = Some(vec![0.1, 0.2, 0.3]);
    r.prefix = Some(vec![0.0; 3]);
    r.ranges = Some(vec![(-1.0, 1.0); 3]);
    r.per_sample_prefix = true;
    r.alternative = true;
    r.gmm_samples = Some(10);
    r.samples = Some(30);
    r.window = Some(2);
    r.reference_observations = Some(3);
    r.refine = Some(2);
    r.refine_weight = Some(0.5);
    r.noise = Some((0.001, 0.002));
    r.seed = 9;
    r.max_memory = Some(1 << 30);
    r
}

#[test]
fn fields_are_the_serialised_keys_and_a_request_round_trips() {
    let r = full_request();
    let json = r.to_json().unwrap();
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    let keys: Vec<&str> = value
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let mut fields = LearnRequest::FIELDS.to_vec();
    fields.sort_unstable();
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, fields);
    assert_eq!(LearnRequest::from_json(&json).unwrap(), r);
    // Every field may be left out (the defaults of `kinedec learn`); unknown ones are refused.
    assert_eq!(
        LearnRequest::from_json("{}").unwrap(),
        LearnRequest::default()
    );
    let e = LearnRequest::from_json(r#"{"nodez": 3}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `nodez`"), "{e}");
    let mut nan = LearnRequest::default();
    nan.reference = Some(vec![f64::NAN]);
    assert!(
        nan.to_json().is_err(),
        "a non-finite number is not written as null"
    );
}

#[test]
fn validation_speaks_the_callers_spelling() {
    let robot = RobotFacts::joints(&[true, true, true]);
    let mut r = LearnRequest::default();
    r.gmm_samples = Some(10);
    for (spelling, text) in [
        (
            Spelling::Cli,
            "--gmm-samples is for gmm learners; use --samples with psom",
        ),
        (
            Spelling::Python,
            "gmm_samples is for gmm learners; use samples with psom",
        ),
    ] {
        assert_eq!(r.validate(&robot, spelling).unwrap_err().to_string(), text);
    }
    let mut r = LearnRequest::default();
    r.reference = Some(vec![0.0, 2e9, 0.0]);
    let e = r.validate(&robot, Spelling::Cli).unwrap_err().to_string();
    assert_eq!(
        e,
        "--reference: 2e9 is not a joint value (finite, within ±1e9 rad or m)"
    );
    r.reference = Some(vec![0.0; 2]);
    let e = r
        .validate(&robot, Spelling::Python)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "reference: 2 entries for a robot with 3 joints");
    let mut r = LearnRequest::default();
    r.learner = "psom:3".into();
    let e = r.validate(&robot, Spelling::Cli).unwrap_err().to_string();
    assert!(
        e.starts_with("--learner: only gmm takes a component count"),
        "{e}"
    );
    r.learner = "svm".into();
    let e = r.validate(&robot, Spelling::Cli).unwrap_err().to_string();
    assert!(
        e.starts_with("--learner: unknown \"svm\" (use psom, "),
        "{e}"
    );
}

#[test]
fn a_request_becomes_one_spec_per_block_of_the_chosen_learner() {
    let robot = RobotFacts::joints(&[true, true, false]);
    let mut r = LearnRequest::default();
    r.learner = "local-psom".into();
    r.nodes = Some(vec![6]);
    r.window = Some(2);
    r.blocks = Some(vec![1, 2]);
    let run = r.validate(&robot, Spelling::Cli).unwrap();
    assert_eq!(run.blocks.sizes(), &[1, 2]);
    let expected = LocalPsomSpec::new(
        PsomSpec::per_joint(vec![6, 6], vec![kinedec_learners::AxisKind::Equidistant]),
        2,
    )
    .unwrap();
    assert_eq!(run.specs[1], AnySpec::from(expected));
    assert_eq!(run.specs[1].kind(), "local-psom");
    // psom-trig gives the prismatic third joint 2 linear nodes.
    r.learner = "psom-trig".into();
    r.window = None;
    r.nodes = None;
    let run = r.validate(&robot, Spelling::Cli).unwrap();
    assert_eq!(
        run.specs[1].downcast_ref::<PsomSpec>().unwrap().nodes,
        vec![3, 2]
    );
    assert!(run.registration.linear);
}

#[test]
fn fourier_is_a_registered_learner_and_free_fit_fields_are_refused_on_planned_learning() {
    let robot = RobotFacts::joints(&[true, false]);
    let mut r = LearnRequest::default();
    r.learner = "fourier".into();
    r.order = Some(2);
    let run = r.validate(&robot, Spelling::Cli).unwrap();
    assert_eq!((run.specs.len(), run.specs[0].kind()), (2, "fourier"));
    let spec = run.specs[1].downcast_ref::<FourierSpec>().unwrap();
    assert_eq!((spec.order, spec.degree), (2, 2));
    assert_eq!(spec.joints, vec![FourierJoint::Prismatic]);
    assert!(run.registration.linear);
    assert_eq!(by_kind("fourier").unwrap().names, ["fourier", "hybrid"]);
    // hybrid starts from a calibration: a fit of free observations only.
    r.learner = "hybrid".into();
    let e = r.validate(&robot, Spelling::Cli).unwrap_err().to_string();
    assert!(e.contains("hybrid fits free observations"), "{e}");
    // The free-fit fields are refused on planned learning, named as the caller spells them.
    r.learner = "psom".into();
    r.order = None;
    r.holdout = Some(0.2);
    let e = r
        .validate(&robot, Spelling::Python)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("holdout is for fitting free observations"),
        "{e}"
    );
    assert_eq!(r.first_free_field(), Some("holdout"));
}

#[test]
fn the_registry_knows_its_kinds_and_refuses_a_taken_name() {
    let kinds: Vec<&str> = registered().iter().map(|r| r.kind).collect();
    assert_eq!(&kinds[..4], ["psom", "gmm", "local-psom", "gauged"]);
    assert!(
        by_kind("gauged").unwrap().specs.is_none(),
        "gauged is read, never fitted"
    );
    let e = serde_json::from_str::<AnyModel>(r#"{"kind": "svm"}"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown variant `svm`, expected one of `psom`, `gmm`"),
        "{e}"
    );
    let e = serde_json::from_str::<AnySpec>(r#"{"kind": "gauged"}"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("is a kind of model, not a learner to fit"),
        "{e}"
    );
    // A registration may not take another kind's name.
    let mut thief = Registration::model::<kinedec_learners::PsomModel>();
    thief.kind = "thief";
    thief.names = &["psom-trig"];
    let e = register(thief).unwrap_err().to_string();
    assert!(e.contains("\"psom\" has"), "{e}");
    assert!(by_kind("thief").is_none());
}
