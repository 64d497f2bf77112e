//! numpy in and out: joint vectors (`(n,)` or `(N, n)`), poses (`(4, 4)` or `(N, 4, 4)`) and
//! limits (`(n, 2)`), checked for shape and finiteness before any Rust code sees them.
//!
//! Inputs go through `numpy.ascontiguousarray(x, dtype=float64)`, so lists, integer arrays and
//! strided views are accepted and anything that is not numbers is numpy's own `TypeError` or
//! `ValueError`; the Rust side then reads one contiguous `f64` buffer.

use kinedec_lie::Se3;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// The most entries a joint-vector or pose array may hold (2^40 f64, 8 TiB): beyond it even
/// the output size overflows what a machine can hold, so it is refused before allocating.
const MAX_ENTRIES: usize = 1 << 40;

/// `x` as a C-contiguous float64 numpy array (a copy only when it is not one already).
pub fn float_array<'py>(
    x: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = x.py();
    if x.is_none() {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected an array of numbers, got None"
        )));
    }
    let np = py.import("numpy")?;
    let converted = np
        .getattr("ascontiguousarray")?
        .call1((x, np.getattr("float64")?))
        .map_err(|e| {
            let message = format!("{what}: not an array of numbers ({})", e.value(py));
            if e.is_instance_of::<PyTypeError>(py) {
                PyTypeError::new_err(message)
            } else {
                PyValueError::new_err(message)
            }
        })?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

/// Errors naming the first non-finite entry of `data` (row-major over `shape`).
pub fn check_finite(data: &[f64], shape: &[usize], what: &str) -> PyResult<()> {
    let Some(k) = data.iter().position(|v| !v.is_finite()) else {
        return Ok(());
    };
    let mut index = Vec::with_capacity(shape.len());
    let mut rest = k;
    for (i, _) in shape.iter().enumerate() {
        let stride: usize = shape[i + 1..].iter().product();
        index.push(rest / stride.max(1));
        rest %= stride.max(1);
    }
    Err(PyValueError::new_err(format!(
        "{what}: entry {index:?} is {} (every value must be finite)",
        data[k]
    )))
}

/// Joint vectors: `(n,)` (one, `batched = false`) or `(N, n)`; returns the row-major values
/// and the count. Empty batches (`N = 0`) are allowed; `n` must equal `dof`.
pub struct Joints<'py> {
    /// The converted array (kept alive while its buffer is read).
    pub array: Bound<'py, PyArrayDyn<f64>>,
    /// Number of joint vectors.
    pub count: usize,
    /// Whether the input was `(N, n)` rather than `(n,)`.
    pub batched: bool,
}

/// Reads `q` as joint vectors of `dof` joints (see [`Joints`]), finite.
pub fn joints<'py>(q: &Bound<'py, PyAny>, dof: usize, what: &str) -> PyResult<Joints<'py>> {
    let j = joints_unchecked(q, dof, what)?;
    {
        let view = j.array.readonly();
        check_finite(view.as_slice()?, j.array.shape(), what)?;
    }
    Ok(j)
}

/// [`joints`] without the finiteness check, for callers whose Rust code checks every value
/// itself (batch FK does, in parallel) and who name the entry with [`check_finite`] only when
/// that fails.
pub fn joints_unchecked<'py>(
    q: &Bound<'py, PyAny>,
    dof: usize,
    what: &str,
) -> PyResult<Joints<'py>> {
    let array = float_array(q, what)?;
    let shape = array.shape().to_vec();
    let (count, batched) = match shape.as_slice() {
        [n] if *n == dof => (1, false),
        [count, n] if *n == dof => (*count, true),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{what}: shape {shape:?}; expected ({dof},) or (N, {dof}) for a robot with {dof} joints"
            )));
        }
    };
    if count.saturating_mul(16) > MAX_ENTRIES {
        return Err(PyValueError::new_err(format!(
            "{what}: {count} joint vectors are more than this package handles in one call"
        )));
    }
    Ok(Joints {
        array,
        count,
        batched,
    })
}

/// Reads one joint vector of `dof` finite values.
pub fn joint_vector(q: &Bound<'_, PyAny>, dof: usize, what: &str) -> PyResult<Vec<f64>> {
    let j = joints(q, dof, what)?;
    if j.batched {
        return Err(PyValueError::new_err(format!(
            "{what}: expected one joint vector of shape ({dof},), got a batch of {}",
            j.count
        )));
    }
    Ok(j.array.readonly().as_slice()?.to_vec())
}

/// Reads the rows of `(N, n)` joint vectors as `Vec`s (or one row for `(n,)`).
pub fn joint_rows(q: &Bound<'_, PyAny>, dof: usize, what: &str) -> PyResult<Vec<Vec<f64>>> {
    let j = joints(q, dof, what)?;
    let view = j.array.readonly();
    Ok(view.as_slice()?.chunks(dof).map(<[f64]>::to_vec).collect())
}

/// Reads one `(4, 4)` pose or `(N, 4, 4)` poses (`batched`), validated as the driver protocol
/// validates observed poses (finite, bottom row `[0, 0, 0, 1]`, a rotation block).
pub fn poses(x: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<Se3>, bool)> {
    let array = float_array(x, what)?;
    let shape = array.shape().to_vec();
    let batched = match shape.as_slice() {
        [4, 4] => false,
        [_, 4, 4] => true,
        _ => {
            return Err(PyValueError::new_err(format!(
                "{what}: shape {shape:?}; expected (4, 4) or (N, 4, 4) homogeneous matrices"
            )));
        }
    };
    let view = array.readonly();
    let data = view.as_slice()?;
    check_finite(data, &shape, what)?;
    let poses = data
        .chunks(16)
        .enumerate()
        .map(|(i, m)| {
            let rows: [[f64; 4]; 4] =
                std::array::from_fn(|r| std::array::from_fn(|c| m[4 * r + c]));
            kinedec_driver::protocol::pose_from_rows(&rows).map_err(|e| {
                let at = if batched {
                    format!(" [{i}]")
                } else {
                    String::new()
                };
                PyValueError::new_err(format!("{what}{at}: {e}"))
            })
        })
        .collect::<PyResult<Vec<Se3>>>()?;
    Ok((poses, batched))
}

/// Writes `pose` row-major into 16 entries.
pub fn write_pose(pose: &Se3, out: &mut [f64]) {
    let (r, t) = (pose.rotation(), pose.translation());
    for i in 0..3 {
        out[4 * i] = r[(i, 0)];
        out[4 * i + 1] = r[(i, 1)];
        out[4 * i + 2] = r[(i, 2)];
        out[4 * i + 3] = t[i];
    }
    out[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
}

/// Poses as a `(4, 4)` array (`batched = false`, exactly one pose) or `(N, 4, 4)`.
pub fn pose_array<'py>(
    py: Python<'py>,
    poses: &[Se3],
    batched: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let out = PyArray3::<f64>::zeros(py, [poses.len(), 4, 4], false);
    {
        let mut view = out.readwrite();
        let data = view.as_slice_mut()?;
        for (pose, chunk) in poses.iter().zip(data.chunks_mut(16)) {
            write_pose(pose, chunk);
        }
    }
    if batched {
        Ok(out.into_any())
    } else {
        Ok(out.reshape([4, 4])?.into_any())
    }
}

/// A `(rows, cols)` array from row-major values.
pub fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, data).reshape([rows, cols])
}

/// Limits as an `(n, 2)` array (`-inf`/`inf` where unbounded).
pub fn limits_array<'py>(
    py: Python<'py>,
    limits: &[(f64, f64)],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix(
        py,
        limits.len(),
        2,
        limits.iter().flat_map(|&(lo, hi)| [lo, hi]).collect(),
    )
}

/// Reads `(n, 2)` limits or ranges (`lo ≤ hi`, no NaN; infinite bounds allowed).
pub fn limits(x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<(f64, f64)>> {
    let array = float_array(x, what)?;
    let shape = array.shape().to_vec();
    if !matches!(shape.as_slice(), [_, 2]) {
        return Err(PyValueError::new_err(format!(
            "{what}: shape {shape:?}; expected (n, 2) rows of [lower, upper]"
        )));
    }
    let view = array.readonly();
    let pairs: Vec<(f64, f64)> = view.as_slice()?.chunks(2).map(|p| (p[0], p[1])).collect();
    for (j, &(lo, hi)) in pairs.iter().enumerate() {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return Err(PyValueError::new_err(format!(
                "{what}: joint {}: [{lo}, {hi}] is not an interval (lower ≤ upper, no NaN)",
                j + 1
            )));
        }
    }
    Ok(pairs)
}
