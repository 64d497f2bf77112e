//! Loading a [`SerialChain`] from a URDF file: the chain between a base and a tip link,
//! fixed joints folded into their neighbours, everything that is not kinematics ignored.
//!
//! Two passes. The structural [`crate::scan`] pass (quick-xml events) gives line numbers,
//! finds duplicate names, missing elements, unknown joint types and malformed numbers, and
//! cuts out the kinematic skeleton; `urdf-rs` then parses the skeleton into numbers (origins,
//! axes with URDF's default `1 0 0`, limits, URDF 1.1 quaternion origins). What `urdf-rs`
//! alone does *not* report, and why the scan exists: a missing `<limit>` (it substitutes
//! `0 0`), duplicate link names, non-numbers next to numbers (`xyz="0 0 0 x"` is read as
//! `0 0 0`), NaN values, and any line number.

use std::collections::HashMap;
use std::path::Path;

use kinedec_lie::{Se3, Vector3};

use crate::joint::{ChainJoint, JointType, xyz_rpy};
use crate::scan::{JointDecl, scan};
use crate::{ChainDescription, ChainError, SerialChain};

/// Links listed in an unknown-link error.
const MAX_LISTED_LINKS: usize = 20;

impl SerialChain {
    /// The chain of the URDF in `text` from link `base` to link `tip`.
    ///
    /// `base = None` takes the root link (an error if the file has several), `tip = None` the
    /// only leaf link below the base (an error listing them if there are several). The pose
    /// is the tip link's frame in the base link's frame; joints are ordered from base to tip.
    /// Fixed joints are folded into the neighbouring transforms; links and joints off the
    /// path are ignored, and so is every element other than `<link>` names and `<joint>`
    /// kinematics. A missing `<axis>` is `1 0 0`, a missing `<origin>` the identity.
    ///
    /// ```
    /// use kinedec_chain::SerialChain;
    /// let urdf = r#"<robot name="two">
    ///   <link name="base"/> <link name="upper"/> <link name="tool0"/>
    ///   <joint name="shoulder" type="revolute">
    ///     <parent link="base"/> <child link="upper"/> <axis xyz="0 0 1"/>
    ///     <limit lower="-1" upper="1" effort="1" velocity="1"/>
    ///   </joint>
    ///   <joint name="flange" type="fixed">
    ///     <parent link="upper"/> <child link="tool0"/> <origin xyz="0.5 0 0"/>
    ///   </joint>
    /// </robot>"#;
    /// let chain = SerialChain::from_urdf_str(urdf, None, None)?;
    /// assert_eq!(chain.dof(), 1);
    /// assert_eq!(chain.joints()[0].name, "shoulder");
    /// let p = *chain.fk(&[std::f64::consts::FRAC_PI_2])?.translation();
    /// assert!((p.y - 0.5).abs() < 1e-12);
    /// # Ok::<(), kinedec_chain::ChainError>(())
    /// ```
    pub fn from_urdf_str(
        text: &str,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Self, ChainError> {
        load(text, base, tip)
    }

    /// [`SerialChain::from_urdf_str`] on the file at `path`.
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Self, ChainError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ChainError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        load(&text, base, tip)
    }
}

/// The joint tree of a scanned file.
struct Tree<'a> {
    links: Vec<&'a str>,
    joints: &'a [JointDecl],
    /// Child link → index of the joint that has it as child.
    parent_joint: HashMap<&'a str, usize>,
    /// Parent link → indices of its joints, in file order.
    child_joints: HashMap<&'a str, Vec<usize>>,
}

impl<'a> Tree<'a> {
    fn new(links: Vec<&'a str>, joints: &'a [JointDecl]) -> Result<Self, ChainError> {
        let declared: std::collections::HashSet<&str> = links.iter().copied().collect();
        let mut parent_joint = HashMap::new();
        let mut child_joints: HashMap<&str, Vec<usize>> = HashMap::new();
        for (k, j) in joints.iter().enumerate() {
            let (parent, child) = (j.parent.as_deref(), j.child.as_deref());
            for (role, link) in [("parent", parent), ("child", child)] {
                let link = link.unwrap_or_default();
                if !declared.contains(link) {
                    return Err(ChainError::UndeclaredLink {
                        joint: j.name.clone(),
                        link: link.to_owned(),
                        role,
                        line: j.line,
                    });
                }
            }
            let (parent, child) = (parent.unwrap_or_default(), child.unwrap_or_default());
            if let Some(&first) = parent_joint.get(child) {
                let first: &JointDecl = &joints[first];
                return Err(ChainError::TwoParents {
                    link: child.to_owned(),
                    first: first.name.clone(),
                    second: j.name.clone(),
                });
            }
            parent_joint.insert(child, k);
            child_joints.entry(parent).or_default().push(k);
        }
        let tree = Tree {
            links,
            joints,
            parent_joint,
            child_joints,
        };
        tree.check_acyclic()?;
        Ok(tree)
    }

    fn parent_link(&self, link: &str) -> Option<&'a str> {
        self.parent_joint
            .get(link)
            .and_then(|&k| self.joints[k].parent.as_deref())
    }

    /// Every link reaches a root. Linear in the links: each walk up stops at a link already
    /// known to reach a root, and every link it passed is then known too (a walk per link to
    /// the root would be quadratic in a long chain).
    fn check_acyclic(&self) -> Result<(), ChainError> {
        let mut reaches_root: std::collections::HashSet<&str> =
            std::collections::HashSet::with_capacity(self.links.len());
        let mut walk: Vec<&str> = Vec::new();
        for &start in &self.links {
            let mut link = start;
            walk.clear();
            // Each link has one parent, so a walk longer than the links has gone round.
            loop {
                if reaches_root.contains(link) {
                    break;
                }
                walk.push(link);
                match self.parent_link(link) {
                    Some(p) if walk.len() <= self.links.len() => link = p,
                    Some(_) => {
                        return Err(ChainError::Cycle {
                            link: link.to_owned(),
                        });
                    }
                    None => break,
                }
            }
            reaches_root.extend(walk.iter().copied());
        }
        Ok(())
    }

    fn roots(&self) -> Vec<&'a str> {
        self.links
            .iter()
            .copied()
            .filter(|l| !self.parent_joint.contains_key(l))
            .collect()
    }

    /// Leaf links below `base` (depth first, file order).
    fn leaves_below(&self, base: &'a str) -> Vec<&'a str> {
        let mut leaves = Vec::new();
        let mut todo = vec![base];
        while let Some(link) = todo.pop() {
            match self.child_joints.get(link) {
                Some(ks) if !ks.is_empty() => {
                    for &k in ks.iter().rev() {
                        if let Some(child) = self.joints[k].child.as_deref() {
                            todo.push(child);
                        }
                    }
                }
                _ => leaves.push(link),
            }
        }
        leaves
    }

    /// The joints from `base` down to `tip`, base first.
    fn path(&self, base: &str, tip: &str) -> Result<Vec<usize>, ChainError> {
        let mut path = Vec::new();
        let mut link = tip;
        while link != base {
            match self.parent_joint.get(link) {
                Some(&k) => {
                    path.push(k);
                    link = self.joints[k].parent.as_deref().unwrap_or_default();
                }
                None => {
                    return Err(ChainError::TipNotBelowBase {
                        tip: tip.to_owned(),
                        base: base.to_owned(),
                    });
                }
            }
        }
        path.reverse();
        Ok(path)
    }

    fn known(&self, link: &str, role: &'static str) -> Result<&'a str, ChainError> {
        self.links
            .iter()
            .copied()
            .find(|&l| l == link)
            .ok_or_else(|| {
                let mut known: Vec<&str> =
                    self.links.iter().copied().take(MAX_LISTED_LINKS).collect();
                if self.links.len() > MAX_LISTED_LINKS {
                    known.push("…");
                }
                ChainError::UnknownLink {
                    link: link.to_owned(),
                    role,
                    known: known.join(", "),
                }
            })
    }
}

fn load(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<SerialChain, ChainError> {
    let scanned = scan(text)?;
    let links: Vec<&str> = scanned.links.iter().map(|l| l.name.as_str()).collect();
    let tree = Tree::new(links, &scanned.joints)?;
    let base = match base {
        Some(b) => tree.known(b, "base")?,
        None => match tree.roots().as_slice() {
            [root] => root,
            [] => {
                return Err(ChainError::Xml {
                    line: 1,
                    message: "the robot declares no link".into(),
                });
            }
            roots => {
                return Err(ChainError::SeveralRoots {
                    roots: roots.join(", "),
                });
            }
        },
    };
    let tip = match tip {
        Some(t) => tree.known(t, "tip")?,
        None => match tree.leaves_below(base).as_slice() {
            [leaf] => leaf,
            leaves => {
                return Err(ChainError::SeveralLeaves {
                    base: base.to_owned(),
                    leaves: leaves.join(", "),
                });
            }
        },
    };
    let path = tree.path(base, tip)?;
    // The chain's joints are checked before urdf-rs sees the file, so that their errors
    // name them and their line.
    for &k in &path {
        check_on_chain(&scanned.joints[k])?;
    }
    let robot = urdf_rs::read_from_string(&scanned.skeleton).map_err(|e| ChainError::Urdf {
        message: e.to_string(),
    })?;
    let by_name: HashMap<&str, &urdf_rs::Joint> =
        robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    let mut acc = Se3::identity();
    let mut joints = Vec::new();
    for &k in &path {
        let decl = &scanned.joints[k];
        let Some(j) = by_name.get(decl.name.as_str()) else {
            return Err(ChainError::Urdf {
                message: format!("joint `{}` went missing in urdf-rs", decl.name),
            });
        };
        let origin = acc * xyz_rpy(j.origin.xyz.0, j.origin.rpy.0);
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                acc = origin;
                continue;
            }
            urdf_rs::JointType::Revolute => JointType::Revolute,
            urdf_rs::JointType::Continuous => JointType::Continuous,
            urdf_rs::JointType::Prismatic => JointType::Prismatic,
            _ => {
                return Err(ChainError::UnsupportedJoint {
                    joint: decl.name.clone(),
                    kind: decl.kind.clone(),
                    line: decl.line,
                });
            }
        };
        let axis = Vector3::from(j.axis.xyz.0);
        if !axis.norm().is_finite() || axis.norm() <= 1e-9 {
            return Err(ChainError::ZeroAxis {
                joint: decl.name.clone(),
                axis: j.axis.xyz.0,
                line: decl.line,
            });
        }
        let mut joint = ChainJoint::new(decl.name.clone(), kind, origin, axis);
        if kind != JointType::Continuous {
            let (lower, upper) = (j.limit.lower, j.limit.upper);
            if lower.is_nan() || upper.is_nan() || lower > upper {
                return Err(ChainError::InvalidLimits {
                    joint: decl.name.clone(),
                    lower,
                    upper,
                });
            }
            joint = joint.with_limits(lower, upper);
        }
        joints.push(joint);
        acc = Se3::identity();
    }
    if joints.is_empty() {
        return Err(ChainError::NoMovingJoint {
            base: base.to_owned(),
            tip: tip.to_owned(),
        });
    }
    SerialChain::try_from(ChainDescription {
        name: robot.name.clone(),
        base_link: base.to_owned(),
        tip_link: tip.to_owned(),
        base: Se3::identity(),
        joints,
        tip: acc,
        tool: Se3::identity(),
    })
}

/// What a joint on the chain must satisfy beyond the file being valid.
fn check_on_chain(j: &JointDecl) -> Result<(), ChainError> {
    match j.kind.as_str() {
        "floating" | "planar" => {
            return Err(ChainError::UnsupportedJoint {
                joint: j.name.clone(),
                kind: j.kind.clone(),
                line: j.line,
            });
        }
        "fixed" => return Ok(()),
        _ => {}
    }
    if let Some(leader) = &j.mimic {
        return Err(ChainError::MimicJoint {
            joint: j.name.clone(),
            leader: leader.clone(),
            line: j.line,
        });
    }
    let kind = match j.kind.as_str() {
        "revolute" => "revolute",
        "prismatic" => "prismatic",
        _ => return Ok(()),
    };
    if !j.has_limit {
        return Err(ChainError::MissingLimit {
            joint: j.name.clone(),
            kind,
            line: j.line,
        });
    }
    Ok(())
}
