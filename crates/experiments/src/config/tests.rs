//! Tests of the plan schema: the shipped plans, field paths in errors, each study's validation.

use super::*;
use crate::grid::Grid;

fn quick() -> Plan {
    Plan::quick(1).expect("the quick plan is valid")
}

fn full() -> Plan {
    Plan::full(1).expect("the full plan is valid")
}

#[test]
fn shipped_plans_are_valid_and_in_canonical_form() {
    for which in [Builtin::Full, Builtin::Quick] {
        let (name, text) = which.source();
        let plan = Plan::builtin(which).expect(name);
        assert_eq!(
            plan.to_json().trim_end(),
            text.trim_end(),
            "{name} is not canonical"
        );
        assert_eq!(plan.seed, 2026, "{name}");
        let back = Plan::from_json(&plan.to_json(), name).expect("round trip");
        assert_eq!(back, plan);
    }
}

#[test]
fn e1_full_has_the_papers_grids() {
    let plan = full();
    let ExperimentKind::GridStudy(e1) = &plan.experiments[0].kind else {
        panic!("E1 is a grid study")
    };
    let sizes: Vec<usize> = e1.single.iter().map(Grid::size).collect();
    for ns in [
        16, 576, 864, 1296, 2916, 8748, 11664, 20736, 36864, 65536, 200_000, 390_625,
    ] {
        assert!(sizes.contains(&ns), "paper's ns = {ns} missing");
    }
    let nd: Vec<usize> = e1
        .decomposed
        .iter()
        .map(|gs| gs.iter().map(Grid::size).sum())
        .collect();
    for n in [2, 32, 162, 512, 1250, 2 * 7usize.pow(4)] {
        assert!(nd.contains(&n), "decomposition with {n} samples missing");
    }
    // Table I's 13 rows travel with E1 as references.
    let table_i = plan.experiments[0]
        .references
        .iter()
        .filter(|r| r.source == "paper, Table I")
        .count();
    assert_eq!(table_i, 13);
    // The paper's other grid learners beside the PSOM, on grids the PSOM also has.
    let learners: Vec<VariantLearner> = e1.variants.iter().map(|v| v.learner).collect();
    assert_eq!(
        learners,
        [
            VariantLearner::Chebyshev,
            VariantLearner::Local { window: 4 }
        ]
    );
    for v in &e1.variants {
        assert!(v.single.iter().all(|g| e1.single.contains(g)));
        assert!(v.decomposed.iter().all(|g| e1.decomposed.contains(g)));
    }
}

#[test]
fn only_filters_and_rejects_unknown_ids() {
    let p = quick().only(&["e1".into(), "E3".into()]).expect("known");
    let ids: Vec<&str> = p.experiments.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["E1", "E3"]);
    let e = quick().only(&["E9".into()]).expect_err("unknown");
    assert!(e.to_string().contains("E9"), "{e}");
}

#[test]
fn studies_beyond_the_paper_have_their_settings() {
    let plan = full();
    let find = |id: &str| {
        plan.experiments
            .iter()
            .find(|e| e.id == id)
            .map(|e| e.kind.clone())
    };
    let Some(ExperimentKind::GridStudy(t3)) = find("T3") else {
        panic!("T3 is a grid study")
    };
    let ls = t3.least_squares.expect("T3 fits by least squares");
    assert_eq!(ls.per_node, [4, 16]);
    assert!(
        ls.single
            .iter()
            .all(|g| g.size() <= MAX_LEAST_SQUARES_NODES)
    );
    let Some(ExperimentKind::GridStudy(t4)) = find("T4") else {
        panic!("T4 is a grid study")
    };
    assert_eq!(t4.robot.dof(), 24);
    assert!(t4.single.is_empty(), "no single map over 24 joints");
    let splits: Vec<usize> = t4.exact.iter().map(Vec::len).collect();
    assert_eq!(splits, [6, 8, 12]);
    let exact: Vec<usize> = t4
        .exact
        .iter()
        .map(|gs| gs.iter().map(Grid::size).sum())
        .collect();
    assert_eq!(exact, [6 * 81, 8 * 27, 12 * 9]);
    let Some(ExperimentKind::Ik(t5)) = find("T5") else {
        panic!("T5 is an IK study")
    };
    assert_eq!((t5.robots.len(), t5.targets, t5.starts), (2, 1000, 16));
    assert!(
        t5.robots
            .iter()
            .all(|r| r.models.iter().any(|m| matches!(m, IkModel::Gmm { .. })))
    );
}

/// Applies `edit` to the experiment `id` of the quick plan and returns the validation error.
fn rejected(id: &str, edit: impl FnOnce(&mut ExperimentKind)) -> ConfigError {
    let mut e = quick()
        .experiments
        .into_iter()
        .find(|e| e.id == id)
        .expect("known id");
    e.check().expect("the preset is valid");
    edit(&mut e.kind);
    e.check().expect_err("the edit makes it invalid")
}

#[test]
fn each_study_names_the_bad_field_and_the_experiment() {
    // (experiment, edit, field path, a word of the reason)
    type Edit = Box<dyn FnOnce(&mut ExperimentKind)>;
    let cases: Vec<(&str, Edit, &str, &str)> = vec![
        (
            "E3",
            Box::new(|k| {
                if let ExperimentKind::Online(s) = k {
                    s.rates = vec![0.5];
                }
            }),
            "kind.online.rates",
            "1 rates for 2 blocks",
        ),
        (
            "E4",
            Box::new(|k| {
                if let ExperimentKind::Online(s) = k {
                    s.single_rates[1] = 1.5;
                }
            }),
            "kind.online.single_rates[1]",
            "1.5",
        ),
        (
            "T3",
            Box::new(|k| {
                if let ExperimentKind::GridStudy(s) = k
                    && let Some(ls) = &mut s.least_squares
                {
                    ls.per_node.push(0);
                }
            }),
            "kind.grid_study.least_squares.per_node",
            "positive",
        ),
        (
            "E1",
            Box::new(|k| {
                if let ExperimentKind::GridStudy(s) = k {
                    s.single[2] = "3^7".parse().expect("grid");
                }
            }),
            "kind.grid_study.single[2]",
            "7 joints",
        ),
        (
            "E1",
            Box::new(|k| {
                if let ExperimentKind::GridStudy(s) = k {
                    s.variants[1].learner = VariantLearner::Local { window: 3 };
                }
            }),
            "kind.grid_study.variants[1].learner.local.window",
            "even",
        ),
        (
            "E1",
            Box::new(|k| {
                if let ExperimentKind::GridStudy(s) = k {
                    s.variants[0].decomposed[0].pop();
                }
            }),
            "kind.grid_study.variants[0].decomposed[0]",
            "cover 4 joints",
        ),
        (
            "T5",
            Box::new(|k| {
                if let ExperimentKind::Ik(s) = k {
                    s.target_fraction = 1.5;
                }
            }),
            "kind.ik.target_fraction",
            "1.5",
        ),
        (
            "E5",
            Box::new(|k| {
                if let ExperimentKind::Gmm(s) = k {
                    s.components = [8, 2];
                }
            }),
            "kind.gmm.components",
            "[8, 2]",
        ),
    ];
    for (id, edit, field, word) in cases {
        let err = rejected(id, edit);
        assert_eq!(err.field, field, "{id}: {err}");
        assert!(err.reason.contains(id), "{id}: {err}");
        assert!(err.reason.contains(word), "{id}: {err}");
    }
}

#[test]
fn plan_errors_name_the_file_and_the_field_path() {
    let mut plan = quick();
    plan.experiments[2].kind = match plan.experiments[2].kind.clone() {
        ExperimentKind::Online(mut s) => {
            s.rates = vec![0.5, 0.5, 0.5];
            ExperimentKind::Online(s)
        }
        other => panic!("E3 is online, not {}", other.name()),
    };
    let e = Plan::from_json(&plan.to_json(), "my_plan.json").expect_err("3 rates");
    let msg = e.to_string();
    assert!(
        msg.starts_with("my_plan.json: experiments[2].kind.online.rates: experiment E3:"),
        "{msg}"
    );
    assert!(!msg.contains('\n'), "one line: {msg}");

    // A type error deep inside: serde's path.
    let text = quick()
        .to_json()
        .replacen("\"eval_every\": 50", "\"eval_every\": \"fifty\"", 1);
    let msg = Plan::from_json(&text, "my_plan.json")
        .expect_err("a string")
        .to_string();
    assert!(
        msg.starts_with("my_plan.json: experiments[2].kind.online.eval_every: invalid type"),
        "{msg}"
    );
    // A typo in a field name is an error, not silently ignored.
    let text = quick()
        .to_json()
        .replacen("\"test_points\"", "\"test_point\"", 1);
    let msg = Plan::from_json(&text, "p.json")
        .expect_err("unknown field")
        .to_string();
    assert!(msg.contains("experiments[0].kind.grid_study"), "{msg}");
    assert!(msg.contains("test_point"), "{msg}");
    // Duplicate ids would overwrite each other's result files.
    let mut plan = quick();
    plan.experiments[1].id = "E1".into();
    let msg = Plan::from_json(&plan.to_json(), "p.json")
        .expect_err("duplicate")
        .to_string();
    assert!(msg.contains("experiments[1].id"), "{msg}");
}

#[test]
fn experiment_ids_name_result_files() {
    assert!(is_experiment_id("E1") && is_experiment_id("T12"));
    for bad in ["E", "e1", "summary", "E1a", ""] {
        assert!(!is_experiment_id(bad), "{bad}");
    }
}

#[test]
fn an_experiment_built_in_code_names_itself_and_the_field_once() {
    let mut e = quick().experiments.remove(2);
    if let ExperimentKind::Online(s) = &mut e.kind {
        s.rates = vec![0.5];
    }
    let msg = e.validate().expect_err("1 rate for 2 blocks").to_string();
    assert_eq!(
        msg,
        "kind.online.rates: experiment E3: 1 rates for 2 blocks"
    );
}

#[test]
fn the_arms_study_names_the_bad_field() {
    // (edit, field path inside the study, a word of the reason)
    type Edit = Box<dyn FnOnce(&mut ArmsStudy)>;
    let cases: Vec<(Edit, &str, &str)> = vec![
        (Box::new(|s| s.arms.clear()), "arms", "at least one arm"),
        (
            Box::new(|s| s.arms[1].name = s.arms[0].name.clone()),
            "arms[1].name",
            "also the name of arms[0]",
        ),
        (
            Box::new(|s| s.arms[0].name = "UR5e, new".into()),
            "arms[0].name",
            "comma",
        ),
        (
            Box::new(|s| s.arms[0].urdf = " ".into()),
            "arms[0].urdf",
            "URDF",
        ),
        (Box::new(|s| s.range_deg = 180.0), "range_deg", "180"),
        (
            Box::new(|s| s.prismatic_fraction = 0.0),
            "prismatic_fraction",
            "(0, 1]",
        ),
        (Box::new(|s| s.test_points = 0), "test_points", "positive"),
        (Box::new(|s| s.blocks = vec![1, 0]), "blocks", "≥ 1"),
        (Box::new(|s| s.blocks = vec![1, 2, 2]), "blocks[2]", "twice"),
        (
            Box::new(|s| s.bases[0].nodes = vec![3, 2]),
            "bases[0].nodes",
            "increase",
        ),
        (
            Box::new(|s| s.bases[1].nodes = vec![3, 4]),
            "bases[1].nodes",
            "odd node counts, not 4",
        ),
        (
            Box::new(|s| s.bases[1].basis = s.bases[0].basis),
            "bases[1].basis",
            "also bases[0]",
        ),
        (
            Box::new(|s| s.targets_mm = vec![1.0, -0.1]),
            "targets_mm",
            "positive",
        ),
        (
            Box::new(|s| s.max_samples = MAX_ARM_SAMPLES + 1),
            "max_samples",
            "4000001",
        ),
    ];
    for (edit, field, word) in cases {
        let err = rejected("T6", |k| {
            if let ExperimentKind::Arms(s) = k {
                edit(s);
            }
        });
        assert_eq!(err.field, format!("kind.arms.{field}"), "{err}");
        assert!(err.reason.contains("T6"), "{err}");
        assert!(err.reason.contains(word), "{field}: {err}");
    }
    let full = full();
    let Some(ExperimentKind::Arms(s)) = full
        .experiments
        .iter()
        .find(|e| e.id == "T6")
        .map(|e| &e.kind)
    else {
        panic!("the full plan has the published arms as T6");
    };
    assert_eq!(s.arms.len(), 5);
    assert_eq!((s.range_deg, s.blocks.as_slice()), (60.0, &[1, 2, 3][..]));
    assert_eq!(s.targets_mm, [1.0, 0.1]);
}

#[test]
fn the_non_rigid_study_names_the_bad_field() {
    type Edit = Box<dyn FnOnce(&mut NonRigidStudy)>;
    let cases: Vec<(Edit, &str, &str)> = vec![
        (Box::new(|s| s.arms.clear()), "arms", "at least one arm"),
        (
            Box::new(|s| s.arms[0].stiffness = vec![0.0]),
            "arms[0].stiffness",
            "> 0",
        ),
        (
            Box::new(|s| s.arms[0].masses_kg = vec![-1.0]),
            "arms[0].masses_kg",
            "≥ 0",
        ),
        (
            Box::new(|s| s.arms[0].couplings.clear()),
            "arms[0].couplings",
            "coupled variant",
        ),
        (
            Box::new(|s| s.noise[0].position_mm = f64::NAN),
            "noise[0].position_mm",
            "NaN",
        ),
        (
            Box::new(|s| s.methods[0].nodes = vec![3, 4]),
            "methods[0].nodes",
            "odd",
        ),
        (
            Box::new(|s| s.calibration_poses = vec![100, 20]),
            "calibration_poses",
            "increasing",
        ),
        (
            Box::new(|s| s.max_samples = MAX_NONRIGID_SAMPLES + 1),
            "max_samples",
            "1000001",
        ),
    ];
    for (edit, field, word) in cases {
        let err = rejected("T7", |k| {
            if let ExperimentKind::NonRigid(s) = k {
                edit(s);
            }
        });
        assert_eq!(err.field, format!("kind.non_rigid.{field}"), "{err}");
        assert!(err.reason.contains(word), "{field}: {err}");
    }
}
