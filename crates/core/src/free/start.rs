//! Random starts of a fit from the data alone (docs/THEORY.md §12): each block a rigid motion
//! about random axes, fitted into the block's own basis.
//!
//! A start must only land in the basin of the right minimum. A rigid start is a product of
//! rotations about axes (`exp(θ·ξ)` per joint, `ξ` a random unit axis through a random point)
//! after a random offset: the shape every block of a real arm has, at the scale of the measured
//! workspace. The learner's basis is never inspected: the start is a least-squares fit of these
//! poses at the samples' own joint values, so it works for any basis linear in its weights.

use std::ops::Range;

use kinedec_lie::{Matrix3, Vector3, compose_raw, vec12_from_parts};
use rand::{Rng, RngExt, SeedableRng};

use super::fit::{fit_block_full, points_from_block};
use super::solve::Problem;
use super::{FreeObservations, Measured};
use crate::{ProjectRng, Result};

/// A uniformly random unit vector.
fn unit(rng: &mut dyn Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            return v / n;
        }
    }
}

/// A point uniform in the cube of half-width `h`.
fn point(rng: &mut dyn Rng, h: f64) -> Vector3<f64> {
    Vector3::new(
        rng.random_range(-h..h),
        rng.random_range(-h..h),
        rng.random_range(-h..h),
    )
}

/// The rotation by `angle` about unit `axis` (Rodrigues).
fn rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let k = axis.cross_matrix();
    let (s, c) = angle.sin_cos();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The RMS distance of the measured positions from their centroid (m): the workspace's scale.
fn spread(data: &FreeObservations) -> f64 {
    let pts: Vec<Vector3<f64>> = match data.measured() {
        Measured::Poses(p) => p.iter().map(|t| *t.translation()).collect(),
        Measured::Points { points, .. } => points.clone(),
    };
    let c = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    let s = (pts.iter().map(|p| (p - c).norm_squared()).sum::<f64>() / pts.len() as f64).sqrt();
    if s.is_finite() && s > 1e-3 { s } else { 1.0 }
}

/// A random start from `seed`: the parameters of every block (the point block as points) and
/// the point block's full affine weights.
pub(crate) fn random_start(
    pb: &Problem,
    data: &FreeObservations,
    ranges: &[Range<usize>],
    seed: u64,
) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
    let mut rng = ProjectRng::seed_from_u64(seed);
    let d = pb.d();
    let scale = spread(data);
    let mut w = Vec::with_capacity(d);
    let mut last_full = Vec::new();
    for (j, r) in ranges.iter().enumerate() {
        let offset = point(&mut rng, scale / d as f64);
        let axes: Vec<(Vector3<f64>, Vector3<f64>)> = r
            .clone()
            .map(|_| (unit(&mut rng), point(&mut rng, 0.5 * scale / d as f64)))
            .collect();
        let targets: Vec<[f64; 12]> = data
            .joints()
            .iter()
            .map(|q| {
                let mut t = vec12_from_parts(&Matrix3::identity(), &offset);
                for (k, (axis, through)) in axes.iter().enumerate() {
                    let rot = rotation(axis, q[r.start + k]);
                    let step = vec12_from_parts(&rot, &(through - rot * through));
                    t = compose_raw(&t, &step);
                }
                t
            })
            .collect();
        let full = fit_block_full(pb, j, &targets)?;
        if let Some(refl) = pb.reflectors().filter(|_| j + 1 == d) {
            // Distinct reflectors start at distinct points of the last link.
            let offsets: Vec<[f64; 3]> = (0..refl)
                .map(|k| {
                    let o = point(&mut rng, 0.1 * scale);
                    if k == 0 { [0.0; 3] } else { [o[0], o[1], o[2]] }
                })
                .collect();
            let c = points_from_block(pb, &full, &offsets);
            w.push(c);
            last_full = full;
        } else {
            if j + 1 == d {
                last_full = full.clone();
            }
            w.push(full);
        }
    }
    Ok((w, last_full))
}
