//! Every kind of bad URDF file gives a [`ChainError`] naming the joint or link (and, where
//! it has one, the line) — never a panic — and the defaults of URDF hold.

use kinedec_chain::{ChainError, JointType, SerialChain};

/// A valid three-joint robot; each test breaks one thing in it. Lines:
/// 1 robot, 2–6 links, 7–12 `shoulder`, 13–18 `elbow`, 19–22 `flange`, 23 `</robot>`.
const GOOD: &str = r#"<robot name="arm">
  <link name="base"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="tool0"/>
  <link name="finger"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/> <child link="upper"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/> <child link="fore"/>
    <origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="fore"/> <child link="tool0"/>
    <origin xyz="0.3 0 0"/>
  </joint>
</robot>"#;

fn load(text: &str) -> Result<SerialChain, ChainError> {
    SerialChain::from_urdf_str(text, Some("base"), Some("tool0"))
}

/// `GOOD` with `from` replaced by `to` (which must occur).
fn broken(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    GOOD.replacen(from, to, 1)
}

/// Loading fails with an error whose message contains every one of `words`.
fn check(text: &str, words: &[&str]) -> ChainError {
    let err = load(text).expect_err("the file is bad");
    let msg = err.to_string();
    for w in words {
        assert!(msg.contains(w), "`{msg}` does not mention `{w}`");
    }
    assert!(!msg.contains('\n'), "one line: {msg}");
    err
}

#[test]
fn the_good_file_loads_with_urdf_defaults() {
    let chain = load(GOOD).expect("valid");
    assert_eq!(chain.dof(), 2);
    assert_eq!(chain.name(), "arm");
    assert_eq!(chain.limits(), vec![(-1.0, 1.0), (-2.0, 2.0)]);
    // Missing axis = 1 0 0, missing origin = identity.
    let text = broken(
        r#"<origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>"#,
        "",
    );
    let chain = load(&text).expect("valid");
    assert_eq!(chain.joints()[1].axis, kinedec_lie::Vector3::x());
    assert_eq!(chain.joints()[1].origin, kinedec_lie::Se3::identity());
    // Defaults: the root is the base; `finger` has no joint, so it is a second root.
    let err = SerialChain::from_urdf_str(GOOD, None, None).expect_err("two roots");
    assert_eq!(
        err,
        ChainError::SeveralRoots {
            roots: "base, finger".into()
        }
    );
    let text = broken(
        r#"  <link name="finger"/>
"#,
        "",
    );
    let chain = SerialChain::from_urdf_str(&text, None, None).expect("one root, one leaf");
    assert_eq!(chain.description().tip_link, "tool0");
}

#[test]
fn malformed_xml_names_its_line() {
    let err = check(
        &broken("<child link=\"fore\"/>", "<child link=\"fore\">"),
        &["line"],
    );
    assert!(
        matches!(err, ChainError::Xml { line: 16..=19, .. }),
        "{err}"
    );
    let err = check(&GOOD.replace("</robot>", ""), &["never closed", "<robot>"]);
    assert!(matches!(err, ChainError::Xml { .. }), "{err}");
    let err = check(&broken("name=\"upper\"/>", "name=\"upper\"/"), &["line 3"]);
    assert!(matches!(err, ChainError::Xml { line: 3, .. }), "{err}");
    check("", &["no XML element"]);
    check("<robt name=\"x\"></robt>", &["<robt>", "<robot>"]);
}

#[test]
fn undeclared_links_are_named_with_the_joint() {
    let err = check(
        &broken("<child link=\"fore\"/>", "<child link=\"forearm\"/>"),
        &["elbow", "forearm", "child", "line 13"],
    );
    assert!(matches!(
        err,
        ChainError::UndeclaredLink { role: "child", .. }
    ));
    check(
        &broken("<parent link=\"upper\"/>", "<parent link=\"uper\"/>"),
        &["elbow", "uper", "parent"],
    );
    check(
        &broken("<parent link=\"upper\"/> ", ""),
        &["joint `elbow`", "<parent link=...>"],
    );
}

#[test]
fn a_link_with_two_parents_is_an_error() {
    let err = check(
        &broken("<child link=\"tool0\"/>", "<child link=\"fore\"/>"),
        &["fore", "elbow", "flange"],
    );
    assert!(matches!(err, ChainError::TwoParents { .. }));
}

#[test]
fn a_cycle_leaves_no_root() {
    let text = broken("<parent link=\"base\"/>", "<parent link=\"fore\"/>");
    let err = SerialChain::from_urdf_str(&text, None, None).expect_err("cycle");
    assert!(matches!(err, ChainError::Cycle { .. }), "{err}");
    assert!(err.to_string().contains("cycle"));
}

#[test]
fn duplicate_names_give_both_lines() {
    let err = check(
        &broken("<link name=\"fore\"/>", "<link name=\"upper\"/>"),
        &["upper", "twice", "line 4", "line 3"],
    );
    assert!(matches!(
        err,
        ChainError::DuplicateLink {
            line: 4,
            first_line: 3,
            ..
        }
    ));
    check(
        &broken("name=\"elbow\"", "name=\"shoulder\""),
        &["shoulder", "twice", "line 13", "line 7"],
    );
}

#[test]
fn unknown_and_unsupported_joint_types() {
    let err = check(
        &broken("type=\"revolute\"", "type=\"revolut\""),
        &["shoulder", "revolut", "line 7"],
    );
    assert!(matches!(err, ChainError::UnknownJointType { .. }));
    check(
        &broken(
            "name=\"elbow\" type=\"revolute\"",
            "name=\"elbow\" type=\"spherical\"",
        ),
        &["elbow", "spherical"],
    );
    for kind in ["floating", "planar"] {
        let err = check(
            &broken(
                "name=\"elbow\" type=\"revolute\"",
                &format!("name=\"elbow\" type=\"{kind}\""),
            ),
            &["elbow", kind, "line 13"],
        );
        assert!(matches!(err, ChainError::UnsupportedJoint { .. }));
    }
    check(
        &broken(" type=\"fixed\"", ""),
        &["flange", "type attribute"],
    );
}

#[test]
fn floating_and_mimic_joints_off_the_chain_are_ignored() {
    let text = broken(
        "</robot>",
        r#"<joint name="grip" type="prismatic"><parent link="fore"/><child link="finger"/>
           <limit lower="0" upper="0.1" effort="1" velocity="1"/><mimic joint="elbow"/></joint>
         </robot>"#,
    );
    assert_eq!(load(&text).expect("branch ignored").dof(), 2);
    let text = broken(
        "</robot>",
        r#"<joint name="drift" type="floating"><parent link="fore"/><child link="finger"/></joint></robot>"#,
    );
    assert_eq!(load(&text).expect("branch ignored").dof(), 2);
    // On the chain, a mimic joint is refused.
    let text = broken(
        "<axis xyz=\"0 0 1\"/>\n    <limit lower=\"-2\"",
        "<mimic joint=\"shoulder\"/><axis xyz=\"0 0 1\"/>\n    <limit lower=\"-2\"",
    );
    let err = check(&text, &["elbow", "mimics", "shoulder", "not supported"]);
    assert!(matches!(err, ChainError::MimicJoint { .. }));
}

#[test]
fn revolute_and_prismatic_joints_need_a_limit_continuous_ones_have_none() {
    let no_limit = broken(
        "\n    <limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/>",
        "",
    );
    let err = check(&no_limit, &["revolute", "elbow", "<limit>", "line 13"]);
    assert!(matches!(err, ChainError::MissingLimit { .. }));
    let prismatic = no_limit.replacen(
        "name=\"elbow\" type=\"revolute\"",
        "name=\"elbow\" type=\"prismatic\"",
        1,
    );
    check(&prismatic, &["prismatic", "elbow", "<limit>"]);
    let continuous = no_limit.replacen(
        "name=\"elbow\" type=\"revolute\"",
        "name=\"elbow\" type=\"continuous\"",
        1,
    );
    let chain = load(&continuous).expect("continuous needs no limit");
    assert_eq!(chain.joints()[1].kind, JointType::Continuous);
    assert_eq!(chain.joints()[1].limits, None);
    assert_eq!(chain.limits()[1], (f64::NEG_INFINITY, f64::INFINITY));
    let err = check(
        &broken("lower=\"-2\" upper=\"2\"", "lower=\"2\" upper=\"-2\""),
        &["elbow", "2", "-2"],
    );
    assert!(matches!(err, ChainError::InvalidLimits { .. }));
}

#[test]
fn non_numbers_in_attributes_are_named() {
    for (from, to, attr) in [
        ("xyz=\"0.4 0 0\"", "xyz=\"0.4 0 zero\"", "xyz"),
        ("xyz=\"0.4 0 0\"", "xyz=\"0.4 0 0 7\"", "xyz"),
        ("xyz=\"0.4 0 0\"", "xyz=\"0.4 0 0 x\"", "xyz"),
        ("rpy=\"1.5707963267948966 0 0\"", "rpy=\"nan 0 0\"", "rpy"),
        ("lower=\"-2\"", "lower=\"-two\"", "lower"),
        ("upper=\"2\"", "upper=\"inf\"", "upper"),
    ] {
        let err = check(&broken(from, to), &["elbow", attr]);
        assert!(
            matches!(err, ChainError::InvalidNumber { line: 15 | 17, .. }),
            "{err}"
        );
    }
    check(
        &broken(
            "<axis xyz=\"0 0 1\"/>\n    <limit lower=\"-2\"",
            "<axis xyz=\"0 0 1 0\"/>\n    <limit lower=\"-2\"",
        ),
        &["elbow", "<axis>", "three finite numbers"],
    );
}

#[test]
fn numbers_beyond_a_billion_are_refused_naming_the_joint() {
    let err = check(
        &broken("xyz=\"0.4 0 0\"", "xyz=\"1e200 0 0\""),
        &["`elbow`", "origin", "too large"],
    );
    assert!(matches!(err, ChainError::InvalidChain { .. }), "{err}");
    check(
        &broken("upper=\"2\"", "upper=\"2e9\""),
        &["`elbow`", "limits[1]", "too large"],
    );
}

#[test]
fn a_zero_axis_on_a_moving_joint_is_an_error() {
    let text = broken(
        "<axis xyz=\"0 0 1\"/>\n    <limit lower=\"-2\"",
        "<axis xyz=\"0 0 0\"/>\n    <limit lower=\"-2\"",
    );
    let err = check(&text, &["elbow", "zero axis", "line 13"]);
    assert!(matches!(err, ChainError::ZeroAxis { .. }));
    // On a fixed joint the axis means nothing.
    let text = broken(
        "<origin xyz=\"0.3 0 0\"/>",
        "<origin xyz=\"0.3 0 0\"/><axis xyz=\"0 0 0\"/>",
    );
    assert!(load(&text).is_ok());
}

#[test]
fn base_and_tip_must_exist_and_be_in_order() {
    let err =
        SerialChain::from_urdf_str(GOOD, Some("tool0"), Some("base")).expect_err("upside down");
    assert_eq!(
        err,
        ChainError::TipNotBelowBase {
            tip: "base".into(),
            base: "tool0".into()
        }
    );
    let err =
        SerialChain::from_urdf_str(GOOD, Some("base"), Some("finger")).expect_err("other tree");
    assert!(matches!(err, ChainError::TipNotBelowBase { .. }));
    let err = SerialChain::from_urdf_str(GOOD, Some("bse"), None).expect_err("unknown");
    assert!(
        err.to_string().contains("base link `bse`") && err.to_string().contains("upper"),
        "{err}"
    );
    let err = SerialChain::from_urdf_str(GOOD, Some("base"), Some("tool1")).expect_err("unknown");
    assert!(matches!(err, ChainError::UnknownLink { role: "tip", .. }));
    let err =
        SerialChain::from_urdf_str(GOOD, Some("fore"), Some("tool0")).expect_err("fixed only");
    assert_eq!(
        err,
        ChainError::NoMovingJoint {
            base: "fore".into(),
            tip: "tool0".into()
        }
    );
    let err = SerialChain::from_urdf_str(GOOD, Some("tool0"), None).expect_err("a leaf");
    assert!(matches!(err, ChainError::NoMovingJoint { .. }));
}

#[test]
fn non_kinematic_elements_cannot_break_the_chain() {
    let text = broken(
        "  <link name=\"upper\"/>",
        r#"  <link name="upper">
    <visual><geometry><box size="not a size"/></geometry></visual>
    <inertial><mass value="heavy"/></inertial>
    <collision><geometry><mesh/></geometry></collision>
  </link>
  <material name="red"><color rgba="1 0"/></material>
  <transmission name="t"><joint name="shoulder"/></transmission>
  <ros2_control name="r" type="system"><joint name="elbow"><state_interface name="position"/></joint></ros2_control>
  <gazebo reference="upper"><mu1>0.2</mu1></gazebo>"#,
    );
    let chain = load(&text).expect("only kinematics counts");
    assert_eq!(
        chain.fk(&[0.1, 0.2]).expect("fk"),
        load(GOOD).expect("good").fk(&[0.1, 0.2]).expect("fk")
    );
    let err =
        SerialChain::from_urdf_file("/nonexistent/arm.urdf", None, None).expect_err("no file");
    assert!(matches!(err, ChainError::Io { .. }));
}

mod never_panics {
    use super::*;
    use proptest::prelude::*;

    /// Characters that matter to XML and to the loader's number parsing.
    const ALPHABET: &[char] = &[
        '<', '>', '/', '"', '=', ' ', 'a', '0', '.', '-', 'e', '\n', '&', '!', '?',
    ];

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 512,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x7572_6466),
            ..ProptestConfig::default()
        })]

        /// Any edit of a valid file loads or gives an error; loading never panics.
        #[test]
        fn edited_files_load_or_fail_cleanly(
            edits in prop::collection::vec((0usize..GOOD.len(), 0usize..3, 0usize..ALPHABET.len()), 1..6)
        ) {
            let mut text: Vec<char> = GOOD.chars().collect();
            for (pos, kind, c) in edits {
                let pos = pos.min(text.len().saturating_sub(1));
                match kind {
                    0 => text.insert(pos, ALPHABET[c]),
                    1 => { text.remove(pos); }
                    _ => text[pos] = ALPHABET[c],
                }
            }
            let text: String = text.into_iter().collect();
            for (base, tip) in [(None, None), (Some("base"), Some("tool0"))] {
                if let Err(e) = SerialChain::from_urdf_str(&text, base, tip) {
                    prop_assert!(!e.to_string().is_empty());
                }
            }
        }
    }
}
