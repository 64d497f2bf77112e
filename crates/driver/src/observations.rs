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

use crate::campaign::{Campaign, Mapping, Measurement, ReadOptions};
use crate::error::show_joints;
use crate::record::parse_record_line;
use crate::{DriverError, JOINT_MATCH};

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
}

impl Observations {
    /// Loads `path`: JSON lines in the record format when its first non-blank character is
    /// `{`, CSV with a header otherwise.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, DriverError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| DriverError::File {
            path: path.to_path_buf(),
            what: "cannot read the observation file",
            source,
        })?;
        Self::parse(path, &text)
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
    /// messages and row `k` counts as its line `k + 1`. Errors as for a file: no rows, or rows
    /// of different joint counts.
    pub fn from_rows(name: impl AsRef<Path>, rows: Vec<Observation>) -> Result<Self, DriverError> {
        let lines = (1..=rows.len()).collect();
        Self::from_parts(name.as_ref(), rows, lines)
    }

    fn from_parts(
        path: &Path,
        rows: Vec<Observation>,
        lines: Vec<usize>,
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
        let index = JointIndex::new(&rows);
        Ok(Observations {
            rows,
            lines,
            dof,
            path: path.to_path_buf(),
            index,
        })
    }

    /// Parses JSON lines in the record format (`{"move":[…],"pose":[…]}` per line; blank lines
    /// skipped).
    pub fn from_jsonl(path: impl AsRef<Path>, text: &str) -> Result<Self, DriverError> {
        let path = path.as_ref();
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for (i, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let obs = parse_record_line(line).map_err(|e| DriverError::Line {
                path: path.to_path_buf(),
                line: i + 1,
                reason: e.to_string(),
            })?;
            rows.push(obs);
            lines.push(i + 1);
        }
        Self::from_parts(path, rows, lines)
    }

    /// Parses a CSV table in the plain form of [`crate::campaign`] (see the module notes).
    /// Positions-only rows are an error here: an observation is a pose.
    pub fn from_csv(path: impl AsRef<Path>, text: &str) -> Result<Self, DriverError> {
        let path = path.as_ref();
        let table = Campaign::from_reader(
            path,
            text.as_bytes(),
            &Mapping::plain(),
            ReadOptions::default(),
        )?;
        let mut rows = Vec::with_capacity(table.rows.len());
        let mut lines = Vec::with_capacity(table.rows.len());
        for row in table.rows {
            let Measurement::Pose(pose) = row.measurement else {
                return Err(DriverError::Line {
                    path: path.to_path_buf(),
                    line: row.line,
                    reason: "positions only (no qw, qx, qy, qz or r11 … r33): an observation of a movement needs the pose".into(),
                });
            };
            rows.push(Observation {
                joints: row.joints,
                pose,
            });
            lines.push(row.line);
        }
        Self::from_parts(path, rows, lines)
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
}
