//! Online rules, best-match search, L-PSOM continuity, persistence and input validation.

use kinedec_psom::{
    Axis, BestMatchOptions, BestMatchQuery, Component, Grid, Psom, PsomError, SearchBounds,
};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(9)
}

fn random_map(grid: Grid, m: usize) -> Psom {
    let mut r = rng();
    let v = (0..grid.len() * m)
        .map(|_| r.random_range(-1.0..1.0))
        .collect();
    Psom::from_values(grid, m, v).expect("map")
}

fn grid3() -> Grid {
    Grid::new(vec![
        Axis::equidistant(-1.0, 1.0, 4),
        Axis::chebyshev(-0.5, 0.5, 3),
        Axis::trigonometric(-1.0, 1.0, 3),
    ])
    .expect("grid")
}

#[test]
fn nlms_with_rate_one_is_exact_at_the_point_and_half_rate_halves_the_error() {
    let mut psom = random_map(grid3(), 3);
    let s = [0.37, -0.11, 0.52];
    let target = [0.5, -2.0, 3.0];
    let mut before = [0.0; 3];
    psom.eval(&s, &mut before).expect("eval");
    let mut half = psom.clone();
    psom.update_nlms(&s, &target, 1.0).expect("update");
    let mut out = [0.0; 3];
    psom.eval(&s, &mut out).expect("eval");
    for k in 0..3 {
        assert!((out[k] - target[k]).abs() < 1e-12, "{out:?}");
    }
    half.update_nlms(&s, &target, 0.5).expect("update");
    half.eval(&s, &mut out).expect("eval");
    for k in 0..3 {
        let want = before[k] + 0.5 * (target[k] - before[k]);
        assert!((out[k] - want).abs() < 1e-12);
    }
}

#[test]
fn walter_rule_moves_the_output_by_rate_times_basis_norm() {
    let mut psom = random_map(grid3(), 2);
    let s = [0.2, 0.1, -0.3];
    let target = [1.0, -1.0];
    let mut before = [0.0; 2];
    psom.eval(&s, &mut before).expect("eval");
    let h2 = psom.basis_norm_sq(&s).expect("norm");
    assert!(
        h2 > 0.0 && h2 <= 1.0 + 1e-12,
        "inside the grid Σ H² ≤ 1 here: {h2}"
    );
    psom.update_walter(&s, &target, 0.7).expect("update");
    let mut out = [0.0; 2];
    psom.eval(&s, &mut out).expect("eval");
    for k in 0..2 {
        let want = before[k] + 0.7 * h2 * (target[k] - before[k]);
        assert!((out[k] - want).abs() < 1e-12);
    }
    // Repeated NLMS at rate 0.5 converges geometrically.
    for _ in 0..60 {
        psom.update_nlms(&s, &target, 0.5).expect("update");
    }
    psom.eval(&s, &mut out).expect("eval");
    assert!((out[0] - 1.0).abs() < 1e-12 && (out[1] + 1.0).abs() < 1e-12);
}

#[test]
fn bad_rates_are_rejected() {
    let mut psom = random_map(grid3(), 1);
    let s = [0.0; 3];
    for rate in [0.0, -1.0, f64::NAN, f64::INFINITY, 2.0] {
        assert!(matches!(
            psom.update_nlms(&s, &[1.0], rate),
            Err(PsomError::BadRate { .. })
        ));
    }
    for rate in [0.0, -0.5, f64::NAN] {
        assert!(matches!(
            psom.update_walter(&s, &[1.0], rate),
            Err(PsomError::BadRate { .. })
        ));
    }
    assert!(psom.update_nlms(&s, &[f64::NAN], 1.0).is_err());
    assert!(psom.update_nlms(&s, &[1.0, 2.0], 1.0).is_err());
}

/// A smooth, locally invertible 3-D → 3-D map represented exactly by the grid below.
fn forward(s: &[f64]) -> [f64; 3] {
    [
        s[0] + 0.3 * s[1] * s[1],
        s[1] - 0.2 * s[0] * s[2].sin(),
        s[2].sin() + 0.1 * s[0] + 0.2 * s[2].cos(),
    ]
}

fn exact_map() -> Psom {
    let g = Grid::new(vec![
        Axis::equidistant(-1.0, 1.0, 3),
        Axis::equidistant(-1.0, 1.0, 3),
        Axis::trigonometric(-1.0, 1.0, 3),
    ])
    .expect("grid");
    Psom::from_fn(g, 3, |s, o| o.copy_from_slice(&forward(s))).expect("map")
}

#[test]
fn best_match_inverts_a_forward_output_on_a_3d_map() {
    let psom = exact_map();
    let mut r = rng();
    for _ in 0..20 {
        let s: Vec<f64> = (0..3).map(|_| r.random_range(-0.9..0.9)).collect();
        let x = forward(&s);
        let q = BestMatchQuery::new().outputs(&x, 1.0);
        let opts = BestMatchOptions::default().with_starts(3);
        let m = psom.best_match(&q, &opts).expect("search");
        for j in 0..3 {
            assert!((m.input[j] - s[j]).abs() < 1e-7, "{:?} vs {s:?}", m.input);
            assert!((m.output[j] - x[j]).abs() < 1e-9);
        }
        assert!(m.residual < 1e-16 && m.converged && m.iterations <= 100);
    }
}

#[test]
fn best_match_as_forward_map_and_mixed_completion() {
    let psom = exact_map();
    let s = [0.4, -0.6, 0.25];
    let m = psom
        .best_match(
            &BestMatchQuery::new().inputs(&s, 1.0),
            &BestMatchOptions::default(),
        )
        .expect("search");
    let mut want = [0.0; 3];
    psom.eval(&s, &mut want).expect("eval");
    for j in 0..3 {
        assert!((m.input[j] - s[j]).abs() < 1e-9 && (m.output[j] - want[j]).abs() < 1e-9);
    }
    // Mixed: inputs 0 and 2 given, output 1 given → completes s1 and outputs 0, 2.
    let x = forward(&s);
    let q = BestMatchQuery::new()
        .input(0, s[0], 1.0)
        .input(2, s[2], 1.0)
        .output(1, x[1], 1.0);
    let m = psom
        .best_match(&q, &BestMatchOptions::default())
        .expect("search");
    assert!((m.input[1] - s[1]).abs() < 1e-7, "{:?}", m.input);
    assert!((m.output[0] - x[0]).abs() < 1e-7 && (m.output[2] - x[2]).abs() < 1e-7);
    // Bounds are respected.
    let far = BestMatchQuery::new().input(0, 5.0, 1.0);
    let opts = BestMatchOptions::default().with_bounds(SearchBounds::Custom(vec![
        (-0.5, 0.5),
        (-1.0, 1.0),
        (-1.0, 1.0),
    ]));
    let m = psom.best_match(&far, &opts).expect("search");
    assert!((m.input[0] - 0.5).abs() < 1e-12);
}

#[test]
fn best_match_rejects_bad_queries() {
    let psom = exact_map();
    let o = BestMatchOptions::default();
    assert!(matches!(
        psom.best_match(&BestMatchQuery::new(), &o),
        Err(PsomError::EmptyQuery)
    ));
    let q = BestMatchQuery::new().output(3, 1.0, 1.0);
    assert!(matches!(
        psom.best_match(&q, &o),
        Err(PsomError::ComponentOutOfRange { .. })
    ));
    let q = BestMatchQuery {
        components: vec![(Component::Input(0), 1.0, -1.0)],
    };
    assert!(matches!(
        psom.best_match(&q, &o),
        Err(PsomError::BadWeight { .. })
    ));
    let q = BestMatchQuery::new().input(1, f64::NAN, 1.0);
    assert!(psom.best_match(&q, &o).is_err());
    let q = BestMatchQuery::new().input(1, 0.0, 1.0);
    let bad = o.clone().with_starts(0);
    assert!(psom.best_match(&q, &bad).is_err());
    let bad = o.with_bounds(SearchBounds::Custom(vec![(1.0, 0.0); 3]));
    assert!(matches!(
        psom.best_match(&q, &bad),
        Err(PsomError::BadBounds { .. })
    ));
}

#[test]
fn local_psom_with_even_window_is_continuous_across_cells() {
    let g = Grid::new(vec![
        Axis::equidistant(-1.0, 1.0, 7),
        Axis::chebyshev(0.0, 1.0, 6),
    ])
    .expect("grid");
    let psom = random_map(g.clone(), 2);
    let eps = 1e-9;
    for m in [2usize, 4] {
        let mut max_jump: f64 = 0.0;
        for j in 0..2 {
            for &c in g.axis_nodes(j).expect("axis") {
                let mut a = vec![0.13, 0.41];
                a[j] = c - eps;
                let mut b = a.clone();
                b[j] = c + eps;
                let (mut oa, mut ob) = ([0.0; 2], [0.0; 2]);
                psom.eval_local(&a, m, &mut oa).expect("local");
                psom.eval_local(&b, m, &mut ob).expect("local");
                for k in 0..2 {
                    max_jump = max_jump.max((oa[k] - ob[k]).abs());
                }
            }
        }
        assert!(max_jump < 1e-6, "m = {m}: jump {max_jump}");
    }
    // Odd windows jump at mid-cell.
    let (mut oa, mut ob) = ([0.0; 2], [0.0; 2]);
    let mid = 0.5 * (g.axis_nodes(0).expect("a")[2] + g.axis_nodes(0).expect("a")[3]);
    psom.eval_local(&[mid - eps, 0.41], 3, &mut oa)
        .expect("local");
    psom.eval_local(&[mid + eps, 0.41], 3, &mut ob)
        .expect("local");
    assert!((oa[0] - ob[0]).abs() + (oa[1] - ob[1]).abs() > 1e-4);
    // L-PSOM reproduces nodes, and a full window equals the global map.
    let mut full = [0.0; 2];
    let s = [0.33, 0.77];
    psom.eval(&s, &mut full).expect("eval");
    psom.eval_local(&s, 7, &mut oa).expect("local");
    assert!((full[0] - oa[0]).abs() < 1e-12 && (full[1] - oa[1]).abs() < 1e-12);
    let node = g.node(17).expect("node");
    psom.eval_local(&node, 2, &mut oa).expect("local");
    let w = psom.node_weights(17).expect("w");
    assert!((oa[0] - w[0]).abs() < 1e-12 && (oa[1] - w[1]).abs() < 1e-12);
    // Local Jacobian matches finite differences inside a cell.
    let (mut v, mut jac) = ([0.0; 2], [0.0; 4]);
    psom.jacobian_local(&s, 4, &mut v, &mut jac).expect("jac");
    let h = 1e-6;
    for d in 0..2 {
        let (mut sp, mut sm) = (s, s);
        sp[d] += h;
        sm[d] -= h;
        let (mut fp, mut fm) = ([0.0; 2], [0.0; 2]);
        psom.eval_local(&sp, 4, &mut fp).expect("local");
        psom.eval_local(&sm, 4, &mut fm).expect("local");
        for k in 0..2 {
            assert!(((fp[k] - fm[k]) / (2.0 * h) - jac[k * 2 + d]).abs() < 1e-5);
        }
    }
    assert!(matches!(
        psom.eval_local(&s, 0, &mut oa),
        Err(PsomError::BadWindow { m: 0 })
    ));
}

#[test]
fn save_and_load_give_identical_outputs() {
    let psom = random_map(grid3(), 4);
    let json = psom.to_json().expect("json");
    let from_json = Psom::from_json(&json).expect("load json");
    let bytes = psom.to_bytes();
    assert_eq!(bytes.len(), 24 + 25 * 3 + 8 + 8 * psom.weights().len());
    let from_bin = Psom::from_bytes(&bytes).expect("load binary");
    assert_eq!(from_json, psom);
    assert_eq!(from_bin, psom);
    let mut r = rng();
    for _ in 0..20 {
        let s: Vec<f64> = (0..3).map(|_| r.random_range(-1.0..1.0)).collect();
        let (mut a, mut b, mut c) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        psom.eval(&s, &mut a).expect("eval");
        from_json.eval(&s, &mut b).expect("eval");
        from_bin.eval(&s, &mut c).expect("eval");
        assert_eq!(a, b);
        assert_eq!(a, c);
    }
}

#[test]
fn malformed_files_are_rejected() {
    let psom = random_map(grid3(), 2);
    let bytes = psom.to_bytes();
    assert!(Psom::from_bytes(&bytes[..bytes.len() - 1]).is_err());
    assert!(Psom::from_bytes(&bytes[..10]).is_err());
    assert!(Psom::from_bytes(&[]).is_err());
    let mut huge = bytes.clone();
    huge[24 + 5] = 0x40; // first axis claims 2^40 nodes
    assert!(Psom::from_bytes(&huge).is_err());
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert!(Psom::from_bytes(&bad).is_err());
    let mut nan = bytes.clone();
    let n = nan.len();
    nan[n - 8..].copy_from_slice(&f64::NAN.to_le_bytes());
    assert!(matches!(
        Psom::from_bytes(&nan),
        Err(PsomError::NonFinite { .. })
    ));
    let mut kind = bytes.clone();
    kind[24] = 7; // first axis kind code
    assert!(Psom::from_bytes(&kind).is_err());
    let mut even_trig = bytes;
    even_trig[24 + 2 * 25 + 1] = 4; // third axis (trigonometric) gets 4 nodes
    assert!(Psom::from_bytes(&even_trig).is_err());

    let json = psom.to_json().expect("json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("parse");
    let mut short = v.clone();
    short["weights"].as_array_mut().expect("array").pop();
    assert!(matches!(
        Psom::from_json(&short.to_string()),
        Err(PsomError::Json(_))
    ));
    let mut null = v.clone();
    null["weights"][0] = serde_json::Value::Null; // what serde_json writes for NaN
    assert!(Psom::from_json(&null.to_string()).is_err());
    let mut range = v;
    range["grid"]["axes"][0]["hi"] = serde_json::json!(-5.0);
    let err = Psom::from_json(&range.to_string()).expect_err("bad range");
    assert!(err.to_string().contains("range"), "{err}");
    assert!(Psom::from_json("{").is_err());
}

#[test]
fn bad_inputs_give_errors() {
    use PsomError::*;
    assert!(matches!(Grid::new(vec![]), Err(EmptyGrid)));
    assert!(matches!(
        Grid::new(vec![Axis::equidistant(0.0, 1.0, 0)]),
        Err(ZeroNodes { axis: 0 })
    ));
    assert!(matches!(
        Grid::new(vec![
            Axis::equidistant(0.0, 1.0, 2),
            Axis::equidistant(1.0, 1.0, 2)
        ]),
        Err(BadRange { axis: 1, .. })
    ));
    assert!(Grid::new(vec![Axis::equidistant(f64::NAN, 1.0, 2)]).is_err());
    assert!(matches!(
        Grid::new(vec![Axis::trigonometric(0.0, 1.0, 4)]),
        Err(TrigEvenNodes { axis: 0, nodes: 4 })
    ));
    assert!(matches!(
        Grid::new(vec![Axis::trigonometric(-3.2, 3.2, 3)]),
        Err(TrigRangeTooWide { .. })
    ));
    assert!(matches!(
        Grid::new(vec![Axis::equidistant(0.0, 1.0, 4096); 8]),
        Err(GridTooLarge { .. })
    ));
    assert!(matches!(
        Grid::new(vec![Axis::equidistant(0.0, 1.0, usize::MAX)]),
        Err(TooManyNodes { axis: 0, .. })
    ));
    let g = grid3();
    assert!(matches!(
        Psom::from_values(g.clone(), 0, vec![]),
        Err(ZeroOutputs)
    ));
    assert!(matches!(
        Psom::from_values(g.clone(), 2, vec![0.0; 3]),
        Err(LengthMismatch {
            expected: 72,
            got: 3,
            ..
        })
    ));
    let mut v = vec![0.0; 72];
    v[5] = f64::INFINITY;
    assert!(matches!(
        Psom::from_values(g.clone(), 2, v),
        Err(NonFinite { index: 5, .. })
    ));
    assert!(Psom::from_fn(g.clone(), 1, |_, o| o[0] = f64::NAN).is_err());
    let psom = random_map(g.clone(), 2);
    let mut out = [0.0; 2];
    assert!(matches!(
        psom.eval(&[0.0; 2], &mut out),
        Err(LengthMismatch { .. })
    ));
    assert!(matches!(
        psom.eval(&[0.0, f64::NAN, 0.0], &mut out),
        Err(NonFinite { index: 1, .. })
    ));
    assert!(psom.eval(&[0.0; 3], &mut [0.0; 3]).is_err());
    assert!(psom.jacobian(&[0.0; 3], &mut out, &mut [0.0; 5]).is_err());
    assert!(
        psom.hessian(&[0.0; 3], &mut out, &mut [0.0; 6], &mut [0.0; 17])
            .is_err()
    );
    assert!(psom.eval_batch(&[0.0; 4], &mut [0.0; 2]).is_err());
    assert!(psom.eval_batch(&[0.0; 6], &mut [0.0; 2]).is_err());
    assert!(
        psom.eval_batch(&[0.0, 0.0, f64::NAN], &mut [0.0; 2])
            .is_err()
    );
    assert!(psom.eval_batch(&[], &mut []).is_ok());
    assert!(matches!(
        g.node(72 / 2),
        Err(NodeOutOfRange { index: 36, len: 36 })
    ));
    assert!(g.flat_index(&[0, 0, 3]).is_err());
    // Points outside the grid extrapolate (allowed).
    assert!(psom.eval(&[3.0, -2.0, 1.5], &mut out).is_ok());
    // Messages carry the values.
    let e = Grid::new(vec![Axis::equidistant(2.0, 1.0, 3)]).expect_err("bad");
    assert_eq!(
        e.to_string(),
        "axis 0 has range [2, 1]; need finite lo < hi"
    );
}
