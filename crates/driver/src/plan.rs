//! Movement plans: [`PlanRecorder`] is a robot that only writes down what it is asked, so
//! running a learner on it lists the movements that learning will need ("plan, record,
//! learn").
//!
//! This works because the movements offline learning requests (Algorithms 1 and 2, and the
//! per-sample-prefix variant) depend only on the learners' training inputs, the ranges, the
//! reference, the prefix and the random generator — never on the observed poses — so a
//! placeholder pose gives the same sequence as the real robot. A caller who cannot be sure of
//! that for some learner (one whose fitting draws a data-dependent number of random values
//! before a later block chooses random inputs) can run the plan twice with two different
//! placeholders ([`PlanRecorder::with_placeholder`]) and compare.

use std::collections::HashSet;

use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError, check_joints};

use crate::DriverError;
use crate::protocol::{ProtocolError, Request, parse_request};

/// A robot that records the movements requested (each distinct joint vector once, in order,
/// like the core's observer) and answers every one with a placeholder pose.
#[derive(Debug, Clone)]
pub struct PlanRecorder {
    limits: Vec<(f64, f64)>,
    moves: Vec<Vec<f64>>,
    seen: HashSet<Vec<u64>>,
    placeholder: Se3,
}

impl PlanRecorder {
    /// A recorder for `limits.len()` joints (the `--ranges`; unbounded joints are allowed
    /// here, learning then needs explicit ranges); the placeholder is the identity pose.
    pub fn new(limits: Vec<(f64, f64)>) -> Result<Self, DriverError> {
        if limits.is_empty() {
            return Err(DriverError::Invalid(
                "a plan needs at least one joint".into(),
            ));
        }
        if let Some((j, &(lo, hi))) = limits
            .iter()
            .enumerate()
            .find(|(_, (lo, hi))| lo.is_nan() || hi.is_nan() || lo > hi)
        {
            return Err(DriverError::Invalid(format!(
                "joint {j}: limits [{lo}, {hi}] are not an interval"
            )));
        }
        Ok(PlanRecorder {
            limits,
            moves: Vec::new(),
            seen: HashSet::new(),
            placeholder: Se3::identity(),
        })
    }

    /// Answers with `pose` instead of the identity.
    pub fn with_placeholder(mut self, pose: Se3) -> Self {
        self.placeholder = pose;
        self
    }

    /// The movements requested so far, in order.
    pub fn plan(&self) -> &[Vec<f64>] {
        &self.moves
    }

    /// The movements requested, in order.
    pub fn into_plan(self) -> Vec<Vec<f64>> {
        self.moves
    }
}

impl Robot for PlanRecorder {
    fn dof(&self) -> usize {
        self.limits.len()
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.limits.clone()
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        check_joints(q, &self.limits)?;
        if self.seen.insert(q.iter().map(|v| v.to_bits()).collect()) {
            self.moves.push(q.to_vec());
        }
        Ok(self.placeholder)
    }

    fn movements(&self) -> usize {
        self.moves.len()
    }
}

/// The plan as text: one `{"id":k,"move":[…]}` line per movement, `k` from 0.
pub fn plan_lines(plan: &[Vec<f64>]) -> String {
    let mut out = String::new();
    for (id, q) in plan.iter().enumerate() {
        out += &Request {
            id: id as u64,
            joints: q.clone(),
        }
        .to_line();
        out.push('\n');
    }
    out
}

/// Reads plan text (as written by [`plan_lines`]) for a robot with `dof` joints: ids must be
/// 0, 1, 2, … in order. `name` is used in messages.
pub fn parse_plan(name: &str, text: &str, dof: usize) -> Result<Vec<Vec<f64>>, DriverError> {
    let mut plan = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bad = |reason: String| DriverError::Line {
            path: name.into(),
            line: i + 1,
            reason,
        };
        let r = parse_request(line, dof).map_err(|e| bad(e.to_string()))?;
        if r.id != plan.len() as u64 {
            return Err(bad(ProtocolError::WrongId {
                got: r.id.to_string(),
                expected: plan.len() as u64,
            }
            .to_string()));
        }
        plan.push(r.joints);
    }
    Ok(plan)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plans_dedup_and_read_back() {
        let mut p = PlanRecorder::new(vec![(-1.0, 1.0), (0.0, 2.0)]).unwrap();
        for q in [[0.0, 1.0], [0.5, 1.0], [0.0, 1.0], [-0.0, 1.0]] {
            assert_eq!(p.move_and_observe(&q).unwrap(), Se3::identity());
        }
        assert!(p.move_and_observe(&[2.0, 1.0]).is_err());
        // -0.0 and 0.0 differ bitwise, as in the core's observer.
        assert_eq!(p.movements(), 3);
        let text = plan_lines(p.plan());
        assert_eq!(text.lines().next(), Some(r#"{"id":0,"move":[0.0,1.0]}"#));
        assert_eq!(parse_plan("plan", &text, 2).unwrap(), p.plan());
        let e = parse_plan("plan", &text.replace("\"id\":1", "\"id\":5"), 2).unwrap_err();
        assert_eq!(e.to_string(), "plan:2: answer has id 5, expected 1");
    }
}
