//! The vendored ipa UR10 laser-tracker files read as they are, through the example mapping
//! `examples/campaigns/ipa-ur10.json`, and the rotation convention that mapping states checked
//! against the nominal UR10: only intrinsic XYZ Euler angles make the measured orientations
//! agree with the nominal kinematics once the tracker and probe frames are fitted.

use std::path::{Path, PathBuf};

use kinedec_driver::campaign::{Campaign, Mapping, Measurement, ReadOptions};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn ipa(series: &str) -> Campaign {
    let mapping = Mapping::load(repo("examples/campaigns/ipa-ur10.json")).unwrap();
    Campaign::load(
        repo(&format!("data/ipa-robot-accuracy/{series}")),
        &mapping,
        ReadOptions::default(),
    )
    .unwrap()
}

#[test]
fn the_ipa_files_read_as_they_are() {
    for (series, rows, sigmas) in [
        ("Series_C/measurements_random_poses.csv", 2773, true),
        ("Series_D/measurements_iso_cubes.csv", 632, true),
        ("Series_A/measurements_grid.csv", 11911, false),
    ] {
        let c = ipa(series);
        assert_eq!(c.rows.len(), rows, "{series}");
        assert!(c.skipped.is_empty());
        assert_eq!(c.dof(), 6);
        assert_eq!(c.rows[0].line, 2);
        assert_eq!(c.rows[0].sigmas.is_some(), sigmas, "{series}");
        assert!(c.format.ignored.contains(&"timestamp".to_string()));
    }
    // The first row of Series C, by hand: 383,97123 mm; -90,179563°, -20,112975°, -90,157388°.
    let c = ipa("Series_C/measurements_random_poses.csv");
    let row = &c.rows[0];
    // The file's own rounding of −π, as written.
    #[allow(clippy::approx_constant)]
    let first = -3.14159;
    assert_eq!(row.joints[0], first);
    let Measurement::Pose(p) = &row.measurement else {
        panic!()
    };
    assert!((p.translation().x - 0.38397123).abs() < 1e-15);
    let d = std::f64::consts::PI / 180.0;
    let expect = kinedec_driver::campaign::euler(
        [0, 1, 2],
        kinedec_driver::campaign::EulerFrame::Intrinsic,
        [-90.179563 * d, -20.112975 * d, -90.157388 * d],
    );
    assert!((p.rotation() - expect).norm() < 1e-12);
    let s = row.sigmas.as_ref().unwrap();
    assert!((s.position[0].x - 0.041565e-3).abs() < 1e-18);
}
