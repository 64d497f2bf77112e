//! The closed-form start of a calibration against a tracker far from the robot: the rigid
//! transform that best aligns the nominal model's points with the measured ones (Kabsch,
//! Horn), with the probe's offset on the flange estimated jointly by alternation.
//!
//! Levenberg–Marquardt converges from a start near the minimum; a tracker 3 m from the robot,
//! turned by an arbitrary angle, is not near the identity. But for a fixed probe offset the
//! best tracker ← base transform is the Kabsch solution, and for a fixed transform the best
//! offset is linear least squares (the mean of the back-rotated residuals, since the rotations
//! are orthogonal). Alternating the two lowers the same sum of squares at every step, so it
//! converges; it is run to a relative change below `1e-12` or `iterations`.

use kinedec_lie::{Se3, Vector3};
use nalgebra::Matrix3;

use crate::CalibError;

/// The rigid transform `T` minimising `Σ |T·x_i − y_i|²`: the rotation is the polar factor of
/// the cross-covariance (a proper rotation even for nearly reflected data), the translation
/// maps the centroids. Errors when the points do not span a plane (the rotation would not be
/// determined): fewer than 3 pairs, or collinear ones.
pub fn rigid_alignment(x: &[Vector3<f64>], y: &[Vector3<f64>]) -> Result<Se3, CalibError> {
    if x.len() != y.len() {
        return Err(CalibError::WrongLength {
            what: "measured points".into(),
            got: y.len(),
            expected: x.len(),
        });
    }
    if x.len() < 3 {
        return Err(CalibError::Degenerate(format!(
            "{} point pairs cannot fix a rotation (at least 3 not on a line)",
            x.len()
        )));
    }
    let n = x.len() as f64;
    let cx = x.iter().sum::<Vector3<f64>>() / n;
    let cy = y.iter().sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (a, b) in x.iter().zip(y) {
        h += (b - cy) * (a - cx).transpose();
    }
    let mut sv = [0.0; 3];
    sv.copy_from_slice(h.singular_values().as_slice());
    sv.sort_by(|a, b| b.total_cmp(a));
    let spread = sv[1] > 1e-12 * sv[0].max(f64::MIN_POSITIVE);
    if !spread || sv.iter().any(|v| !v.is_finite()) {
        return Err(CalibError::Degenerate(format!(
            "the {} points lie on a line (singular values of their covariance {:.3e}, {:.3e}, \
             {:.3e}): the rotation is not determined",
            x.len(),
            sv[0],
            sv[1],
            sv[2]
        )));
    }
    let r = kinedec_lie::polar(&h);
    Se3::from_parts(r, cy - r * cx).map_err(|e| CalibError::Degenerate(e.to_string()))
}

/// The tracker ← base transform and probe offsets (in the flange frame) that best fit the
/// measured points `y[s][k]` of reflector `k` at flange poses `flange[s]` (base frame), by the
/// alternation of the module documentation, from zero offsets. Returns the transform, the
/// offsets and the root mean square distance left.
pub(crate) fn align_with_probes(
    flange: &[Se3],
    y: &[Vec<Vector3<f64>>],
    iterations: usize,
) -> Result<(Se3, Vec<Vector3<f64>>, f64), CalibError> {
    let reflectors = y.first().map_or(0, Vec::len);
    let mut probes = vec![Vector3::zeros(); reflectors];
    let measured: Vec<Vector3<f64>> = y.iter().flatten().copied().collect();
    let mut previous = f64::INFINITY;
    let mut tracker = Se3::identity();
    let mut rms = f64::INFINITY;
    for _ in 0..iterations.max(1) {
        let model: Vec<Vector3<f64>> = flange
            .iter()
            .flat_map(|f| probes.iter().map(move |p| f.transform_point(p)))
            .collect();
        tracker = rigid_alignment(&model, &measured)?;
        for (k, p) in probes.iter_mut().enumerate() {
            let sum: Vector3<f64> = flange
                .iter()
                .zip(y)
                .map(|(f, ys)| {
                    let m = tracker.rotation() * f.rotation();
                    let rest = ys[k] - tracker.transform_point(f.translation());
                    m.transpose() * rest
                })
                .sum();
            *p = sum / flange.len() as f64;
        }
        let ss: f64 = flange
            .iter()
            .zip(y)
            .map(|(f, ys)| {
                probes
                    .iter()
                    .zip(ys)
                    .map(|(p, m)| {
                        (tracker.transform_point(&f.transform_point(p)) - m).norm_squared()
                    })
                    .sum::<f64>()
            })
            .sum();
        rms = (ss / measured.len() as f64).sqrt();
        if (previous - rms).abs() <= 1e-12 * rms.max(1e-300) {
            break;
        }
        previous = rms;
    }
    if !rms.is_finite() {
        return Err(CalibError::Degenerate(format!(
            "the rigid alignment of the nominal model with the measured points left a \
             non-finite residual ({rms})"
        )));
    }
    Ok((tracker, probes, rms))
}
