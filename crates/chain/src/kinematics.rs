//! [`Kinematics`]: what a simulated robot needs from a kinematic model — implemented by
//! [`crate::SerialChain`] here and by `kinedec_dh::DhRobot`.

use kinedec_lie::Se3;
use nalgebra::Matrix6xX;

/// A kinematic model with known, exact forward kinematics: the truth a
/// [`crate::Simulated`] robot moves by, and the deformations the online experiments apply
/// to it.
///
/// The deformations have the same meaning for every model (`K′` is the deformed model's FK):
/// * [`Kinematics::with_tool`]`(P)`: `K′(q) = K(q) · P`;
/// * [`Kinematics::with_base`]`(P)`: `K′(q) = P · K(q)`;
/// * [`Kinematics::with_encoder_offsets`]`(δ)`: `K′(q) = K(q + δ)`;
/// * [`Kinematics::with_tool_extension`]`(e)`: the last link `e` metres longer — a constant
///   `K′(q) = K(q) · P` whose translation has length `|e|`; where exactly the extra length
///   goes is the model's (DH: along `x` of the last DH frame; a general chain: along the
///   segment from the last joint to the tip).
///
/// Random parameter errors are model-specific (`DhRobot::perturbed` on DH parameters,
/// [`crate::SerialChain::perturbed`] on origins and axes) and so are not part of the trait.
pub trait Kinematics {
    /// The model's error type.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Free-text name.
    fn name(&self) -> &str;

    /// Number of joints.
    fn dof(&self) -> usize;

    /// Joint limits `(lower, upper)` per joint, `(−∞, ∞)` where unbounded.
    fn limits(&self) -> Vec<(f64, f64)>;

    /// End-effector pose at `q` (length and finiteness checked, limits not).
    fn fk(&self, q: &[f64]) -> Result<Se3, Self::Error>;

    /// End-effector pose at `q` for callers that have checked `q` (panics on a wrong length).
    fn fk_unchecked(&self, q: &[f64]) -> Se3;

    /// FK of `out.len()` configurations held row-major in `qs`.
    fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), Self::Error>;

    /// The geometric Jacobian, 6 × dof, world frame, rows `[ω; v]`.
    fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, Self::Error>;

    /// `K′(q) = K(q) · flange_t`.
    fn with_tool(&self, flange_t: &Se3) -> Result<Self, Self::Error>
    where
        Self: Sized;

    /// `K′(q) = world_t · K(q)`.
    fn with_base(&self, world_t: &Se3) -> Result<Self, Self::Error>
    where
        Self: Sized;

    /// `K′(q) = K(q + delta)`.
    fn with_encoder_offsets(&self, delta: &[f64]) -> Result<Self, Self::Error>
    where
        Self: Sized;

    /// The last link `extra_len` metres longer.
    fn with_tool_extension(&self, extra_len: f64) -> Result<Self, Self::Error>
    where
        Self: Sized;
}
