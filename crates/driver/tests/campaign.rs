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

/// The mean angle (degrees) between the measured orientations `measured` and
/// `tracker_R_base · base_R_flange(q) · flange_R_probe` of the nominal UR10, with the two
/// constant rotations fitted by Gauss–Newton on the rotation residuals
/// `log((tracker·A·probe)ᵀ·M)`, started from the first sample.
fn nominal_orientation_residual_deg(
    flange: &[kinedec_lie::Matrix3<f64>],
    measured: &[kinedec_lie::Matrix3<f64>],
) -> f64 {
    use kinedec_lie::{Matrix3, Matrix6, Vector6, so3};
    let mut probe = Matrix3::identity();
    let mut tracker = measured[0] * flange[0].transpose();
    for _ in 0..20 {
        // With B = tracker·A·probe, perturbing tracker ← exp(δt)·tracker and
        // probe ← probe·exp(δp) moves the residual by −Bᵀ·δt − δp to first order.
        let mut normal = Matrix6::zeros();
        let mut rhs = Vector6::zeros();
        for (a, m) in flange.iter().zip(measured) {
            let b = tracker * a * probe;
            let r = so3::log(&(b.transpose() * m));
            let mut j = nalgebra::Matrix3x6::zeros();
            j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-b.transpose()));
            j.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&(-Matrix3::identity()));
            normal += j.transpose() * j;
            rhs -= j.transpose() * r;
        }
        let step = normal
            .cholesky()
            .expect("the two rotations are identifiable")
            .solve(&rhs);
        tracker = so3::exp(&step.fixed_rows::<3>(0).into_owned()) * tracker;
        probe *= so3::exp(&step.fixed_rows::<3>(3).into_owned());
        if step.norm() < 1e-12 {
            break;
        }
    }
    let angles = flange
        .iter()
        .zip(measured)
        .map(|(a, m)| so3::log(&((tracker * a * probe).transpose() * m)).norm());
    angles.sum::<f64>() / flange.len() as f64 * 180.0 / std::f64::consts::PI
}

fn rotations(c: &Campaign) -> Vec<kinedec_lie::Matrix3<f64>> {
    c.rows
        .iter()
        .map(|r| match &r.measurement {
            Measurement::Pose(p) => *p.rotation(),
            Measurement::Points(_) => panic!("poses expected"),
        })
        .collect()
}

#[test]
fn intrinsic_xyz_is_the_convention_the_nominal_ur10_agrees_with() {
    use kinedec_driver::campaign::{Column, EulerFrame, Rotation};
    let path = repo("data/ipa-robot-accuracy/Series_C/measurements_random_poses.csv");
    let mapping = Mapping::load(repo("examples/campaigns/ipa-ur10.json")).unwrap();
    let c = Campaign::load(&path, &mapping, ReadOptions::default()).unwrap();
    let ur10 = kinedec_dh::presets::ur10();
    let flange: Vec<_> = c
        .rows
        .iter()
        .map(|r| *ur10.fk_unchecked(&r.joints).rotation())
        .collect();
    let stated = rotations(&c);
    let residual = nominal_orientation_residual_deg(&flange, &stated);
    // The independent figure: 0.071° (scipy, the same two rotations fitted).
    eprintln!("XYZ intrinsic: {residual:.4}°");
    assert!(
        (residual - 0.071).abs() < 0.002,
        "intrinsic XYZ: {residual}°"
    );
    // The same named angles (rx about X, ry about Y, rz about Z) composed in any other order
    // (intrinsic ABC is extrinsic CBA, so the six intrinsic sequences cover them all), or
    // meant passively (the transpose), leave degrees.
    let name = |axis: usize| Column::Name(format!("measurement_r{}", ["x", "y", "z"][axis]));
    let mut others = Vec::new();
    for sequence in ["XZY", "YXZ", "YZX", "ZXY", "ZYX"] {
        let axes: Vec<usize> = sequence.bytes().map(|b| (b - b'X') as usize).collect();
        let mut m = mapping.clone();
        m.rotation = Some(Rotation::Euler {
            columns: [name(axes[0]), name(axes[1]), name(axes[2])],
            sequence: sequence.into(),
            frame: EulerFrame::Intrinsic,
        });
        let other = rotations(&Campaign::load(&path, &m, ReadOptions::default()).unwrap());
        others.push((sequence, nominal_orientation_residual_deg(&flange, &other)));
    }
    let passive: Vec<_> = stated.iter().map(|r| r.transpose()).collect();
    others.push((
        "XYZ passive",
        nominal_orientation_residual_deg(&flange, &passive),
    ));
    for (what, residual) in others {
        assert!(residual > 2.5, "{what}: {residual}°");
        eprintln!("{what}: {residual:.3}°");
    }
}
