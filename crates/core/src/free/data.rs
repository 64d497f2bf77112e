//! [`FreeObservations`]: joint vectors with what was measured at each (a pose, or the positions
//! of one to three reflectors on the last link), and optional per-sample standard deviations.

use kinedec_lie::{Se3, Vector3};

use crate::{CoreError, Result};

/// The most reflectors per sample a positions-only fit uses: three points of the last link
/// already determine its affine frame up to the normal of their plane (docs/THEORY.md §12).
pub const MAX_REFLECTORS: usize = 3;

/// What was measured at each sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Measured {
    /// The end-effector pose (tracker frame), one per sample.
    Poses(Vec<Se3>),
    /// Positions only: `reflectors` points of the last link per sample, sample-major
    /// (`points[i * reflectors + r]` is reflector `r` of sample `i`), in metres.
    Points {
        /// Reflectors per sample (`1..=MAX_REFLECTORS`).
        reflectors: usize,
        /// The measured points.
        points: Vec<Vector3<f64>>,
    },
}

/// Free observations: any joint configurations (not a planned grid), each with its measured
/// pose or reflector positions, and optionally the standard deviation of each measurement.
///
/// Built by [`FreeObservations::poses`] or [`FreeObservations::positions`], which refuse empty,
/// ragged or non-finite data naming the sample.
///
/// ```
/// use kinedec_core::FreeObservations;
/// use kinedec_lie::Vector3;
/// let q = vec![vec![0.0, 1.0], vec![7.0, -1.0]];
/// let p = vec![vec![Vector3::new(1.0, 0.0, 0.0)], vec![Vector3::new(0.0, 1.0, 0.0)]];
/// let data = FreeObservations::positions(q, p)?.with_sigmas(vec![1e-4, 2e-4])?;
/// assert_eq!((data.len(), data.dof(), data.reflectors()), (2, 2, Some(1)));
/// assert_eq!(data.joint_spans()[0], (0.0, 7.0));
/// # Ok::<(), kinedec_core::CoreError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct FreeObservations {
    joints: Vec<Vec<f64>>,
    measured: Measured,
    sigmas: Option<Vec<f64>>,
}

fn check_joints(joints: &[Vec<f64>], measured: usize) -> Result<usize> {
    if joints.is_empty() {
        return Err(CoreError::InvalidParameter(
            "free observations need at least one sample".into(),
        ));
    }
    if joints.len() != measured {
        return Err(CoreError::WrongLength {
            what: "measurements".into(),
            got: measured,
            expected: joints.len(),
        });
    }
    let n = joints[0].len();
    if n == 0 {
        return Err(CoreError::InvalidParameter(
            "sample 0 has an empty joint vector".into(),
        ));
    }
    for (i, q) in joints.iter().enumerate() {
        if q.len() != n {
            return Err(CoreError::WrongLength {
                what: format!("sample {i}'s joint vector"),
                got: q.len(),
                expected: n,
            });
        }
        if let Some((j, &v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: format!("joint {} of sample {i}", j + 1),
                value: v,
            });
        }
    }
    Ok(n)
}

impl FreeObservations {
    /// Joint vectors with the end-effector pose measured at each.
    pub fn poses(joints: Vec<Vec<f64>>, poses: Vec<Se3>) -> Result<Self> {
        check_joints(&joints, poses.len())?;
        for (i, t) in poses.iter().enumerate() {
            if let Some(&v) = t.to_vec12().iter().find(|v| !v.is_finite()) {
                return Err(CoreError::NonFinite {
                    what: format!("measured pose of sample {i}"),
                    value: v,
                });
            }
        }
        Ok(Self {
            joints,
            measured: Measured::Poses(poses),
            sigmas: None,
        })
    }

    /// Joint vectors with the positions of the same `1..=`[`MAX_REFLECTORS`] reflectors of the
    /// last link measured at each (`points[i][r]`: reflector `r` at sample `i`, metres).
    pub fn positions(joints: Vec<Vec<f64>>, points: Vec<Vec<Vector3<f64>>>) -> Result<Self> {
        check_joints(&joints, points.len())?;
        let reflectors = points[0].len();
        if !(1..=MAX_REFLECTORS).contains(&reflectors) {
            return Err(CoreError::InvalidParameter(format!(
                "sample 0 has {reflectors} measured points; positions-only fits take 1 to \
                 {MAX_REFLECTORS} reflectors per sample"
            )));
        }
        let mut flat = Vec::with_capacity(points.len() * reflectors);
        for (i, p) in points.iter().enumerate() {
            if p.len() != reflectors {
                return Err(CoreError::WrongLength {
                    what: format!("sample {i}'s measured points"),
                    got: p.len(),
                    expected: reflectors,
                });
            }
            for (r, x) in p.iter().enumerate() {
                if let Some(&v) = x.iter().find(|v| !v.is_finite()) {
                    return Err(CoreError::NonFinite {
                        what: format!("reflector {} of sample {i}", r + 1),
                        value: v,
                    });
                }
                flat.push(*x);
            }
        }
        Ok(Self {
            joints,
            measured: Measured::Points {
                reflectors,
                points: flat,
            },
            sigmas: None,
        })
    }

    /// The same data with a standard deviation per sample (metres for positions; a pose
    /// sample's rotation residual is scaled to metres by the fit's rotation weight first):
    /// sample `i` is weighted by `1/σᵢ²` (weighted least squares). Each `σᵢ` finite and `> 0`.
    pub fn with_sigmas(mut self, sigmas: Vec<f64>) -> Result<Self> {
        if sigmas.len() != self.len() {
            return Err(CoreError::WrongLength {
                what: "standard deviations".into(),
                got: sigmas.len(),
                expected: self.len(),
            });
        }
        if let Some((i, &s)) = sigmas
            .iter()
            .enumerate()
            .find(|(_, s)| !(s.is_finite() && **s > 0.0))
        {
            return Err(CoreError::InvalidParameter(format!(
                "standard deviation of sample {i} is {s}; it must be finite and > 0"
            )));
        }
        self.sigmas = Some(sigmas);
        Ok(self)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always `false`: the constructors refuse empty data.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Joints per sample.
    pub fn dof(&self) -> usize {
        self.joints[0].len()
    }

    /// The joint vectors.
    pub fn joints(&self) -> &[Vec<f64>] {
        &self.joints
    }

    /// What was measured.
    pub fn measured(&self) -> &Measured {
        &self.measured
    }

    /// Reflectors per sample for positions-only data, `None` for poses.
    pub fn reflectors(&self) -> Option<usize> {
        match &self.measured {
            Measured::Poses(_) => None,
            Measured::Points { reflectors, .. } => Some(*reflectors),
        }
    }

    /// The per-sample standard deviations, if given.
    pub fn sigmas(&self) -> Option<&[f64]> {
        self.sigmas.as_deref()
    }

    /// The smallest and largest value of each joint over the samples (the model's ranges; a
    /// joint whose two ends are equal never moved).
    pub fn joint_spans(&self) -> Vec<(f64, f64)> {
        (0..self.dof())
            .map(|j| {
                self.joints
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                        (lo.min(q[j]), hi.max(q[j]))
                    })
            })
            .collect()
    }

    /// The joints (numbered from 0) whose values over all samples differ by at most
    /// `tolerance`: the data cannot tell what moving them does.
    pub fn static_joints(&self, tolerance: f64) -> Vec<usize> {
        self.joint_spans()
            .iter()
            .enumerate()
            .filter(|(_, (lo, hi))| hi - lo <= tolerance)
            .map(|(j, _)| j)
            .collect()
    }

    /// The samples at `indices` (in that order; e.g. a training split), with their standard
    /// deviations. Errors on an index out of range or an empty selection.
    pub fn subset(&self, indices: &[usize]) -> Result<Self> {
        if let Some(&bad) = indices.iter().find(|&&i| i >= self.len()) {
            return Err(CoreError::InvalidParameter(format!(
                "sample index {bad} is out of range ({} samples)",
                self.len()
            )));
        }
        if indices.is_empty() {
            return Err(CoreError::InvalidParameter(
                "an empty selection of samples".into(),
            ));
        }
        let joints = indices.iter().map(|&i| self.joints[i].clone()).collect();
        let measured = match &self.measured {
            Measured::Poses(p) => Measured::Poses(indices.iter().map(|&i| p[i]).collect()),
            Measured::Points { reflectors, points } => Measured::Points {
                reflectors: *reflectors,
                points: indices
                    .iter()
                    .flat_map(|&i| points[i * reflectors..(i + 1) * reflectors].iter().copied())
                    .collect(),
            },
        };
        let sigmas = self
            .sigmas
            .as_ref()
            .map(|s| indices.iter().map(|&i| s[i]).collect());
        Ok(Self {
            joints,
            measured,
            sigmas,
        })
    }
}
