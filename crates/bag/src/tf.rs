//! A frame pair looked up in `/tf` and `/tf_static`.
//!
//! The transforms of a bag form a tree of frames. The pose of `child` in `parent` is the
//! product of the transforms along the path between them (inverted where the path runs
//! against an edge). A tracker's pose must come from exactly one moving transform on that path
//! (the tracker's, on `/tf`), every other edge being static (`/tf_static`: the tracker's frame
//! in the robot's, the marker's offset on the tool): the sample times are then that
//! transform's stamps, and no interpolation between two moving transforms' stamps is needed.

use std::collections::{BTreeMap, HashMap, VecDeque};

use kinedec_lie::Se3;

use crate::cdr::Transform;

/// One step of the frame graph from a frame: the neighbour, the edge, whether the step runs
/// along it (parent to child), whether it moves.
type Step<'a> = (&'a str, &'a (String, String), bool, bool);

/// The frame graph as pass one of the bag found it.
#[derive(Debug, Default)]
pub(crate) struct Frames {
    /// `(parent, child)` → `parent_T_child` of the static transforms.
    pub(crate) fixed: BTreeMap<(String, String), Se3>,
    /// `(parent, child)` → stamp range of the moving transforms.
    pub(crate) moving: BTreeMap<(String, String), (f64, f64)>,
}

/// The path from `parent` to `child`: the poses before and after the one moving edge, and
/// that edge with its direction.
#[derive(Debug, Clone)]
pub(crate) struct Lookup {
    pub(crate) before: Se3,
    pub(crate) edge: (String, String),
    pub(crate) inverted: bool,
    pub(crate) after: Se3,
}

impl Lookup {
    /// The pose of the pair from one message of the moving edge.
    pub(crate) fn pose(&self, edge_pose: &Se3) -> Se3 {
        let middle = if self.inverted {
            edge_pose.inverse()
        } else {
            *edge_pose
        };
        self.before * middle * self.after
    }
}

impl Frames {
    /// Records the transforms of one message of `/tf` (`fixed` false) or `/tf_static`.
    pub(crate) fn add(
        &mut self,
        transforms: &[Transform],
        fixed: bool,
        stamp: impl Fn(f64) -> f64,
    ) {
        for t in transforms {
            let key = (t.header.frame_id.clone(), t.child.clone());
            if fixed {
                self.fixed.insert(key, t.pose);
            } else {
                let s = stamp(t.header.stamp);
                let range = self.moving.entry(key).or_insert((s, s));
                range.0 = range.0.min(s);
                range.1 = range.1.max(s);
            }
        }
    }

    /// Every frame named, for messages.
    pub(crate) fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .fixed
            .keys()
            .chain(self.moving.keys())
            .flat_map(|(a, b)| [a.clone(), b.clone()])
            .collect();
        names.sort();
        names.dedup();
        names
    }

    /// The path from `parent` to `child`, or why there is none usable.
    pub(crate) fn lookup(&self, parent: &str, child: &str) -> Result<Lookup, String> {
        // Undirected adjacency: frame → (neighbour, edge key, forward, moving).
        let mut adj: HashMap<&str, Vec<Step<'_>>> = HashMap::new();
        for (key, moving) in self
            .fixed
            .keys()
            .map(|k| (k, false))
            .chain(self.moving.keys().map(|k| (k, true)))
        {
            adj.entry(&key.0)
                .or_default()
                .push((&key.1, key, true, moving));
            adj.entry(&key.1)
                .or_default()
                .push((&key.0, key, false, moving));
        }
        for frame in [parent, child] {
            if !adj.contains_key(frame) {
                return Err(format!(
                    "no transform names the frame {frame:?} (frames: {:?})",
                    self.names()
                ));
            }
        }
        // Breadth-first search from the parent.
        let mut came: HashMap<&str, Step<'_>> = HashMap::new();
        let mut queue = VecDeque::from([parent]);
        while let Some(f) = queue.pop_front() {
            if f == child {
                break;
            }
            for &(n, key, forward, moving) in &adj[f] {
                if n != parent && !came.contains_key(n) {
                    came.insert(n, (f, key, forward, moving));
                    queue.push_back(n);
                }
            }
        }
        if !came.contains_key(child) && parent != child {
            return Err(format!(
                "the frames {parent:?} and {child:?} are not linked by the bag's transforms"
            ));
        }
        // Walk back from the child: the edges in parent→child order.
        let mut steps = Vec::new();
        let mut f = child;
        while f != parent {
            let (prev, key, forward, moving) = came[f];
            steps.push((key, forward, moving));
            f = prev;
        }
        steps.reverse();
        let moving: Vec<&(String, String)> = steps.iter().filter(|s| s.2).map(|s| s.0).collect();
        if moving.len() != 1 {
            return Err(format!(
                "the path from {parent:?} to {child:?} has {} moving (/tf) transforms {moving:?}; \
                 kinedec needs exactly one (the tracker's), every other one on /tf_static",
                moving.len()
            ));
        }
        let mut before = Se3::identity();
        let mut after = Se3::identity();
        let mut edge = None;
        for (key, forward, is_moving) in steps {
            if is_moving {
                edge = Some((key.clone(), !forward));
                continue;
            }
            let t = self.fixed[key];
            let t = if forward { t } else { t.inverse() };
            if edge.is_none() {
                before = before * t;
            } else {
                after = after * t;
            }
        }
        let (edge, inverted) = edge.expect("one moving edge");
        Ok(Lookup {
            before,
            edge,
            inverted,
            after,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cdr::Header;
    use kinedec_lie::Vector3;

    fn tf(parent: &str, child: &str, pose: Se3) -> Transform {
        Transform {
            header: Header {
                stamp: 1.0,
                frame_id: parent.into(),
            },
            child: child.into(),
            pose,
        }
    }

    #[test]
    fn composes_statics_around_the_moving_edge() {
        let a = Se3::from_rotation_z(0.3) * Se3::from_translation(Vector3::new(1.0, 0.0, 0.0));
        let b = Se3::from_translation(Vector3::new(0.0, 0.0, 0.1));
        let m = Se3::from_rotation_z(-0.7) * Se3::from_translation(Vector3::new(0.2, 0.5, 0.0));
        let mut frames = Frames::default();
        // world -> mocap (static), rigid_body -> mocap... the tracker publishes mocap -> body,
        // the tool sits below the body (static).
        frames.add(
            &[tf("world", "mocap", a), tf("body", "tool", b)],
            true,
            |s| s,
        );
        frames.add(&[tf("mocap", "body", m)], false, |s| s);
        let l = frames.lookup("world", "tool").unwrap();
        let got = l.pose(&m);
        assert!((got.to_homogeneous() - (a * m * b).to_homogeneous()).norm() < 1e-12);
        // Against the edges: tool in world's inverse.
        let back = frames.lookup("tool", "world").unwrap();
        assert!(back.inverted);
        let got = back.pose(&m);
        assert!((got.to_homogeneous() - (a * m * b).inverse().to_homogeneous()).norm() < 1e-12);
        assert!(
            frames
                .lookup("world", "mocap")
                .unwrap_err()
                .contains("0 moving")
        );
        assert!(
            frames
                .lookup("world", "camera")
                .unwrap_err()
                .contains("camera")
        );
    }
}
