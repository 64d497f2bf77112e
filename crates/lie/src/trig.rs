//! A branch-free `sin_cos` written once over [`pulp::Simd`], so one function serves a single
//! argument and every vector width: Cody–Waite reduction by π/2 and fdlibm's minimax kernels on
//! [−π/4, π/4] (error ≤ 2 ulp of 1 for |x| < 2²⁰; larger arguments, infinities and NaN fall
//! back to the standard library, lane by lane).
//!
//! The forward-kinematics kernel (`kinedec_chain::batch`, which `kinedec-dh` uses too) evaluates
//! one `sin_cos` per revolute joint and configuration, and it is most of that kernel's work;
//! `f64::sin_cos` is a libm call that cannot be vectorised. [`sin_cos_simd`] is plain
//! arithmetic in pulp's operations, in the same order for every width, with fused
//! multiply-adds (`a·b + c` rounded once: the reduction and both Horner polynomials are chains
//! of them). A fused multiply-add is exact arithmetic followed by one IEEE rounding wherever it
//! runs — a hardware instruction on AVX2 and AVX-512, `f64::mul_add` on one lane — so the
//! AVX-512, AVX2 and baseline instantiations agree bit for bit, lane by lane, with [`sin_cos`]
//! (the one-lane instantiation, `pulp::Scalar`). Fusing halves the instruction count of the
//! polynomials against separate multiplies and adds.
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

/// The IEEE sign bit of an `f64`.
const SIGN_BIT: u64 = 1 << 63;

/// `(sin x, cos x)` of every lane of `x`, for any pulp instruction set: the reduced-range
/// kernel on all lanes, then the standard library on the (rare) lanes with |x| ≥ 2²⁰ or a
/// non-finite value. Every instantiation gives the same bits lane by lane.
///
/// ```
/// use kinedec_lie::trig::{sin_cos, sin_cos_simd};
/// let (s, c) = sin_cos_simd(pulp::Scalar::new(), 1.25);
/// assert_eq!((s, c), sin_cos(1.25));
/// ```
#[inline(always)]
pub fn sin_cos_simd<S: pulp::Simd>(simd: S, x: S::f64s) -> (S::f64s, S::f64s) {
    let (s, c) = sin_cos_reduced(simd, x);
    // `!(|x| < limit)` so that NaN, like a large argument, takes the standard library.
    let beyond =
        simd.not_m64s(simd.less_than_f64s(simd.abs_f64s(x), simd.splat_f64s(REDUCTION_LIMIT)));
    if simd.first_true_m64s(beyond) < S::F64_LANES {
        sin_cos_beyond_limit::<S>(x, s, c)
    } else {
        (s, c)
    }
}

/// Replaces the lanes of `(s, c)` whose |x| is not below the reduction limit with
/// `f64::sin_cos`. Inlined, over lane arrays the optimiser keeps in registers, with only the
/// scalar call out of line: a vector function of its own took and returned `(s, c)` through
/// the stack, which cost every call a store and a reload (seen in `perf annotate` of batch
/// FK), large argument or not.
#[inline(always)]
fn sin_cos_beyond_limit<S: pulp::Simd>(x: S::f64s, s: S::f64s, c: S::f64s) -> (S::f64s, S::f64s) {
    let mut lanes: [[f64; 8]; 3] = [[0.0; 8]; 3];
    for (dst, v) in lanes.iter_mut().zip([x, s, c]) {
        dst[..S::F64_LANES].copy_from_slice(pulp::bytemuck::cast_slice(std::slice::from_ref(&v)));
    }
    let [xs, mut ss, mut cs] = lanes;
    for l in 0..S::F64_LANES {
        // Not below the limit: large, infinite or NaN.
        if xs[l].abs().partial_cmp(&REDUCTION_LIMIT) != Some(std::cmp::Ordering::Less) {
            (ss[l], cs[l]) = std_sin_cos(xs[l]);
        }
    }
    (
        pulp::bytemuck::pod_read_unaligned(pulp::bytemuck::cast_slice(&ss[..S::F64_LANES])),
        pulp::bytemuck::pod_read_unaligned(pulp::bytemuck::cast_slice(&cs[..S::F64_LANES])),
    )
}

/// `f64::sin_cos`, out of line and cold (large, infinite or NaN arguments only).
#[cold]
#[inline(never)]
fn std_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// `(sin x, cos x)` without branches, valid for |x| < 2²⁰ (the caller falls back beyond).
#[inline(always)]
fn sin_cos_reduced<S: pulp::Simd>(simd: S, x: S::f64s) -> (S::f64s, S::f64s) {
    let k = |v: f64| simd.splat_f64s(v);
    let mul = |a, b| simd.mul_f64s(a, b);
    // `a·b + c` with one rounding (hardware FMA on the wide paths, `f64::mul_add` on one lane).
    let fma = |a, b, c| simd.mul_add_f64s(a, b, c);
    let shifted = fma(x, k(FRAC_2_PI), k(ROUNDING_MAGIC));
    // The integer k = round(x·2/π) sits in the low mantissa bits of `shifted`.
    let quadrant = simd.transmute_u64s_f64s(shifted);
    let n = simd.sub_f64s(shifted, k(ROUNDING_MAGIC));
    let r = fma(n, k(-PIO2_3), fma(n, k(-PIO2_2), fma(n, k(-PIO2_1), x)));
    let z = mul(r, r);
    let horner = |c: [f64; 6]| {
        let mut acc = k(c[5]);
        for &ci in c[..5].iter().rev() {
            acc = fma(acc, z, k(ci));
        }
        acc
    };
    let sin_r = fma(mul(r, z), horner([S1, S2, S3, S4, S5, S6]), r);
    let cos_r = fma(
        mul(z, z),
        horner([C1, C2, C3, C4, C5, C6]),
        fma(k(-0.5), z, k(1.0)),
    );
    // Quadrant k mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
    let bit = |v: S::u64s, m: u64| {
        let m = simd.splat_u64s(m);
        simd.equal_u64s(simd.and_u64s(v, m), m)
    };
    let swap = bit(quadrant, 1);
    let (s, c) = (
        simd.select_f64s(swap, cos_r, sin_r),
        simd.select_f64s(swap, sin_r, cos_r),
    );
    let sign_if = |negate, v| {
        let sign = simd.select_u64s(negate, simd.splat_u64s(SIGN_BIT), simd.splat_u64s(0));
        simd.transmute_f64s_u64s(simd.xor_u64s(simd.transmute_u64s_f64s(v), sign))
    };
    let one = simd.splat_u64s(1);
    (
        sign_if(bit(quadrant, 2), s),
        sign_if(bit(simd.add_u64s(quadrant, one), 2), c),
    )
}

/// `(sin x, cos x)`: [`sin_cos_simd`] on one lane (`pulp::Scalar`), compiled for the best
/// instruction set this CPU has (so that its fused multiply-adds are single instructions; a
/// baseline x86-64 build would otherwise call libm's `fma`). Bit-identical to every lane of
/// every [`sin_cos_simd`] instantiation.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    pulp::Arch::new().dispatch(OneLane(x))
}

/// [`sin_cos`]'s operation: the one-lane kernel inside pulp's dispatch.
struct OneLane(f64);

impl pulp::WithSimd for OneLane {
    type Output = (f64, f64);
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> (f64, f64) {
        sin_cos_simd(pulp::Scalar::new(), self.0)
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

    /// `sin_cos_simd` over `xs`, a vector at a time, on instruction set `S`.
    struct OverSlice<'a> {
        xs: &'a [f64],
        out: &'a mut Vec<(f64, f64)>,
    }

    impl pulp::WithSimd for OverSlice<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, simd: S) {
            let (vectors, rest) = pulp::as_arrays::<8, f64>(self.xs);
            assert!(rest.is_empty() && S::F64_LANES <= 8);
            for chunk in vectors.iter().flat_map(|v| v.chunks_exact(S::F64_LANES)) {
                let x = simd.partial_load_f64s(chunk);
                let (s, c) = sin_cos_simd(simd, x);
                let (mut sl, mut cl) = ([0.0; 8], [0.0; 8]);
                simd.partial_store_f64s(&mut sl[..S::F64_LANES], s);
                simd.partial_store_f64s(&mut cl[..S::F64_LANES], c);
                self.out
                    .extend(sl.iter().zip(&cl).take(S::F64_LANES).map(|(&s, &c)| (s, c)));
            }
        }
    }

    /// Runs `sin_cos_simd` on every instruction set this CPU has (baseline always; AVX2 and
    /// AVX-512 where present) and returns each set's name and results.
    fn on_available_sets(xs: &[f64]) -> Vec<(&'static str, Vec<(f64, f64)>)> {
        let mut runs = Vec::new();
        let mut run = |name, f: &dyn Fn(OverSlice<'_>)| {
            let mut out = Vec::new();
            f(OverSlice { xs, out: &mut out });
            runs.push((name, out));
        };
        run("baseline", &|op| {
            pulp::Simd::vectorize(pulp::Scalar::new(), op)
        });
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(simd) = pulp::x86::V3::try_new() {
                run("avx2", &|op| pulp::Simd::vectorize(simd, op));
            }
            if let Some(simd) = pulp::x86::V4::try_new() {
                run("avx512", &|op| pulp::Simd::vectorize(simd, op));
            }
        }
        run("dispatched", &|op| pulp::Arch::new().dispatch(op));
        runs
    }

    #[test]
    fn every_available_instruction_set_equals_the_scalar_bit_for_bit() {
        // Random arguments over several ranges, quadrant boundaries, and the lanes that fall
        // back to the standard library, mixed into the same vectors as ordinary ones.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut xs: Vec<f64> = Vec::new();
        for scale in [1.0, 4.0, 40.0, 1e4, 1e6] {
            xs.extend((0..4000).map(|_| scale * (2.0 * uniform() - 1.0)));
        }
        for k in -20..=20 {
            let edge = f64::from(k) * std::f64::consts::FRAC_PI_4;
            xs.extend([edge, edge.next_up(), edge.next_down()]);
        }
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            REDUCTION_LIMIT,
            -REDUCTION_LIMIT,
            1e7,
            -1e300,
        ]);
        xs.extend([f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
        xs.resize(xs.len().next_multiple_of(8), 0.5);
        let expect: Vec<(u64, u64)> = xs
            .iter()
            .map(|&x| {
                let (s, c) = sin_cos(x);
                (s.to_bits(), c.to_bits())
            })
            .collect();
        let runs = on_available_sets(&xs);
        assert!(runs.len() >= 2, "at least baseline and the dispatched set");
        for (name, got) in runs {
            assert_eq!(got.len(), xs.len(), "{name}");
            for ((x, e), (s, c)) in xs.iter().zip(&expect).zip(got) {
                assert_eq!((s.to_bits(), c.to_bits()), *e, "{name} at x = {x:e}");
            }
        }
    }
}
