//! A branch-free `sin_cos` that the compiler vectorises across configurations: Cody–Waite
//! reduction by π/2 and fdlibm's minimax kernels on [−π/4, π/4] (error ≤ 2 ulp of 1 for
//! |x| < 2²⁰; larger arguments fall back to the standard library).
//!
//! The forward-kinematics kernels of `kinedec-dh` and `kinedec-chain` evaluate one `sin_cos`
//! per revolute joint and configuration; `f64::sin_cos` is a libm call that blocks
//! vectorisation, these are plain arithmetic. [`sin_cos`] and one lane of [`sin_cos_lanes`]
//! give bit-identical results, so a batch kernel built on the lanes agrees bit for bit with
//! the single-configuration kernel built on the scalar.
//!
//! ```
//! let (s, c) = kinedec_lie::trig::sin_cos(0.5);
//! assert!((s - 0.5f64.sin()).abs() < 4.0 * f64::EPSILON);
//! assert!((c - 0.5f64.cos()).abs() < 4.0 * f64::EPSILON);
//! ```

use std::f64::consts::FRAC_2_PI;

/// Beyond this |x| the three-part reduction loses accuracy: use `f64::sin_cos`.
const REDUCTION_LIMIT: f64 = 1_048_576.0;
/// 1.5 · 2⁵²: adding it rounds to an integer held in the low mantissa bits.
const ROUNDING_MAGIC: f64 = 6_755_399_441_055_744.0;
// π/2 split in three parts with 33 + 33 + 53 significant bits (fdlibm's pio2_1, pio2_2, pio2_3).
const PIO2_1: f64 = 1.570_796_326_734_125_6e0;
const PIO2_2: f64 = 6.077_100_506_303_966e-11;
const PIO2_3: f64 = 2.022_266_248_795_950_6e-21;
// fdlibm __kernel_sin and __kernel_cos coefficients.
const S1: f64 = -1.666_666_666_666_663_2e-1;
const S2: f64 = 8.333_333_333_322_49e-3;
const S3: f64 = -1.984_126_982_985_795e-4;
const S4: f64 = 2.755_731_370_707_006_8e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;
const C1: f64 = 4.166_666_666_666_66e-2;
const C2: f64 = -1.388_888_888_887_411e-3;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// `(sin x, cos x)` without branches, valid for |x| < 2²⁰ (callers fall back beyond).
#[inline(always)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let shifted = x * FRAC_2_PI + ROUNDING_MAGIC;
    let quadrant = shifted.to_bits();
    let k = shifted - ROUNDING_MAGIC;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let sin_r = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let cos_r = (1.0 - 0.5 * z) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    // Quadrant k mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
    let swap = quadrant & 1 == 1;
    let (s, c) = if swap { (cos_r, sin_r) } else { (sin_r, cos_r) };
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(s.to_bits() ^ sin_sign),
        f64::from_bits(c.to_bits() ^ cos_sign),
    )
}

/// `(sin x, cos x)`; bit-identical to one lane of [`sin_cos_lanes`].
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < REDUCTION_LIMIT {
        sin_cos_reduced(x)
    } else {
        x.sin_cos()
    }
}

/// `sin_cos` of every lane, vectorised; same results as [`sin_cos`] lane by lane.
#[inline(always)]
pub fn sin_cos_lanes<const L: usize>(x: &[f64; L], s: &mut [f64; L], c: &mut [f64; L]) {
    for l in 0..L {
        (s[l], c[l]) = sin_cos_reduced(x[l]);
    }
    for l in 0..L {
        if x[l].abs() >= REDUCTION_LIMIT {
            (s[l], c[l]) = x[l].sin_cos();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_standard_library_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            worst = worst.max((s - es).abs()).max((c - ec).abs());
            x += 0.000_731;
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst error {worst:e}");
        for x in [0.0, -0.0, 1e-300, 1e5, -3e5, 1e7, 1e300] {
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            assert!((s - es).abs() < 1e-9 && (c - ec).abs() < 1e-9, "x = {x}");
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }

    #[test]
    fn lanes_equal_scalar_bit_for_bit() {
        let x: [f64; 8] = [0.3, -1.7, 2.5, 1e6, -1e7, 0.0, 3.1, -0.785];
        let (mut s, mut c) = ([0.0; 8], [0.0; 8]);
        sin_cos_lanes(&x, &mut s, &mut c);
        for l in 0..8 {
            assert_eq!((s[l], c[l]), sin_cos(x[l]));
        }
    }
}
