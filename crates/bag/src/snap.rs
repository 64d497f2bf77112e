//! Settled samples matched to the movements they were recorded for.
//!
//! A bag recorded while the arm stepped through a `kinedec plan` holds the joint values the
//! encoders reported at each stop, within the controller's settling error of the commanded
//! values. Learning from the bag like from the plan's own record needs each sample at the
//! plan's exact joint vector (a grid learner looks its nodes up by value): a sample within a
//! tolerance of a planned movement takes that movement's values.

/// Replaces every joint vector of `joints` (the samples') within `tolerance` (the largest joint difference,
/// radians or metres) of a movement of `plan` by that movement's (the nearest when several
/// are); returns how many were matched. Samples of other lengths or farther away are kept
/// as they are.
pub fn snap_to_plan<'a>(
    joints: impl IntoIterator<Item = &'a mut Vec<f64>>,
    plan: &[Vec<f64>],
    tolerance: f64,
) -> usize {
    // The plan sorted by first joint: a sample's candidates lie within the tolerance there.
    let mut order: Vec<(f64, usize)> = plan
        .iter()
        .enumerate()
        .filter_map(|(i, q)| q.first().map(|&v| (v, i)))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut matched = 0;
    for q in joints {
        let Some(&s0) = q.first() else {
            continue;
        };
        let lo = order.partition_point(|&(v, _)| v < s0 - tolerance);
        let best = order[lo..]
            .iter()
            .take_while(|&&(v, _)| v <= s0 + tolerance)
            .filter(|&&(_, i)| plan[i].len() == q.len())
            .map(|&(_, i)| {
                let d = plan[i]
                    .iter()
                    .zip(q.iter())
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                (d, i)
            })
            .filter(|&(d, _)| d <= tolerance)
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        if let Some((_, i)) = best {
            q.clone_from(&plan[i]);
            matched += 1;
        }
    }
    matched
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(q: &[f64]) -> Vec<f64> {
        q.to_vec()
    }

    #[test]
    fn samples_take_the_nearest_planned_movement_within_the_tolerance() {
        let plan = vec![vec![0.0, 0.5], vec![0.0004, 0.5], vec![1.0, 1.0]];
        let mut s = vec![
            sample(&[0.0003, 0.5001]),
            sample(&[1.0, 1.002]),
            sample(&[-0.0001, 0.4999]),
        ];
        assert_eq!(snap_to_plan(&mut s, &plan, 1e-3), 2);
        assert_eq!(s[0], plan[1]);
        assert_eq!(s[1], vec![1.0, 1.002]);
        assert_eq!(s[2], plan[0]);
    }
}
