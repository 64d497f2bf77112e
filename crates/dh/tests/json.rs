//! The JSON robot format: round trips, the committed preset files, and validation errors
//! that name the offending field.

use kinedec_dh::{DhError, DhRobot, presets};

/// A valid description to mutate: `{JOINTS}` is replaced by the joints array.
const TEMPLATE: &str = r#"{
  "name": "example",
  "convention": "standard",
  "joints": JOINTS,
  "base": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],
  "tool": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]
}"#;

const GOOD_JOINTS: &str = r#"[
    {"type": "revolute",  "a": 0.2, "alpha": 1.5707963267948966, "d": 0.0, "offset": 0.0,
     "limits": [-0.7853981633974483, 0.7853981633974483]},
    {"type": "prismatic", "a": 0.0, "alpha": 0.0, "theta": 0.0, "offset": 0.0, "limits": [0.0, 0.5]}
  ]"#;

fn with_joints(joints: &str) -> String {
    TEMPLATE.replace("JOINTS", joints)
}

/// Loading `text` fails with exactly `expected`.
fn check_error(text: &str, expected: &str) {
    match DhRobot::from_json_str(text) {
        Ok(r) => panic!("accepted an invalid robot: {r:?}\n{text}"),
        Err(e) => assert_eq!(e.to_string(), expected, "for input\n{text}"),
    }
}

#[test]
fn the_spec_example_loads() {
    let robot = DhRobot::from_json_str(&with_joints(GOOD_JOINTS)).unwrap();
    assert_eq!(robot.name(), "example");
    assert_eq!(robot.dof(), 2);
    assert_eq!(robot.limits()[1], (0.0, 0.5));
    assert!(!robot.joints()[1].is_revolute());
}

#[test]
fn optional_fields_take_their_defaults() {
    let robot = DhRobot::from_json_str(
        r#"{"convention": "modified", "joints": [{"type": "revolute"}, {"type": "prismatic", "a": 1}]}"#,
    )
    .unwrap();
    assert_eq!(robot.name(), "");
    assert_eq!(robot.limits()[0], (f64::NEG_INFINITY, f64::INFINITY));
    assert_eq!(robot.joints()[1].a, 1.0);
    assert_eq!(*robot.base(), kinedec_lie::Se3::identity());
}

#[test]
fn round_trip_preserves_every_robot_exactly() {
    let mut robots = vec![
        presets::paper_arm(8).unwrap(),
        presets::paper_gmm_arm(3).unwrap(),
        presets::planar(&[0.3, 0.1]).unwrap(),
    ];
    robots.extend(presets::NAMES.iter().map(|n| presets::by_name(n).unwrap()));
    let deformed = presets::stanford()
        .with_tool(
            &(kinedec_lie::Se3::from_rotation_x(0.3) * kinedec_lie::Se3::from_rotation_z(1.1)),
        )
        .unwrap()
        .with_base(&kinedec_lie::Se3::from_rotation_z(-0.7))
        .unwrap()
        .with_uniform_encoder_offset(0.1)
        .unwrap();
    robots.push(deformed);
    for robot in robots {
        let text = robot.to_json_string();
        let back = DhRobot::from_json_str(&text).unwrap();
        assert_eq!(back, robot, "round trip changed {}", robot.name());
        // serde impls agree with the explicit functions.
        let via_serde: DhRobot =
            serde_json::from_str(&serde_json::to_string(&robot).unwrap()).unwrap();
        assert_eq!(via_serde, robot);
    }
}

#[test]
fn committed_preset_files_equal_the_presets() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_str().unwrap().to_owned();
        let from_file = DhRobot::from_json_file(&path).unwrap();
        assert_eq!(
            from_file,
            presets::by_name(&name).unwrap(),
            "{name}.json is stale"
        );
        seen += 1;
    }
    assert!(seen >= presets::NAMES.len(), "only {seen} preset files");
}

#[test]
fn invalid_values_name_the_field() {
    let cases: &[(&str, &str)] = &[
        (
            r#"[{"type": "revolute", "a": 0.2}, {"type": "revolute", "limits": [1.0, 0.5]}]"#,
            "joints[1].limits: lower 1.0 > upper 0.5",
        ),
        (
            r#"[{"type": "revolute", "a": null}]"#,
            "joints[0].a: invalid type: null, expected a finite number (NaN and infinity are not allowed; serde_json writes them as null)",
        ),
        (
            r#"[{"type": "revolute", "alpha": "90deg"}]"#,
            "joints[0].alpha: invalid type: string \"90deg\", expected a finite number (NaN and infinity are not allowed; serde_json writes them as null)",
        ),
        (
            r#"[{"type": "revolute", "limits": [0.0, null]}]"#,
            "joints[0].limits[1]: invalid type: null, expected a finite number (NaN and infinity are not allowed; serde_json writes them as null)",
        ),
        (
            r#"[{"type": "revolute", "limits": [0.0]}]"#,
            "joints[0].limits: invalid length 1, expected an array of length 2",
        ),
        (
            r#"[{"type": "spherical"}]"#,
            "joints[0].type: unknown variant `spherical`, expected `revolute` or `prismatic`",
        ),
        (r#"[{"a": 0.1}]"#, "joints[0]: missing field `type`"),
        (
            r#"[{"type": "revolute", "alhpa": 0.1}]"#,
            "joints[0].alhpa: unknown field `alhpa`, expected one of `type`, `a`, `alpha`, `d`, `theta`, `offset`, `limits`",
        ),
        (
            r#"[{"type": "revolute", "theta": 0.1}]"#,
            "joints[0]: a revolute joint has no \"theta\": its θ is the joint variable; use \"offset\" for a constant added to it",
        ),
        (
            r#"[{"type": "prismatic", "d": 0.1}]"#,
            "joints[0]: a prismatic joint has no \"d\": its d is the joint variable; use \"offset\" for a constant added to it",
        ),
        (
            "[]",
            "joints: the chain is empty; a robot needs at least one joint",
        ),
        ("{}", "joints: invalid type: map, expected a sequence"),
        (
            "[1]",
            "joints[0]: invalid type: integer `1`, expected a joint object",
        ),
        // A derived struct would read this positionally; a joint must be an object.
        (
            r#"[["revolute", 0.1]]"#,
            "joints[0]: invalid type: sequence, expected a joint object",
        ),
        // `null` is not "absent" (it is how serde_json writes NaN).
        (
            r#"[{"type": "revolute", "d": null}]"#,
            "joints[0].d: invalid type: null, expected a finite number (NaN and infinity are not allowed; serde_json writes them as null)",
        ),
        (
            r#"[{"type": "revolute", "limits": null}]"#,
            "joints[0].limits: invalid type: null, expected an array of length 2",
        ),
        // Finite but too large to compute with: FK and error statistics would overflow.
        (
            r#"[{"type": "revolute", "a": 1e200}]"#,
            "joints[0].a: 1e200 is too large: parameters and limits must lie within ±1e9 (metres or radians), so that poses and their errors stay finite",
        ),
        (
            r#"[{"type": "prismatic", "limits": [0, 1e10]}]"#,
            "joints[0].limits[1]: 1e10 is too large: parameters and limits must lie within ±1e9 (metres or radians), so that poses and their errors stay finite",
        ),
        // A duplicate key is an error, not "the last one wins".
        (
            r#"[{"type": "revolute", "a": 0.1, "a": 0.2}]"#,
            "joints[0]: duplicate field `a`",
        ),
    ];
    for (joints, expected) in cases {
        check_error(&with_joints(joints), expected);
    }
}

#[test]
fn bad_top_level_fields_and_matrices_name_the_field() {
    let good = with_joints(GOOD_JOINTS);
    let cases: Vec<(String, &str)> = vec![
        (
            good.replace("\"standard\"", "\"craig\""),
            "convention: unknown variant `craig`, expected `standard` or `modified`",
        ),
        (
            good.replace("\"convention\": \"standard\",", ""),
            "(top level): missing field `convention`",
        ),
        (
            good.replace("\"name\": \"example\"", "\"nmae\": \"example\""),
            "nmae: unknown field `nmae`, expected one of `name`, `convention`, `joints`, `base`, `tool`",
        ),
        (
            good.replace("\"name\": \"example\"", "\"name\": 3"),
            "name: invalid type: integer `3`, expected a string",
        ),
        (
            good.replace(
                "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],",
                "[[1,0,0,0],[0,1,0,0],[0,0,1,0]],",
            ),
            "base: invalid length 3, expected an array of length 4",
        ),
        (
            good.replace(
                "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],",
                "[[1,0,0,0],[0,1,0],[0,0,1,0],[0,0,0,1]],",
            ),
            "base[1]: invalid length 3, expected an array of length 4",
        ),
        (
            good.replace(
                "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],",
                "[[1,0,0,0],[0,1,0,null],[0,0,1,0],[0,0,0,1]],",
            ),
            "base[1][3]: invalid type: null, expected a finite number (NaN and infinity are not allowed; serde_json writes them as null)",
        ),
        (
            good.replace("[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n", "5\n"),
            "tool: invalid type: integer `5`, expected an array of length 4",
        ),
        (
            "[1, 2]".to_owned(),
            "(top level): invalid type: sequence, expected a robot object",
        ),
    ];
    for (text, expected) in &cases {
        check_error(text, expected);
    }
    // A scaled (non-rigid) base names the field and says why.
    let e = DhRobot::from_json_str(&good.replace(
        "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],",
        "[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],",
    ))
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("base: not a rigid transform: not a rotation"),
        "{e}"
    );
    let e = DhRobot::from_json_str(&good.replace(
        "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n",
        "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]\n",
    ))
    .unwrap_err();
    assert!(
        e.to_string().starts_with("tool: not a rigid transform"),
        "{e}"
    );
}

#[test]
fn malformed_json_gives_line_and_column() {
    let e = DhRobot::from_json_str("{\n  \"convention\": \"standard\",\n  \"joints\": [,]\n}")
        .unwrap_err();
    match e {
        DhError::Json { line, column, .. } => assert_eq!((line, column), (3, 14)),
        other => panic!("unexpected {other:?}"),
    }
    assert!(
        DhRobot::from_json_str("")
            .unwrap_err()
            .to_string()
            .starts_with("invalid JSON at line 1")
    );
    let huge = with_joints(r#"[{"type": "revolute", "a": 1e999}]"#);
    assert!(matches!(
        DhRobot::from_json_str(&huge),
        Err(DhError::Json { .. })
    ));
}

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let e = DhRobot::from_json_file("/nonexistent/robot.json").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("cannot read /nonexistent/robot.json: "),
        "{e}"
    );
}

/// A user's own config with robots inside it.
#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Cell {
    name: String,
    robot: DhRobot,
    spare: Option<DhRobot>,
}

#[test]
fn a_robot_embedded_in_a_users_config_round_trips_in_the_file_format() {
    let robot = presets::stanford()
        .with_tool(&kinedec_lie::Se3::from_rotation_x(0.3))
        .unwrap()
        .with_uniform_encoder_offset(0.1)
        .unwrap();
    let cell = Cell {
        name: "cell-3".to_owned(),
        robot: robot.clone(),
        spare: Some(presets::ur5()),
    };
    let text = serde_json::to_string_pretty(&cell).unwrap();
    let back: Cell = serde_json::from_str(&text).unwrap();
    assert_eq!(back, cell);
    // The embedded form is exactly a robot file: it loads with the file reader, and equals
    // the robot's own JSON value.
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["robot"], robot.to_json_value());
    assert_eq!(
        DhRobot::from_json_str(&value["robot"].to_string()).unwrap(),
        robot
    );
    // And a robot file embeds as it is.
    let file = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/puma560.json"),
    )
    .unwrap();
    let text = format!(r#"{{"name": "c", "robot": {file}, "spare": null}}"#);
    let cell: Cell = serde_json::from_str(&text).unwrap();
    assert_eq!(cell.robot, presets::by_name("puma560").unwrap());
}

#[test]
fn a_bad_embedded_robot_reports_the_full_field_path() {
    let cases: &[(&str, &str, &str)] = &[
        (
            r#"[{"type": "revolute"}, {"type": "revolute", "limits": [1.0, 0.5]}]"#,
            "robot.joints[1].limits",
            "lower 1.0 > upper 0.5",
        ),
        (
            r#"[{"type": "revolute", "alhpa": 0.1}]"#,
            "robot.joints[0].alhpa",
            "unknown field `alhpa`",
        ),
        (
            r#"[{"type": "prismatic", "d": 0.1}]"#,
            "robot.joints[0]",
            "a prismatic joint has no \"d\"",
        ),
        ("[]", "robot.joints", "the chain is empty"),
    ];
    for (joints, path, message) in cases {
        let text = format!(
            r#"{{"name": "c", "robot": {}, "spare": null}}"#,
            with_joints(joints)
        );
        let mut de = serde_json::Deserializer::from_str(&text);
        let e = serde_path_to_error::deserialize::<_, Cell>(&mut de).unwrap_err();
        assert_eq!(e.path().to_string(), *path, "{joints}");
        assert!(e.inner().to_string().starts_with(message), "{joints}: {e}");
        // Plain serde_json rejects it too, with the same message.
        let plain = serde_json::from_str::<Cell>(&text).unwrap_err();
        assert!(plain.to_string().starts_with(message), "{plain}");
    }
    let text = format!(
        r#"{{"name": "c", "robot": {}, "spare": {}}}"#,
        with_joints(GOOD_JOINTS),
        with_joints(GOOD_JOINTS).replace("[0,1,0,0]", "[0,1,0,null]")
    );
    let mut de = serde_json::Deserializer::from_str(&text);
    let e = serde_path_to_error::deserialize::<_, Cell>(&mut de).unwrap_err();
    assert_eq!(e.path().to_string(), "spare.base[1][3]");
}

#[test]
fn a_joint_alone_has_the_same_serde_form() {
    let j = kinedec_dh::Joint::prismatic(0.1, 0.2, 0.3)
        .with_offset(0.05)
        .with_limits(0.0, 0.4);
    let text = serde_json::to_string(&j).unwrap();
    assert_eq!(
        text,
        r#"{"type":"prismatic","a":0.1,"alpha":0.2,"theta":0.3,"offset":0.05,"limits":[0.0,0.4]}"#
    );
    assert_eq!(serde_json::from_str::<kinedec_dh::Joint>(&text).unwrap(), j);
    let e = serde_json::from_str::<kinedec_dh::Joint>(r#"{"type": "revolute", "limits": [2, 1]}"#)
        .unwrap_err();
    assert!(e.to_string().starts_with("lower 2.0 > upper 1.0"), "{e}");
}
