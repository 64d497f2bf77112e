//! Sizes of a learner's request, computed without allocating ([`kinedec_core::TrainingSize`]).

/// Node counts per joint of a block from a spec's `nodes` (one entry: every joint), or `None`
/// when the lengths do not fit (`training_inputs` then reports the error).
pub(crate) fn per_joint(nodes: &[usize], k: usize) -> Option<Vec<usize>> {
    match nodes.len() {
        1 => Some(vec![nodes[0]; k]),
        len if len == k => Some(nodes.to_vec()),
        _ => None,
    }
}

/// The product of the node counts, saturating (`u128::MAX`: too many to count).
pub(crate) fn grid_len(shape: &[usize]) -> u128 {
    shape
        .iter()
        .fold(1u128, |acc, &q| acc.saturating_mul(q as u128))
}

/// A grid shape for people: `100^4 = 1.0e8 nodes` or `3×5 = 15 nodes`.
pub(crate) fn describe_grid(shape: &[usize]) -> String {
    let len = grid_len(shape);
    let count = if len == u128::MAX {
        "more than 3.4e38".to_string()
    } else if len < 1_000_000 {
        len.to_string()
    } else {
        format!("{:.1e}", len as f64)
    };
    let product = match shape {
        [first, rest @ ..] if rest.iter().all(|q| q == first) && !rest.is_empty() => {
            format!("{first}^{}", shape.len())
        }
        _ => shape
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join("×"),
    };
    format!("{product} = {count} nodes")
}

/// Saturating `a · b · c`.
pub(crate) fn mul3(a: u128, b: u128, c: u128) -> u128 {
    a.saturating_mul(b).saturating_mul(c)
}
