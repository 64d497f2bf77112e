//! [`FourierAxis`]: the one-joint bases of a Fourier block and their tensor product.

use serde::{Deserialize, Serialize};

use crate::LearnerError;

/// The highest harmonic order (revolute) or polynomial degree (prismatic) a block takes.
pub const MAX_ORDER: usize = 32;

/// The most basis functions one block may have (the tensor product over its joints): its
/// weights are `12 ×` that many numbers.
pub const MAX_BASIS: usize = 1 << 16;

/// The basis of one joint of a Fourier block.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FourierAxis {
    /// A revolute or continuous joint: `1, cos kθ, sin kθ` for `k = 1..=order`, periodic, with
    /// no nodes and no width limit (any range, more than 2π included).
    Periodic {
        /// The highest harmonic (≥ 1; 1 is exact for a rigid chain).
        order: usize,
    },
    /// A prismatic joint: `1, u, …, u^degree` in the scaled coordinate
    /// `u = (2x − lo − hi)/(hi − lo) ∈ [−1, 1]` on its range.
    Polynomial {
        /// The highest power (≥ 1; 1 is exact for a rigid chain).
        degree: usize,
        /// Lower end of the joint's range.
        lo: f64,
        /// Upper end (`> lo`).
        hi: f64,
    },
    /// A joint held constant (it never moved in the data): the constant `1` only, so the
    /// block does not depend on it.
    Fixed {
        /// The value it was held at.
        value: f64,
    },
}

impl FourierAxis {
    /// Basis functions on this axis.
    pub fn len(&self) -> usize {
        match *self {
            FourierAxis::Periodic { order } => 2 * order + 1,
            FourierAxis::Polynomial { degree, .. } => degree + 1,
            FourierAxis::Fixed { .. } => 1,
        }
    }

    /// Always `false` (every axis has the constant).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Checks order, degree and range.
    pub fn check(&self, joint: usize) -> Result<(), LearnerError> {
        match *self {
            FourierAxis::Periodic { order } if !(1..=MAX_ORDER).contains(&order) => {
                Err(LearnerError::InvalidSpec(format!(
                    "Fourier joint {}: order {order} is not in 1..={MAX_ORDER}",
                    joint + 1
                )))
            }
            FourierAxis::Polynomial { degree, lo, hi } => {
                if !(1..=MAX_ORDER).contains(&degree) {
                    return Err(LearnerError::InvalidSpec(format!(
                        "Fourier joint {}: polynomial degree {degree} is not in 1..={MAX_ORDER}",
                        joint + 1
                    )));
                }
                if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                    return Err(LearnerError::InvalidSpec(format!(
                        "Fourier joint {}: prismatic range [{lo}, {hi}] must be finite and \
                         non-empty",
                        joint + 1
                    )));
                }
                Ok(())
            }
            FourierAxis::Fixed { value } if !value.is_finite() => {
                Err(LearnerError::InvalidSpec(format!(
                    "Fourier joint {}: held value {value} is not finite",
                    joint + 1
                )))
            }
            _ => Ok(()),
        }
    }

    /// The basis values at `x` into `v` and, when `dv` is given, their derivatives.
    #[inline]
    pub(crate) fn eval(&self, x: f64, v: &mut [f64], dv: Option<&mut [f64]>) {
        match *self {
            FourierAxis::Periodic { order } => {
                let (s1, c1) = x.sin_cos();
                v[0] = 1.0;
                let (mut s, mut c) = (s1, c1);
                for k in 1..=order {
                    v[2 * k - 1] = c;
                    v[2 * k] = s;
                    // Angle addition: cos/sin of (k+1)x from kx and x.
                    let (cn, sn) = (c * c1 - s * s1, s * c1 + c * s1);
                    c = cn;
                    s = sn;
                }
                if let Some(dv) = dv {
                    dv[0] = 0.0;
                    for k in 1..=order {
                        let kf = k as f64;
                        dv[2 * k - 1] = -kf * v[2 * k];
                        dv[2 * k] = kf * v[2 * k - 1];
                    }
                }
            }
            FourierAxis::Polynomial { degree, lo, hi } => {
                let scale = 2.0 / (hi - lo);
                let u = (2.0 * x - lo - hi) / (hi - lo);
                let mut p = 1.0;
                for vk in v.iter_mut().take(degree + 1) {
                    *vk = p;
                    p *= u;
                }
                if let Some(dv) = dv {
                    dv[0] = 0.0;
                    for k in 1..=degree {
                        dv[k] = k as f64 * v[k - 1] * scale;
                    }
                }
            }
            FourierAxis::Fixed { .. } => {
                v[0] = 1.0;
                if let Some(dv) = dv {
                    dv[0] = 0.0;
                }
            }
        }
    }
}

/// The tensor-product basis size of `axes`, or an error when it exceeds [`MAX_BASIS`]
/// (computed without overflow, before anything is allocated).
pub(crate) fn basis_len(axes: &[FourierAxis]) -> Result<usize, LearnerError> {
    let mut n: usize = 1;
    for (j, a) in axes.iter().enumerate() {
        a.check(j)?;
        n = n.checked_mul(a.len()).filter(|&n| n <= MAX_BASIS).ok_or_else(|| {
            LearnerError::InvalidSpec(format!(
                "a Fourier block over {} joints would have more than {MAX_BASIS} basis functions",
                axes.len()
            ))
        })?;
    }
    Ok(n)
}

/// The tensor product of per-axis values (`vals[j]`, `axes[j].len()` each; the last joint
/// varies fastest) into `row`.
pub(crate) fn tensor(axes: &[FourierAxis], vals: &[&[f64]], row: &mut [f64]) {
    row[0] = 1.0;
    let mut len = 1;
    for (a, v) in axes.iter().zip(vals) {
        let m = a.len();
        // Expand in place from the back so earlier entries are read before overwritten.
        for i in (0..len).rev() {
            let base = row[i];
            for k in (0..m).rev() {
                row[i * m + k] = base * v[k];
            }
        }
        len *= m;
    }
}
