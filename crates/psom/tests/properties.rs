//! Property tests over random grids: batch = single evaluation, partition of unity, node
//! reproduction, binary round trip.

use kinedec_psom::{Axis, AxisKind, Grid, Psom};
use proptest::prelude::*;

fn axis() -> impl Strategy<Value = Axis> {
    (0usize..3, 1usize..6, -2.0f64..0.0, 0.1f64..2.0).prop_map(|(k, q, lo, w)| match k {
        0 => Axis {
            lo,
            hi: lo + w,
            nodes: q,
            kind: AxisKind::Equidistant,
        },
        1 => Axis {
            lo,
            hi: lo + w,
            nodes: q,
            kind: AxisKind::Chebyshev,
        },
        _ => Axis {
            lo,
            hi: lo + w,
            nodes: 2 * (q / 2) + 1,
            kind: AxisKind::Trigonometric,
        },
    })
}

fn map() -> impl Strategy<Value = (Psom, Vec<f64>)> {
    (prop::collection::vec(axis(), 1..5), 1usize..4)
        .prop_flat_map(|(axes, m)| {
            let grid = Grid::new(axes).expect("valid by construction");
            let n = grid.dims();
            let len = grid.len() * m;
            (
                prop::collection::vec(-1.0f64..1.0, len)
                    .prop_map(move |w| Psom::from_values(grid.clone(), m, w).expect("valid")),
                prop::collection::vec(-0.25f64..1.25, n * 7),
            )
        })
        .prop_map(|(psom, frac)| {
            // Fractions of each axis range, up to a quarter width outside the box.
            let n = psom.dims();
            let axes = psom.grid().axes().to_vec();
            let pts = frac.iter().enumerate().map(|(i, f)| {
                let a = &axes[i % n];
                a.lo + f * (a.hi - a.lo)
            });
            let pts = pts.collect();
            (psom, pts)
        })
}

proptest! {
    #[test]
    fn batch_matches_single_and_round_trips((psom, pts) in map()) {
        let (n, m) = (psom.dims(), psom.outputs());
        let nq = pts.len() / n;
        let mut batch = vec![0.0; nq * m];
        psom.eval_batch(&pts, &mut batch).expect("batch");
        let back = Psom::from_bytes(&psom.to_bytes()).expect("binary");
        for (p, b) in pts.chunks(n).zip(batch.chunks(m)) {
            let mut one = vec![0.0; m];
            psom.eval(p, &mut one).expect("eval");
            let mut again = vec![0.0; m];
            back.eval(p, &mut again).expect("eval");
            prop_assert_eq!(&one, &again);
            for (x, y) in one.iter().zip(b) {
                prop_assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "{} vs {}", x, y);
            }
        }
    }

    #[test]
    fn unity_and_nodes((psom, pts) in map()) {
        let n = psom.dims();
        let ones = Psom::from_fn(psom.grid().clone(), 1, |_, o| o[0] = 1.0).expect("map");
        let mut out = [0.0];
        for p in pts.chunks(n) {
            ones.eval(p, &mut out).expect("eval");
            prop_assert!((out[0] - 1.0).abs() < 1e-8, "{}", out[0]);
        }
        let m = psom.outputs();
        let mut v = vec![0.0; m];
        for i in (0..psom.grid().len()).step_by(7) {
            psom.eval(&psom.grid().node(i).expect("node"), &mut v).expect("eval");
            for (a, b) in v.iter().zip(psom.node_weights(i).expect("w")) {
                prop_assert!((a - b).abs() < 1e-12);
            }
        }
    }
}
