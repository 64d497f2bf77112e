//! One-dimensional cardinal bases (Lagrange and trigonometric) with first and second derivatives.
//!
//! Both bases have the same product form `lᵢ(s) = cᵢ · Π_{k≠i} g(s − a_k)` with `g(x) = x`
//! (Lagrange) or `g(x) = sin(x/2)` (trigonometric: a product of `2p` half-angle sines is a
//! trigonometric polynomial of degree `p`, Gauss's formula). Values and derivatives come from
//! prefix/suffix products of `(f, f′, f″)` triples, so the cost is `O(q)` per axis and the result
//! is exact on grid lines (no division by `s − a_k`).

use crate::AxisKind;

/// A value with its first two derivatives, multiplied by the Leibniz rule.
#[derive(Clone, Copy)]
struct Jet(f64, f64, f64);

impl Jet {
    const ONE: Jet = Jet(1.0, 0.0, 0.0);
    #[inline]
    fn mul(self, b: Jet) -> Jet {
        Jet(
            self.0 * b.0,
            self.1 * b.0 + self.0 * b.1,
            self.2 * b.0 + 2.0 * self.1 * b.1 + self.0 * b.2,
        )
    }
}

#[inline]
fn factor(kind: AxisKind, x: f64) -> Jet {
    match kind {
        AxisKind::Equidistant | AxisKind::Chebyshev => Jet(x, 1.0, 0.0),
        AxisKind::Trigonometric => {
            let (sn, cs) = (0.5 * x).sin_cos();
            Jet(sn, 0.5 * cs, -0.25 * sn)
        }
    }
}

/// `cᵢ = 1 / Π_{k≠i} g(aᵢ − a_k)` for every node.
pub(crate) fn denominators(kind: AxisKind, coords: &[f64]) -> Vec<f64> {
    (0..coords.len())
        .map(|i| {
            let p: f64 = (0..coords.len())
                .filter(|&k| k != i)
                .map(|k| factor(kind, coords[i] - coords[k]).0)
                .product();
            1.0 / p
        })
        .collect()
}

/// Basis values at `s` into `l` (length `q`).
#[inline]
pub(crate) fn values(kind: AxisKind, coords: &[f64], denoms: &[f64], s: f64, l: &mut [f64]) {
    let q = coords.len();
    debug_assert_eq!(l.len(), q);
    // prefix products into l, then multiply by running suffix products.
    let mut p = 1.0;
    for k in 0..q {
        l[k] = p;
        p *= factor(kind, s - coords[k]).0;
    }
    let mut suf = 1.0;
    for k in (0..q).rev() {
        l[k] *= suf * denoms[k];
        suf *= factor(kind, s - coords[k]).0;
    }
}

/// Basis values and derivatives at `s`: `l`, `l′` into `d1`, `l″` into `d2` (each length `q`).
pub(crate) fn jets(
    kind: AxisKind,
    coords: &[f64],
    denoms: &[f64],
    s: f64,
    l: &mut [f64],
    d1: &mut [f64],
    d2: &mut [f64],
) {
    let q = coords.len();
    debug_assert!(l.len() == q && d1.len() == q && d2.len() == q);
    let mut p = Jet::ONE;
    for k in 0..q {
        (l[k], d1[k], d2[k]) = (p.0, p.1, p.2);
        p = p.mul(factor(kind, s - coords[k]));
    }
    let mut suf = Jet::ONE;
    for k in (0..q).rev() {
        let r = Jet(l[k], d1[k], d2[k]).mul(suf);
        let c = denoms[k];
        (l[k], d1[k], d2[k]) = (c * r.0, c * r.1, c * r.2);
        suf = suf.mul(factor(kind, s - coords[k]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagrange_is_cardinal_and_sums_to_one() {
        let a = [-1.0, -0.2, 0.5, 2.0];
        let c = denominators(AxisKind::Equidistant, &a);
        let mut l = [0.0; 4];
        for (i, &x) in a.iter().enumerate() {
            values(AxisKind::Equidistant, &a, &c, x, &mut l);
            for (k, &v) in l.iter().enumerate() {
                assert!((v - if k == i { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        values(AxisKind::Equidistant, &a, &c, 0.123, &mut l);
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn jets_match_finite_differences() {
        for kind in [AxisKind::Equidistant, AxisKind::Trigonometric] {
            let a = [-0.7, -0.1, 0.3, 0.6, 1.1];
            let c = denominators(kind, &a);
            let (mut l, mut d1, mut d2) = ([0.0; 5], [0.0; 5], [0.0; 5]);
            let (mut lp, mut lm) = ([0.0; 5], [0.0; 5]);
            let (mut j1, mut j2) = ([0.0; 5], [0.0; 5]);
            for &s in &[-0.1, 0.2, 0.45, 1.3] {
                let h = 1e-4;
                jets(kind, &a, &c, s, &mut l, &mut d1, &mut d2);
                jets(kind, &a, &c, s + h, &mut lp, &mut j1, &mut j2);
                let d1p = j1;
                jets(kind, &a, &c, s - h, &mut lm, &mut j1, &mut j2);
                for k in 0..5 {
                    let fd = (lp[k] - lm[k]) / (2.0 * h);
                    assert!((fd - d1[k]).abs() < 1e-6, "{kind:?} d1");
                    let fd2 = (d1p[k] - j1[k]) / (2.0 * h);
                    assert!((fd2 - d2[k]).abs() < 1e-5, "{kind:?} d2");
                }
                let mut v = [0.0; 5];
                values(kind, &a, &c, s, &mut v);
                for k in 0..5 {
                    assert!((v[k] - l[k]).abs() < 1e-15);
                }
            }
        }
    }
}
