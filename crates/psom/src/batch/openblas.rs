//! The batch products through the system OpenBLAS (cargo feature `openblas`).
//!
//! One `cblas_dgemm` per round of queries, threaded by OpenBLAS itself (its thread count comes
//! from `OPENBLAS_NUM_THREADS`, default all cores): the same call numpy makes for the same
//! product, so the two can be compared kernel for kernel. This is the crate's only foreign call,
//! hence the only place where `unsafe` is allowed; the safe wrapper checks every length and
//! that the sizes fit CBLAS's `int` before calling.

// Links the system OpenBLAS, which provides the CBLAS symbols `cblas-sys` declares.
#[allow(unsafe_code)]
#[link(name = "openblas")]
unsafe extern "C" {}

/// `dst = lhs · rhs`, all column-major without padding: `lhs` is `rows × depth`, `rhs` is
/// `depth × cols`, `dst` is `rows × cols`. Returns `false` (and touches nothing) when a slice
/// is shorter than its shape or a size does not fit a C `int`, so that the caller can fall back
/// to faer.
pub(crate) fn gemm(
    dst: &mut [f64],
    lhs: &[f64],
    rhs: &[f64],
    rows: usize,
    depth: usize,
    cols: usize,
) -> bool {
    let fits = |x: usize| i32::try_from(x).is_ok();
    let shapes_ok = rows.checked_mul(depth).is_some_and(|n| n <= lhs.len())
        && depth.checked_mul(cols).is_some_and(|n| n <= rhs.len())
        && rows.checked_mul(cols).is_some_and(|n| n <= dst.len());
    if !(shapes_ok && fits(rows) && fits(depth) && fits(cols)) || rows == 0 || depth == 0 {
        return false;
    }
    if cols == 0 {
        return true;
    }
    let (m, k, n) = (rows as i32, depth as i32, cols as i32);
    // SAFETY: the three buffers hold at least rows·depth, depth·cols and rows·cols f64 (checked
    // above), which is what column-major matrices of those shapes with leading dimensions
    // rows, depth and rows address; `dst` is exclusively borrowed, so it aliases neither input;
    // all sizes are positive and fit a C int.
    #[allow(unsafe_code)]
    unsafe {
        cblas_sys::cblas_dgemm(
            cblas_sys::CBLAS_LAYOUT::CblasColMajor,
            cblas_sys::CBLAS_TRANSPOSE::CblasNoTrans,
            cblas_sys::CBLAS_TRANSPOSE::CblasNoTrans,
            m,
            n,
            k,
            1.0,
            lhs.as_ptr(),
            m,
            rhs.as_ptr(),
            k,
            0.0,
            dst.as_mut_ptr(),
            m,
        );
    }
    true
}

#[cfg(test)]
mod tests {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, MatMut, MatRef, Par};

    #[test]
    fn openblas_products_equal_faer_products_within_1e_12_relative() {
        for (rows, depth, cols) in [(1, 1, 1), (7, 5, 3), (48, 125, 33), (300, 625, 97)] {
            let lhs: Vec<f64> = (0..rows * depth)
                .map(|i| ((i * 37 % 101) as f64 * 0.017).sin())
                .collect();
            let rhs: Vec<f64> = (0..depth * cols)
                .map(|i| ((i * 13 % 29) as f64 * 0.11).cos())
                .collect();
            let mut want = vec![0.0; rows * cols];
            matmul(
                MatMut::from_column_major_slice_mut(&mut want, rows, cols),
                Accum::Replace,
                MatRef::from_column_major_slice(&lhs, rows, depth),
                MatRef::from_column_major_slice(&rhs, depth, cols),
                1.0,
                Par::Seq,
            );
            let mut got = vec![f64::NAN; rows * cols];
            assert!(super::gemm(&mut got, &lhs, &rhs, rows, depth, cols));
            let scale = want.iter().fold(0.0f64, |s, x| s.max(x.abs()));
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g - w).abs() <= 1e-12 * scale,
                    "{rows}x{depth}x{cols}: {g} vs {w}"
                );
            }
        }
    }

    #[test]
    fn short_buffers_and_oversized_shapes_are_refused_untouched() {
        let (lhs, rhs) = (vec![1.0; 6], vec![1.0; 6]);
        let mut dst = vec![7.0; 3];
        // 2×3 times 3×2 needs a 4-element destination.
        assert!(!super::gemm(&mut dst, &lhs, &rhs, 2, 3, 2));
        assert!(dst.iter().all(|&x| x == 7.0));
        assert!(!super::gemm(&mut dst, &lhs, &rhs, 1 << 31, 0, 1));
        let mut dst = vec![0.0; 4];
        assert!(super::gemm(&mut dst, &lhs, &rhs, 2, 3, 2));
        assert_eq!(dst, vec![3.0; 4]);
    }
}
