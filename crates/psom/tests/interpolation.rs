//! Interpolation laws: node reproduction, partition of unity, exact polynomial and trigonometric
//! reproduction, derivatives against finite differences, batch = single, C-PSOM vs Runge.

use kinedec_psom::{Axis, AxisKind, BatchWorkspace, Grid, Psom, Workspace};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(42)
}

/// A mixed grid exercising every kind and `q = 1`.
fn mixed_grid() -> Grid {
    Grid::new(vec![
        Axis::equidistant(-1.0, 1.0, 4),
        Axis::chebyshev(0.0, 2.0, 3),
        Axis::equidistant(0.5, 1.5, 1),
        Axis::trigonometric(-1.2, 0.9, 5),
    ])
    .expect("valid grid")
}

fn random_map(grid: Grid, m: usize) -> Psom {
    let mut r = rng();
    let v = (0..grid.len() * m)
        .map(|_| r.random_range(-2.0..2.0))
        .collect();
    Psom::from_values(grid, m, v).expect("valid map")
}

fn random_point(grid: &Grid, r: &mut Xoshiro256PlusPlus, margin: f64) -> Vec<f64> {
    grid.axes()
        .iter()
        .map(|a| {
            let w = a.hi - a.lo;
            r.random_range(a.lo - margin * w..a.hi + margin * w)
        })
        .collect()
}

#[test]
fn reproduces_every_node_value() {
    let psom = random_map(mixed_grid(), 3);
    let mut out = [0.0; 3];
    for (i, node) in psom.grid().nodes().enumerate() {
        psom.eval(&node, &mut out).expect("eval");
        let w = psom.node_weights(i).expect("node");
        for k in 0..3 {
            assert!((out[k] - w[k]).abs() < 1e-12, "node {i}: {out:?} vs {w:?}");
        }
    }
}

#[test]
fn node_order_is_first_dimension_slowest() {
    let g = mixed_grid();
    let all = g.all_nodes();
    let shape = g.shape();
    for (i, node) in g.nodes().enumerate() {
        assert_eq!(&all[i * 4..i * 4 + 4], &node[..]);
        let mi = g.multi_index(i).expect("index");
        assert_eq!(g.flat_index(&mi).expect("flat"), i);
        for j in 0..4 {
            assert_eq!(node[j], g.axis_nodes(j).expect("axis")[mi[j]]);
        }
    }
    // Last dimension fastest.
    assert_eq!(g.multi_index(1).expect("index"), vec![0, 0, 0, 1]);
    assert_eq!(g.multi_index(shape[3]).expect("index"), vec![0, 1, 0, 0]);
    // Placement rules.
    assert_eq!(g.axis_nodes(2).expect("axis"), &[1.0]);
    let c = g.axis_nodes(1).expect("axis");
    let want: Vec<f64> = (1..=3)
        .map(|i| 1.0 - ((2 * i - 1) as f64 * std::f64::consts::PI / 6.0).cos())
        .collect();
    for (a, b) in c.iter().zip(&want) {
        assert!((a - b).abs() < 1e-15);
    }
    let e = g.axis_nodes(0).expect("axis");
    for (a, b) in e.iter().zip(&[-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0]) {
        assert!((a - b).abs() < 1e-15);
    }
    assert_eq!((e[0], e[3]), (-1.0, 1.0)); // endpoints exactly
}

#[test]
fn partition_of_unity_inside_and_outside() {
    let g = mixed_grid();
    let psom = Psom::from_fn(g.clone(), 1, |_, o| o[0] = 1.0).expect("map");
    let mut r = rng();
    let mut out = [0.0];
    for _ in 0..200 {
        let s = random_point(&g, &mut r, 0.3);
        psom.eval(&s, &mut out).expect("eval");
        assert!((out[0] - 1.0).abs() < 1e-11, "{s:?}: {}", out[0]);
    }
}

#[test]
fn reproduces_polynomials_of_degree_below_q() {
    // f = Π_j p_j(s_j) + Σ_j r_j(s_j), each of degree q_j − 1: exact.
    for kind in [AxisKind::Equidistant, AxisKind::Chebyshev] {
        let qs = [1usize, 2, 3, 5];
        let axes: Vec<Axis> = qs
            .iter()
            .map(|&q| Axis {
                lo: -0.5,
                hi: 1.0,
                nodes: q,
                kind,
            })
            .collect();
        let g = Grid::new(axes).expect("grid");
        let mut r = rng();
        let coef: Vec<Vec<f64>> = qs
            .iter()
            .map(|&q| (0..q).map(|_| r.random_range(-1.0..1.0)).collect())
            .collect();
        let f = |s: &[f64]| -> f64 {
            let poly = |j: usize, x: f64| coef[j].iter().rev().fold(0.0, |acc, c| acc * x + c);
            (0..4).map(|j| poly(j, s[j])).product::<f64>()
                + (0..4).map(|j| poly(j, s[j])).sum::<f64>()
        };
        let psom = Psom::from_fn(g.clone(), 1, |s, o| o[0] = f(s)).expect("map");
        let mut out = [0.0];
        for _ in 0..100 {
            let s = random_point(&g, &mut r, 0.1);
            psom.eval(&s, &mut out).expect("eval");
            assert!((out[0] - f(&s)).abs() < 1e-11, "{kind:?} at {s:?}");
        }
    }
}

#[test]
fn trigonometric_basis_reproduces_trig_polynomials() {
    // Degree p = 2 per axis (q = 5) and p = 1 (q = 3).
    let g = Grid::new(vec![
        Axis::trigonometric(-2.0, 2.5, 5),
        Axis::trigonometric(-0.8, 0.8, 3),
    ])
    .expect("grid");
    let f = |s: &[f64]| {
        let (x, y) = (s[0], s[1]);
        (0.3 + x.cos() - 0.7 * (2.0 * x).sin() + 0.2 * (2.0 * x).cos())
            * (1.1 * y.sin() - 0.4 * y.cos() + 0.5)
            + 0.9 * (x.sin() * y.cos())
    };
    let psom = Psom::from_fn(g.clone(), 1, |s, o| o[0] = f(s)).expect("map");
    let mut r = rng();
    let mut out = [0.0];
    for _ in 0..200 {
        let s = random_point(&g, &mut r, 0.2);
        psom.eval(&s, &mut out).expect("eval");
        assert!(
            (out[0] - f(&s)).abs() < 1e-11,
            "{s:?}: {} vs {}",
            out[0],
            f(&s)
        );
    }
}

/// Points with some coordinates exactly on grid lines.
fn test_points(g: &Grid, r: &mut Xoshiro256PlusPlus) -> Vec<Vec<f64>> {
    let mut pts = Vec::new();
    for i in 0..30 {
        let mut s = random_point(g, r, 0.1);
        for j in 0..g.dims() {
            if (i + j) % 3 == 0 {
                let c = g.axis_nodes(j).expect("axis");
                s[j] = c[(i * 7 + j) % c.len()];
            }
        }
        pts.push(s);
    }
    pts.push(g.node(g.len() / 2).expect("node")); // exactly a node
    pts
}

#[test]
fn jacobian_and_hessian_match_central_differences_also_on_grid_lines() {
    let psom = random_map(mixed_grid(), 2);
    let (n, m) = (4, 2);
    let mut r = rng();
    let mut ws = Workspace::new();
    let h = 1e-5;
    for s in test_points(psom.grid(), &mut r) {
        let (mut v, mut j) = (vec![0.0; m], vec![0.0; m * n]);
        let mut hs = vec![0.0; m * n * n];
        psom.jacobian_with(&mut ws, &s, &mut v, &mut j)
            .expect("jac");
        let (mut v2, mut j2) = (vec![0.0; m], vec![0.0; m * n]);
        psom.hessian_with(&mut ws, &s, &mut v2, &mut j2, &mut hs)
            .expect("hess");
        let mut e = vec![0.0; m];
        psom.eval(&s, &mut e).expect("eval");
        for o in 0..m {
            assert!((v[o] - e[o]).abs() < 1e-12 && (v2[o] - e[o]).abs() < 1e-12);
        }
        for d in 0..n {
            let (mut sp, mut sm) = (s.clone(), s.clone());
            sp[d] += h;
            sm[d] -= h;
            let (mut fp, mut fm) = (vec![0.0; m], vec![0.0; m]);
            let (mut jp, mut jm) = (vec![0.0; m * n], vec![0.0; m * n]);
            psom.jacobian(&sp, &mut fp, &mut jp).expect("jac");
            psom.jacobian(&sm, &mut fm, &mut jm).expect("jac");
            for o in 0..m {
                let fd = (fp[o] - fm[o]) / (2.0 * h);
                let scale = 1.0 + fd.abs();
                assert!(
                    (fd - j[o * n + d]).abs() < 1e-5 * scale,
                    "d{d} o{o} at {s:?}"
                );
                assert!((j2[o * n + d] - j[o * n + d]).abs() < 1e-12);
                for k in 0..n {
                    let fd2 = (jp[o * n + k] - jm[o * n + k]) / (2.0 * h);
                    let an = hs[(o * n + d) * n + k];
                    assert!(
                        (fd2 - an).abs() < 1e-4 * (1.0 + fd2.abs()),
                        "H o{o} {d},{k} at {s:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn batch_equals_single_point_evaluation() {
    let grids = [
        mixed_grid(),
        Grid::uniform(6, Axis::equidistant(-0.8, 0.8, 3)).expect("grid"),
        Grid::new(vec![Axis::chebyshev(0.0, 1.0, 7)]).expect("grid"),
    ];
    let mut r = rng();
    for g in grids {
        let psom = random_map(g.clone(), 5);
        let nq = 37;
        let pts: Vec<f64> = (0..nq)
            .flat_map(|_| random_point(&g, &mut r, 0.2))
            .collect();
        let n = g.dims();
        let mut want = vec![0.0; nq * 5];
        for (p, o) in pts.chunks(n).zip(want.chunks_mut(5)) {
            psom.eval(p, o).expect("eval");
        }
        let mut ws = BatchWorkspace::new();
        for (split, chunk, threads) in [
            (None, None, 0),
            (Some(1), Some(5), 1),
            (Some(n), Some(16), 0),
            (Some(2), None, 2),
        ] {
            ws.set_split(split);
            ws.set_chunk(chunk);
            ws.set_threads(threads);
            let mut out = vec![f64::NAN; nq * 5];
            psom.eval_batch_with(&mut ws, &pts, &mut out)
                .expect("batch");
            for (a, b) in out.iter().zip(&want) {
                assert!(
                    (a - b).abs() < 1e-11 * (1.0 + b.abs()),
                    "{split:?} {chunk:?}: {a} vs {b}"
                );
            }
        }
    }
}

fn runge(x: f64) -> f64 {
    1.0 / (1.0 + 25.0 * x * x)
}

fn max_runge_error(kind: AxisKind, q: usize) -> f64 {
    let g = Grid::new(vec![Axis {
        lo: -1.0,
        hi: 1.0,
        nodes: q,
        kind,
    }])
    .expect("grid");
    let psom = Psom::from_fn(g, 1, |s, o| o[0] = runge(s[0])).expect("map");
    let mut out = [0.0];
    (0..=2000)
        .map(|i| {
            let x = -1.0 + i as f64 / 1000.0;
            psom.eval(&[x], &mut out).expect("eval");
            (out[0] - runge(x)).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn chebyshev_beats_equidistant_on_runge() {
    for q in [9, 13, 17] {
        let eq = max_runge_error(AxisKind::Equidistant, q);
        let ch = max_runge_error(AxisKind::Chebyshev, q);
        assert!(ch < 0.5 * eq, "q = {q}: Chebyshev {ch} vs equidistant {eq}");
    }
    // Equidistant diverges (Runge phenomenon), Chebyshev converges.
    assert!(max_runge_error(AxisKind::Equidistant, 17) > 1.0);
    assert!(max_runge_error(AxisKind::Chebyshev, 17) < 0.05);
}

#[test]
fn jacobian_batch_equals_single_point_jacobians() {
    let psom = random_map(mixed_grid(), 3);
    let mut r = rng();
    let pts: Vec<f64> = (0..9)
        .flat_map(|_| random_point(psom.grid(), &mut r, 0.1))
        .collect();
    let (mut v, mut j) = (vec![0.0; 27], vec![0.0; 108]);
    psom.jacobian_batch(&pts, &mut v, &mut j).expect("batch");
    for i in 0..9 {
        let (mut v1, mut j1) = (vec![0.0; 3], vec![0.0; 12]);
        psom.jacobian(&pts[i * 4..i * 4 + 4], &mut v1, &mut j1)
            .expect("jac");
        // The batch runs a GEMM, so it agrees to rounding, not bit for bit.
        for (a, b) in v[i * 3..i * 3 + 3].iter().zip(&v1) {
            assert!((a - b).abs() < 1e-12, "value {a} vs {b}");
        }
        for (a, b) in j[i * 12..i * 12 + 12].iter().zip(&j1) {
            assert!((a - b).abs() < 1e-11, "jacobian {a} vs {b}");
        }
    }
    assert!(psom.jacobian_batch(&pts, &mut v, &mut j[..5]).is_err());
}
