//! Recorded observations as a robot: [`Observations`] loads a record file (JSON lines) or a
//! CSV table, checks a whole plan against it up front ([`Observations::check_plan`]), and
//! [`ObservationRobot`] answers movements from it.
//!
//! CSV format: the plain form of [`crate::campaign`], which owns it: a header row naming the
//! columns, then one row per observation. The joints are `q1 … qn` (consecutive, from 1); the
//! pose is either `x, y, z, qw, qx, qy, qz` (a unit quaternion, Hamilton convention, scalar
//! first) or `r11 … r33, x, y, z` (the rotation matrix entry by entry). Columns are found by
//! name (case and surrounding blanks do not matter, their order does not either); an unknown
//! column is an error, so is a mix of the two pose forms. Quaternions whose norm is within
//! [`crate::QUATERNION_TOLERANCE`] of 1 are normalised, others rejected; rotation matrices are
//! checked like a driver's poses ([`crate::protocol::pose_from_parts`]).

use std::path::{Path, PathBuf};

use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError, check_joints};

use crate::error::show_joints;
use crate::repeats::find_repeats;
use crate::{DriverError, JOINT_MATCH, PoseTolerance};

mod csv;
mod load;

use load::Limits;
pub use load::{LoadOptions, ObservationBudget};

/// How many missing movements [`Observations::check_plan`] lists.
pub const MISSING_SHOWN: usize = 5;

/// One movement and the pose observed there.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The joint vector, radians or metres.
    pub joints: Vec<f64>,
    /// The observed end-effector pose `base_T_ee`.
    pub pose: Se3,
}

/// Finds observations whose joints are all within [`JOINT_MATCH`] of a query: the rows sorted
/// by their first joint, searched by bisection.
#[derive(Debug, Clone, Default)]
pub(crate) struct JointIndex {
    /// `(first joint, row)` in increasing order.
    order: Vec<(f64, usize)>,
}

impl JointIndex {
    pub(crate) fn new(rows: &[Observation]) -> Self {
        let mut order: Vec<(f64, usize)> = rows
            .iter()
            .enumerate()
            .map(|(i, o)| (o.joints.first().copied().unwrap_or(0.0), i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        JointIndex { order }
    }

    /// The rows matching `q`, in file order.
    pub(crate) fn matches(&self, rows: &[Observation], q: &[f64]) -> Vec<usize> {
        let Some(&q0) = q.first() else {
            return Vec::new();
        };
        let lo = self.order.partition_point(|&(v, _)| v < q0 - JOINT_MATCH);
        let mut hits: Vec<usize> = self.order[lo..]
            .iter()
            .take_while(|&&(v, _)| v <= q0 + JOINT_MATCH)
            .map(|&(_, i)| i)
            .filter(|&i| {
                let r = &rows[i].joints;
                r.len() == q.len() && r.iter().zip(q).all(|(a, b)| (a - b).abs() <= JOINT_MATCH)
            })
            .collect();
        hits.sort_unstable();
        hits
    }
}

/// Observations loaded from a file, indexed for lookup by joint vector.
#[derive(Debug, Clone)]
pub struct Observations {
    rows: Vec<Observation>,
    lines: Vec<usize>,
    dof: usize,
    path: PathBuf,
    index: JointIndex,
    repeats: Vec<Vec<usize>>,
}

impl Observations {
    /// Loads `path`: JSON lines in the record format when its first non-blank character is
    /// `{`, CSV with a header otherwise; no memory budget, repeats checked against
    /// [`PoseTolerance::DEFAULT`] ([`Self::load_with`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, DriverError> {
        Self::load_with(path, &LoadOptions::default())
    }

    /// Loads `path` as a stream (no line longer than [`crate::MAX_LINE_BYTES`]): with a budget,
    /// a regular file's lines are counted first and a file whose rows would need more memory
    /// than the budget is refused before any row is kept ([`DriverError::TooLarge`]). Rows of
    /// the same movement are averaged when they agree within `options.tolerance`, an error
    /// naming both lines when they do not ([`Self::repeats`]).
    pub fn load_with(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Self, DriverError> {
        let path = path.as_ref();
        let (reader, lines, jsonl) = load::open(path)?;
        let limits = Limits::new(options.budget, lines);
        let (rows, lines) = if jsonl {
            load::parse_jsonl(path, reader, &limits)?
        } else {
            csv::parse_csv(path, reader, &limits)?
        };
        Self::from_parts(path, rows, lines, &options.tolerance)
    }

    /// Bytes one kept row of `dof` joints takes (232 for 6 joints; 215 measured,
    /// docs/BENCHMARKS.md): the observation, its joint vector on the heap with the allocator's
    /// rounding and header, its line number, its index entry, and the row indices the repeat
    /// check sorts.
    pub fn bytes_per_row(dof: usize) -> u64 {
        let heap = (8 * dof as u64).div_ceil(16) * 16 + 16;
        let index = 16;
        let repeat_check = 24;
        (std::mem::size_of::<Observation>() + std::mem::size_of::<usize>()) as u64
            + heap
            + index
            + repeat_check
    }

    /// Parses `text` (named `path` in messages), detecting the format like [`Self::load`].
    pub fn parse(path: impl AsRef<Path>, text: &str) -> Result<Self, DriverError> {
        let path = path.as_ref();
        if text.trim_start().starts_with('{') {
            Self::from_jsonl(path, text)
        } else {
            Self::from_csv(path, text)
        }
    }

    /// Observations given in memory (a caller's own arrays): `name` stands for the file in
    /// messages and row `k` counts as its line `k + 1`. Errors as for a file: no rows, rows
    /// of different joint counts, or rows of one movement that disagree.
    pub fn from_rows(name: impl AsRef<Path>, rows: Vec<Observation>) -> Result<Self, DriverError> {
        let lines = (1..=rows.len()).collect();
        Self::from_parts(name.as_ref(), rows, lines, &PoseTolerance::DEFAULT)
    }

    fn from_parts(
        path: &Path,
        mut rows: Vec<Observation>,
        mut lines: Vec<usize>,
        tolerance: &PoseTolerance,
    ) -> Result<Self, DriverError> {
        let Some(first) = rows.first() else {
            return Err(DriverError::Invalid(format!(
                "{}: no observations",
                path.display()
            )));
        };
        let dof = first.joints.len();
        if let Some(k) = rows.iter().position(|r| r.joints.len() != dof) {
            return Err(DriverError::Line {
                path: path.to_path_buf(),
                line: lines[k],
                reason: format!(
                    "`move` has {} joints, the first observation has {dof}",
                    rows[k].joints.len()
                ),
            });
        }
        let groups = find_repeats(
            rows.len(),
            |i| &rows[i].joints,
            |a, b| tolerance.pose_disagreement(&rows[a].pose, &rows[b].pose),
        )
        .map_err(|c| DriverError::Disagree {
            path: path.to_path_buf(),
            first: lines[c.first],
            second: lines[c.second],
            reason: c.reason,
        })?;
        let repeats = merge_repeats(path, &mut rows, &mut lines, &groups)?;
        let index = JointIndex::new(&rows);
        Ok(Observations {
            rows,
            lines,
            dof,
            path: path.to_path_buf(),
            index,
            repeats,
        })
    }

    /// Parses JSON lines in the record format (`{"move":[…],"pose":[…]}` per line; blank lines
    /// skipped).
    pub fn from_jsonl(path: impl AsRef<Path>, text: &str) -> Result<Self, DriverError> {
        let path = path.as_ref();
        let (rows, lines) = load::parse_jsonl(path, text.as_bytes(), &Limits::NONE)?;
        Self::from_parts(path, rows, lines, &PoseTolerance::DEFAULT)
    }

    /// Parses a CSV table in the plain form of [`crate::campaign`] (see the module notes).
    /// Positions-only rows are an error here: an observation is a pose.
    pub fn from_csv(path: impl AsRef<Path>, text: &str) -> Result<Self, DriverError> {
        let path = path.as_ref();
        let (rows, lines) = csv::parse_csv(path, text.as_bytes(), &Limits::NONE)?;
        Self::from_parts(path, rows, lines, &PoseTolerance::DEFAULT)
    }

    /// The movements the file held more than once, as the line numbers of their rows (in
    /// file order, the groups by their first line): each group agreed within the tolerance and
    /// is one averaged observation ([`Se3::mean`]) at its first line.
    pub fn repeats(&self) -> &[Vec<usize>] {
        &self.repeats
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// All observations, in file order.
    pub fn rows(&self) -> &[Observation] {
        &self.rows
    }

    /// The source line of observation `i`, from 1.
    pub fn line_of(&self, i: usize) -> Option<usize> {
        self.lines.get(i).copied()
    }

    /// The file they came from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of observations.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are none (never true for a loaded file: an empty one is an error).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The index of the first observation, in file order, matching `q` (every joint within
    /// [`JOINT_MATCH`]).
    pub fn find(&self, q: &[f64]) -> Option<usize> {
        self.index.matches(&self.rows, q).first().copied()
    }

    /// Checks that every movement of `plan` has an observation; the error counts the missing
    /// ones and lists the first [`MISSING_SHOWN`] with their plan ids.
    pub fn check_plan(&self, plan: &[Vec<f64>]) -> Result<(), DriverError> {
        let missing: Vec<usize> = (0..plan.len())
            .filter(|&k| self.find(&plan[k]).is_none())
            .collect();
        if missing.is_empty() {
            return Ok(());
        }
        Err(DriverError::Missing {
            path: self.path.clone(),
            missing: missing.len(),
            planned: plan.len(),
            first: missing
                .iter()
                .take(MISSING_SHOWN)
                .map(|&k| (k, plan[k].clone()))
                .collect(),
        })
    }

    /// The observations no movement of `plan` matches (what a least-squares learner could use
    /// beyond the plan).
    pub fn extra(&self, plan: &[Vec<f64>]) -> Vec<&Observation> {
        let mut used = vec![false; self.rows.len()];
        for q in plan {
            if let Some(i) = self.find(q) {
                used[i] = true;
            }
        }
        self.rows
            .iter()
            .zip(used)
            .filter(|(_, u)| !u)
            .map(|(o, _)| o)
            .collect()
    }
}

/// Replaces every group of rows of one movement by one row at the group's first row: the
/// joints of that row, the mean of the poses. Returns the groups as line numbers.
fn merge_repeats(
    path: &Path,
    rows: &mut Vec<Observation>,
    lines: &mut Vec<usize>,
    groups: &[Vec<usize>],
) -> Result<Vec<Vec<usize>>, DriverError> {
    if groups.is_empty() {
        return Ok(Vec::new());
    }
    let mut keep = vec![true; rows.len()];
    let mut as_lines = Vec::with_capacity(groups.len());
    for g in groups {
        let poses: Vec<Se3> = g.iter().map(|&i| rows[i].pose).collect();
        rows[g[0]].pose = Se3::mean(&poses).map_err(|e| DriverError::Line {
            path: path.to_path_buf(),
            line: lines[g[0]],
            reason: format!("cannot average the {} rows of this movement: {e}", g.len()),
        })?;
        for &i in &g[1..] {
            keep[i] = false;
        }
        as_lines.push(g.iter().map(|&i| lines[i]).collect());
    }
    let mut k = 0;
    rows.retain(|_| {
        k += 1;
        keep[k - 1]
    });
    let mut k = 0;
    lines.retain(|_| {
        k += 1;
        keep[k - 1]
    });
    Ok(as_lines)
}

/// Recorded observations behind the [`Robot`] trait: a request is answered by the first
/// observation (in file order) whose joints are all within [`JOINT_MATCH`]; a request with
/// none is an error naming the joints. Every answered request counts as a movement.
#[derive(Debug, Clone)]
pub struct ObservationRobot {
    observations: Observations,
    limits: Vec<(f64, f64)>,
    used: Vec<bool>,
    movements: usize,
}

impl ObservationRobot {
    /// Answers from `observations`; `limits` are the joint limits (`--ranges`), or unbounded
    /// when `None`.
    pub fn new(
        observations: Observations,
        limits: Option<Vec<(f64, f64)>>,
    ) -> Result<Self, DriverError> {
        let dof = observations.dof();
        let limits = limits.unwrap_or_else(|| vec![(f64::NEG_INFINITY, f64::INFINITY); dof]);
        if limits.len() != dof {
            return Err(DriverError::Invalid(format!(
                "{} limits for observations of {dof} joints",
                limits.len()
            )));
        }
        Ok(ObservationRobot {
            used: vec![false; observations.len()],
            observations,
            limits,
            movements: 0,
        })
    }

    /// The observations.
    pub fn observations(&self) -> &Observations {
        &self.observations
    }

    /// The observations no request has used so far (after learning: the extra rows).
    pub fn unused(&self) -> Vec<&Observation> {
        self.observations
            .rows()
            .iter()
            .zip(&self.used)
            .filter(|(_, u)| !**u)
            .map(|(o, _)| o)
            .collect()
    }
}

impl Robot for ObservationRobot {
    fn dof(&self) -> usize {
        self.observations.dof()
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.limits.clone()
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        check_joints(q, &self.limits)?;
        let i = self.observations.find(q).ok_or_else(|| RobotError::Link {
            message: format!(
                "no observation of the movement {} in {} (a row matches when every joint is within 1e-9)",
                show_joints(q),
                self.observations.path().display()
            ),
        })?;
        self.used[i] = true;
        self.movements += 1;
        Ok(self.observations.rows()[i].pose)
    }

    fn movements(&self) -> usize {
        self.movements
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinedec_lie::{Matrix3, Vector3};
    use nalgebra::UnitQuaternion;

    fn csv(text: &str) -> Result<Observations, DriverError> {
        Observations::from_csv("obs.csv", text)
    }

    #[test]
    fn quaternion_and_matrix_tables_give_the_same_pose() {
        let r = kinedec_lie::so3::exp(&Vector3::new(0.2, 0.4, -0.3));
        let q = UnitQuaternion::from_matrix(&r);
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let a = csv(&format!(
            "q1,q2,x,y,z,qw,qx,qy,qz\n0.5,-0.25,0.1,0.2,0.3,{w},{x},{y},{z}\n"
        ))
        .unwrap();
        let m: Vec<String> = (0..9).map(|k| r[(k / 3, k % 3)].to_string()).collect();
        let b = csv(&format!(
            "Q2, q1, r11,r12,r13,r21,r22,r23,r31,r32,r33, x,y,z\n-0.25,0.5,{},0.1,0.2,0.3\n",
            m.join(",")
        ))
        .unwrap();
        for o in [&a, &b] {
            assert_eq!(o.rows()[0].joints, vec![0.5, -0.25]);
            assert!((o.rows()[0].pose.rotation() - r).norm() < 1e-12);
            assert_eq!(o.rows()[0].pose.translation(), &Vector3::new(0.1, 0.2, 0.3));
        }
    }

    #[test]
    fn bad_tables_name_the_line() {
        let head = "q1,x,y,z,qw,qx,qy,qz\n";
        let check = |body: &str, expect: &str| {
            let e = csv(&format!("{head}{body}")).unwrap_err().to_string();
            assert!(e.contains(expect), "{e:?} lacks {expect:?}");
        };
        check(
            "0,0,0,0,1,0,0,0\n0,0,0,1,0,0\n",
            "obs.csv:3: 6 columns, the header has 8",
        );
        check(
            "0,0,0,zero,1,0,0,0\n",
            "obs.csv:2: column z = \"zero\" is not a number",
        );
        check("0,0,0,0,1.1,0,0,0\n", "obs.csv:2: quaternion");
        check(
            "0,0,0,0,nan,0,0,0\n",
            "obs.csv:2: column qw = nan is not finite",
        );
        // Within 1e-6 of unit norm: normalised.
        let ok = csv(&format!("{head}0,0,0,0,1.0000005,0,0,0\n")).unwrap();
        assert_eq!(ok.rows()[0].pose.rotation(), &Matrix3::identity());
        let e = csv("q1,q3,x,y,z,qw,qx,qy,qz\n").unwrap_err().to_string();
        assert!(e.contains("unknown column(s) [\"q3\"]"), "{e}");
        let e = csv("q1,x,y,z,qw,qx,qy,qz,r11\n").unwrap_err().to_string();
        assert!(e.contains("one set only"), "{e}");
    }

    #[test]
    fn plans_are_checked_up_front() {
        let mut text = String::from("q1,q2,x,y,z,qw,qx,qy,qz\n");
        for i in 0..10 {
            text += &format!("{},{},{i},0,0,1,0,0,0\n", i as f64 * 0.1, 0.5);
        }
        let o = csv(&text).unwrap();
        // Rows in any order, matched within 1e-9.
        let plan: Vec<Vec<f64>> = (0..10)
            .rev()
            .map(|i| vec![i as f64 * 0.1 + 5e-10, 0.5])
            .collect();
        assert!(o.check_plan(&plan).is_ok());
        assert!(o.extra(&plan).is_empty());
        let mut plan: Vec<Vec<f64>> = (0..4).map(|i| vec![i as f64 * 0.1, 0.5]).collect();
        plan.extend((0..7).map(|i| vec![i as f64, -0.5]));
        let e = o.check_plan(&plan).unwrap_err();
        let DriverError::Missing {
            missing,
            planned,
            first,
            ..
        } = &e
        else {
            panic!("{e:?}")
        };
        assert_eq!((*missing, *planned, first.len()), (7, 11, MISSING_SHOWN));
        assert_eq!(first[0], (4, vec![0.0, -0.5]));
        assert!(
            e.to_string()
                .starts_with("7 of 11 planned movements have no observation in obs.csv")
        );
        assert_eq!(o.extra(&plan).len(), 6);
        let mut robot = ObservationRobot::new(o, None).unwrap();
        assert_eq!(
            robot.move_and_observe(&[0.3, 0.5]).unwrap().translation().x,
            3.0
        );
        assert!(robot.move_and_observe(&[0.3 + 2e-9, 0.5]).is_err());
        assert_eq!(robot.movements(), 1);
        assert_eq!(robot.unused().len(), 9);
    }

    #[test]
    fn repeated_movements_are_averaged_or_refused_naming_both_lines() {
        let head = "q1,q2,x,y,z,qw,qx,qy,qz\n";
        let o = csv(&format!(
            "{head}0.1,0.2,1.0,0,0,1,0,0,0\n0.3,0.2,5,0,0,1,0,0,0\n0.1,0.2,1.0004,0,0,1,0,0,0\n"
        ))
        .unwrap();
        assert_eq!(o.len(), 2);
        assert_eq!(o.repeats(), &[vec![2, 4]]);
        assert!((o.rows()[0].pose.translation().x - 1.0002).abs() < 1e-12);
        assert_eq!(o.line_of(1), Some(3));
        let e = csv(&format!(
            "{head}0.1,0.2,1.0,0,0,1,0,0,0\n0.3,0.2,5,0,0,1,0,0,0\n0.1,0.2,2.0,0,0,1,0,0,0\n"
        ))
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "obs.csv: lines 2 and 4 record the same movement (every joint within 1e-9) but \
             disagree: positions 1000.000 mm apart (the tolerance is 1.000 mm)"
        );
        let a = crate::record_line(&[0.1], &Se3::identity());
        let b = crate::record_line(&[0.1], &Se3::from_rotation_z(0.5));
        let e = Observations::from_jsonl("obs.jsonl", &format!("{a}\n\n{b}\n")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("obs.jsonl: lines 1 and 3 record the same movement"),
            "{e}"
        );
    }

    #[test]
    fn a_table_without_its_header_says_so() {
        let e = csv("-1.0,-1.0,0,0,0,1,0,0,0\n").unwrap_err().to_string();
        assert!(
            e.starts_with(
                "obs.csv:1: the header row is missing: the first row holds numbers (-1.0, …)"
            ),
            "{e}"
        );
    }

    #[test]
    fn the_budget_is_checked_from_the_line_count_before_rows_are_kept() {
        let dir = std::env::temp_dir().join(format!("kinedec-obs-budget-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("big.csv");
        let mut text = String::from("q1,q2,x,y,z,qw,qx,qy,qz\n");
        for i in 0..1000 {
            text += &format!("{},0.5,{i},0,0,1,0,0,0\n", i as f64 * 1e-3);
        }
        std::fs::write(&path, &text).unwrap();
        let per_row = Observations::bytes_per_row(2);
        let options = |max_bytes| LoadOptions {
            budget: Some(ObservationBudget {
                max_bytes,
                extra_bytes_per_row: 0,
            }),
            ..LoadOptions::default()
        };
        let ok = Observations::load_with(&path, &options(1001 * per_row)).unwrap();
        assert_eq!(ok.len(), 1000);
        let e = Observations::load_with(&path, &options(1000 * per_row)).unwrap_err();
        assert!(
            matches!(
                e,
                DriverError::TooLarge {
                    rows: 1001,
                    up_front: true,
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(
            e.to_string()
                .contains("1001 lines of observations of 2 joints"),
            "{e}"
        );
        // A line beyond the cap is refused by the counting pass, whatever comes after.
        let zeros = dir.join("zeros.csv");
        let f = std::fs::File::create(&zeros).unwrap();
        f.set_len(1 << 30).unwrap();
        drop(f);
        let e = Observations::load(&zeros).unwrap_err().to_string();
        assert!(
            e.contains("zeros.csv:1: the line is longer than 1048576 bytes"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
