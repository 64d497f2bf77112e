//! Writing a campaign in the plain CSV form (the one [`super::Mapping::plain`] reads), so that
//! reading and writing the form live together. Numbers are printed in the shorter of Rust's
//! two shortest round-trip notations (`0.25` or `1e-7`): what is written reads back to the
//! same `f64`, except quaternions, whose conversion from the rotation matrix and back costs a
//! few ulp.

use nalgebra::{Rotation3, UnitQuaternion};

use super::{CampaignRow, Measurement};

/// The plain CSV header for `rows`: `q1 … qn`, `x, y, z` (or `x1, y1, z1, …` for several
/// points), `qw, qx, qy, qz` for poses, and the standard-deviation columns when every row has
/// them. `None` when the rows are empty or not alike (joint count, poses against points,
/// point count, standard deviations).
pub fn plain_csv_header(rows: &[CampaignRow]) -> Option<String> {
    let shape = Shape::of(rows.first()?);
    if rows.iter().any(|r| Shape::of(r) != shape) {
        return None;
    }
    let mut names: Vec<String> = (1..=shape.dof).map(|k| format!("q{k}")).collect();
    let suffix = |k: usize| {
        if shape.points == 1 {
            String::new()
        } else {
            (k + 1).to_string()
        }
    };
    for k in 0..shape.points {
        names.extend(["x", "y", "z"].map(|a| format!("{a}{}", suffix(k))));
    }
    if shape.pose {
        names.extend(["qw", "qx", "qy", "qz"].map(String::from));
    }
    if shape.std_position {
        for k in 0..shape.points {
            names.extend(["std_x", "std_y", "std_z"].map(|a| format!("{a}{}", suffix(k))));
        }
    }
    if shape.std_rotation {
        names.extend(["std_rx", "std_ry", "std_rz"].map(String::from));
    }
    Some(names.join(","))
}

/// One row of the plain CSV form, matching [`plain_csv_header`] (without the newline).
pub fn plain_csv_row(row: &CampaignRow) -> String {
    let mut out = String::new();
    let mut put = |v: f64| {
        if !out.is_empty() {
            out.push(',');
        }
        let plain = format!("{v}");
        let scientific = format!("{v:?}");
        out += if scientific.len() < plain.len() {
            &scientific
        } else {
            &plain
        };
    };
    row.joints.iter().for_each(|&v| put(v));
    match &row.measurement {
        Measurement::Pose(p) => {
            p.translation().iter().for_each(|&v| put(v));
            let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                *p.rotation(),
            ));
            // The scalar made non-negative: one of the two quaternions of a rotation.
            let s = if q.w < 0.0 { -1.0 } else { 1.0 };
            [q.w, q.i, q.j, q.k].iter().for_each(|&v| put(s * v));
        }
        Measurement::Points(points) => points.iter().flatten().for_each(|&v| put(v)),
    }
    if let Some(s) = &row.sigmas {
        s.position.iter().flatten().for_each(|&v| put(v));
        s.rotation.iter().flatten().for_each(|&v| put(v));
    }
    out
}

/// What the columns of a row are.
#[derive(PartialEq)]
struct Shape {
    dof: usize,
    pose: bool,
    points: usize,
    std_position: bool,
    std_rotation: bool,
}

impl Shape {
    fn of(r: &CampaignRow) -> Shape {
        let (pose, points) = match &r.measurement {
            Measurement::Pose(_) => (true, 1),
            Measurement::Points(p) => (false, p.len()),
        };
        let sig = r.sigmas.as_ref();
        Shape {
            dof: r.joints.len(),
            pose,
            points,
            std_position: sig.is_some_and(|s| s.position.len() == points),
            std_rotation: sig.is_some_and(|s| s.rotation.is_some()),
        }
    }
}
