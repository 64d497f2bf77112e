//! The same movement measured more than once: [`find_repeats`] groups the rows of a file whose
//! joints agree within [`JOINT_MATCH`] and checks that their measurements agree too.
//!
//! A file that holds one movement twice with poses a metre apart is not noise: a row was
//! pasted under the wrong joints, or two campaigns were mixed. Taking the first row silently
//! learns the wrong pose (and the learned model is off by as much), so two rows of one movement
//! whose measurements are farther apart than a tolerance are an error naming both rows and the
//! distance. The measurement is whatever a reader has (a pose, a position only): the caller
//! passes the comparison, and [`PoseTolerance`] gives the ones for poses and positions.
//!
//! Grouping is `O(n log n · dof)`: the rows are sorted by one joint at a time and split where
//! consecutive values differ by more than [`JOINT_MATCH`], so rows that match on every joint end
//! in the same cluster however many other rows share their first joints.

use kinedec_lie::{Se3, Vector3};

use crate::JOINT_MATCH;

/// How far apart two measurements of the same movement may be before they contradict each
/// other.
///
/// The default ([`PoseTolerance::DEFAULT`]) is 1 mm in position and 0.01 rad (0.57°) in
/// orientation: above the noise of the trackers kinedec is used with, far below the mistakes
/// this check exists for (a row under the wrong joints is off by centimetres to metres). When
/// the noise of the measurements is stated, [`PoseTolerance::from_noise`] scales with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseTolerance {
    /// Largest distance between the two positions, metres.
    pub position_m: f64,
    /// Largest angle of the rotation between the two orientations, radians.
    pub rotation_rad: f64,
}

impl PoseTolerance {
    /// 1 mm and 0.01 rad (see the type's notes).
    pub const DEFAULT: PoseTolerance = PoseTolerance {
        position_m: 1e-3,
        rotation_rad: 1e-2,
    };

    /// How many stated standard deviations two measurements of one movement may differ by:
    /// their difference has `√2·σ` per coordinate, and a 3-vector of such noise is longer than
    /// `4.9·√2·σ ≈ 7σ` with probability below 10⁻⁴.
    pub const NOISE_FACTOR: f64 = 7.0;

    /// The tolerance for measurements with the stated noise: [`Self::NOISE_FACTOR`] times the
    /// position and orientation standard deviations (per coordinate, metres and radians).
    pub fn from_noise(position_sigma_m: f64, orientation_sigma_rad: f64) -> Self {
        PoseTolerance {
            position_m: Self::NOISE_FACTOR * position_sigma_m,
            rotation_rad: Self::NOISE_FACTOR * orientation_sigma_rad,
        }
    }

    /// Why two poses of one movement contradict each other (the distance and the tolerance, in
    /// mm and degrees), or `None` when they agree.
    pub fn pose_disagreement(&self, a: &Se3, b: &Se3) -> Option<String> {
        if let Some(why) = self.position_disagreement(a.translation(), b.translation()) {
            return Some(why);
        }
        let angle = a.rotation_angle(b);
        // A NaN distance is a disagreement too.
        (angle > self.rotation_rad || angle.is_nan()).then(|| {
            format!(
                "orientations {:.3}° apart (the tolerance is {:.3}°)",
                angle.to_degrees(),
                self.rotation_rad.to_degrees()
            )
        })
    }

    /// Why two positions of one movement contradict each other, or `None` when they agree.
    pub fn position_disagreement(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<String> {
        let d = (a - b).norm();
        (d > self.position_m || d.is_nan()).then(|| {
            format!(
                "positions {:.3} mm apart (the tolerance is {:.3} mm)",
                d * 1e3,
                self.position_m * 1e3
            )
        })
    }
}

impl Default for PoseTolerance {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Two rows of one movement whose measurements disagree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RepeatConflict {
    /// The movement's first row (an index into the caller's rows).
    pub first: usize,
    /// The row that disagrees with it.
    pub second: usize,
    /// How far apart they are, from the comparison.
    pub reason: String,
}

/// Groups the rows measuring the same movement (every joint within [`JOINT_MATCH`] of the
/// group's first row) and checks every later row of a group against its first one with
/// `disagreement` (`None`: they agree).
///
/// Returns the groups of two or more rows, each in row order, the groups ordered by their
/// first row; or the conflict whose second row comes first. `joints(i)` is row `i`'s joint
/// vector; rows of different lengths never match.
///
/// ```
/// use kinedec_driver::{PoseTolerance, find_repeats};
/// use kinedec_lie::Vector3;
/// let joints = [vec![0.0, 1.0], vec![0.5, 1.0], vec![0.0, 1.0]];
/// let at = [Vector3::new(1.0, 0.0, 0.0), Vector3::zeros(), Vector3::new(1.0, 0.0, 2e-4)];
/// let tol = PoseTolerance::DEFAULT;
/// let groups = find_repeats(joints.len(), |i| &joints[i], |a, b| {
///     tol.position_disagreement(&at[a], &at[b])
/// })?;
/// assert_eq!(groups, vec![vec![0, 2]]);
/// # Ok::<(), kinedec_driver::RepeatConflict>(())
/// ```
pub fn find_repeats<'a>(
    rows: usize,
    joints: impl Fn(usize) -> &'a [f64],
    disagreement: impl Fn(usize, usize) -> Option<String>,
) -> Result<Vec<Vec<usize>>, RepeatConflict> {
    let mut groups = Vec::new();
    // Rows split by length first, then clustered one joint at a time.
    let mut by_len: Vec<usize> = (0..rows).collect();
    by_len.sort_unstable_by_key(|&i| joints(i).len());
    let mut stack: Vec<(Vec<usize>, usize)> = Vec::new();
    for run in by_len.chunk_by(|&a, &b| joints(a).len() == joints(b).len()) {
        if run.len() > 1 {
            stack.push((run.to_vec(), 0));
        }
    }
    while let Some((mut ids, joint)) = stack.pop() {
        if joint == joints(ids[0]).len() {
            ids.sort_unstable();
            anchor(&ids, &joints, &mut groups);
            continue;
        }
        ids.sort_unstable_by(|&a, &b| joints(a)[joint].total_cmp(&joints(b)[joint]));
        for run in ids.chunk_by(|&a, &b| (joints(b)[joint] - joints(a)[joint]).abs() <= JOINT_MATCH)
        {
            if run.len() > 1 {
                stack.push((run.to_vec(), joint + 1));
            }
        }
    }
    groups.sort_unstable_by_key(|g| g[0]);
    let conflict = groups
        .iter()
        .flat_map(|g| g[1..].iter().map(move |&r| (g[0], r)))
        .filter_map(|(first, second)| {
            disagreement(first, second).map(|reason| RepeatConflict {
                first,
                second,
                reason,
            })
        })
        .min_by_key(|c| (c.second, c.first));
    match conflict {
        Some(c) => Err(c),
        None => Ok(groups),
    }
}

/// Splits a cluster (rows in order, every joint within a chain of [`JOINT_MATCH`] steps) into
/// groups of rows within [`JOINT_MATCH`] of their group's first row, keeping those of two or
/// more.
fn anchor<'a>(ids: &[usize], joints: &impl Fn(usize) -> &'a [f64], groups: &mut Vec<Vec<usize>>) {
    let mut local: Vec<Vec<usize>> = Vec::new();
    for &i in ids {
        let q = joints(i);
        let home = local.iter_mut().find(|g| {
            joints(g[0])
                .iter()
                .zip(q)
                .all(|(a, b)| (a - b).abs() <= JOINT_MATCH)
        });
        match home {
            Some(g) => g.push(i),
            None => local.push(vec![i]),
        }
    }
    groups.extend(local.into_iter().filter(|g| g.len() > 1));
}

impl std::fmt::Display for RepeatConflict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "rows {} and {} measure the same movement but disagree: {}",
            self.first, self.second, self.reason
        )
    }
}

impl std::error::Error for RepeatConflict {}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64) -> Se3 {
        Se3::from_translation(Vector3::new(x, 0.0, 0.0))
    }

    #[test]
    fn repeats_are_found_across_rows_sharing_their_first_joints() {
        // Many rows share joint 1 (a later block's grid), one movement is there three times
        // with values 1e-10 apart, rows of another length never match.
        let mut joints: Vec<Vec<f64>> = (0..50).map(|k| vec![0.25, k as f64 * 0.1]).collect();
        joints.push(vec![0.25 + 1e-10, 0.3]);
        joints.push(vec![0.25, 0.3 - 1e-10]);
        joints.push(vec![0.25]);
        joints.push(vec![0.25]);
        let groups = find_repeats(joints.len(), |i| &joints[i], |_, _| None).unwrap();
        assert_eq!(groups, vec![vec![3, 50, 51], vec![52, 53]]);
        // Two values 2e-9 apart through a middle one each within 1e-9: two groups at most,
        // each within JOINT_MATCH of its first row.
        let chain = [vec![0.0], vec![1e-9], vec![2e-9]];
        let groups = find_repeats(3, |i| &chain[i], |_, _| None).unwrap();
        assert_eq!(groups, vec![vec![0, 1]]);
    }

    #[test]
    fn a_disagreeing_repeat_names_both_rows_and_the_distance() {
        let joints = [vec![0.1], vec![0.2], vec![0.1], vec![0.1]];
        let poses = [pose(0.0), pose(5.0), pose(0.0005), pose(1.0)];
        let tol = PoseTolerance::DEFAULT;
        let e = find_repeats(
            4,
            |i| &joints[i],
            |a, b| tol.pose_disagreement(&poses[a], &poses[b]),
        )
        .unwrap_err();
        assert_eq!((e.first, e.second), (0, 3));
        assert_eq!(
            e.reason,
            "positions 1000.000 mm apart (the tolerance is 1.000 mm)"
        );
        let turned = Se3::from_rotation_z(0.02);
        let why = tol.pose_disagreement(&Se3::identity(), &turned).unwrap();
        assert!(why.starts_with("orientations 1.146° apart"), "{why}");
        assert!(tol.pose_disagreement(&pose(0.0), &pose(1e-3)).is_none());
        let noisy = PoseTolerance::from_noise(1e-4, 1e-3);
        assert!((noisy.position_m - 7e-4).abs() < 1e-15);
        assert!(noisy.pose_disagreement(&pose(0.0), &pose(8e-4)).is_some());
    }
}
