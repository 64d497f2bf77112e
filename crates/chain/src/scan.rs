//! The structural pass over a URDF file that `urdf-rs` does not make: line numbers, duplicate
//! names, the presence of `<limit>`, `<axis>` and `<mimic>`, joint types and the syntax of
//! every number of a joint — on the events of `quick-xml` (the XML parser is quick-xml's;
//! this pass only looks at the elements it reports).
//!
//! It also cuts out the kinematic skeleton (the `<robot>` tag, the link names and the
//! top-level `<joint>` elements) that is then handed to `urdf-rs`, so that visuals,
//! collisions, inertials, materials, transmissions, `ros2_control` and anything else cannot
//! make the kinematics fail.

use std::ops::Range;

use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;

use crate::ChainError;

/// A `<link>` of the robot.
#[derive(Debug, Clone)]
pub(crate) struct LinkDecl {
    pub name: String,
    pub line: usize,
}

/// A top-level `<joint>` of the robot, as far as the scan sees it.
#[derive(Debug, Clone, Default)]
pub(crate) struct JointDecl {
    pub name: String,
    pub line: usize,
    pub kind: String,
    pub parent: Option<String>,
    pub child: Option<String>,
    pub has_limit: bool,
    pub mimic: Option<String>,
    /// Byte range of the whole element in the source.
    pub span: Range<usize>,
}

/// What the scan found.
#[derive(Debug, Clone)]
pub(crate) struct Scan {
    pub links: Vec<LinkDecl>,
    pub joints: Vec<JointDecl>,
    /// The kinematic skeleton for urdf-rs.
    pub skeleton: String,
}

/// 1-based line numbers of byte offsets.
struct Lines(Vec<usize>);

impl Lines {
    fn new(text: &str) -> Self {
        Lines(text.match_indices('\n').map(|(i, _)| i).collect())
    }

    fn of(&self, offset: usize) -> usize {
        self.0.partition_point(|&nl| nl < offset) + 1
    }
}

/// Joint types URDF defines.
const URDF_JOINT_TYPES: [&str; 6] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
];

struct Element<'a> {
    start: &'a BytesStart<'a>,
    line: usize,
    label: String,
}

impl Element<'_> {
    /// The unescaped value of attribute `key`, if present.
    /// Every attribute is checked, so a malformed one anywhere in the tag is reported.
    fn attr(&self, key: &str) -> Result<Option<String>, ChainError> {
        let mut found = None;
        for a in self.start.attributes() {
            let a = a.map_err(|e| ChainError::Xml {
                line: self.line,
                message: format!("{}: {e}", self.label),
            })?;
            if found.is_none() && a.key.as_ref() == key.as_bytes() {
                let v = a.unescape_value().map_err(|e| ChainError::Xml {
                    line: self.line,
                    message: format!("{}: attribute {key}: {e}", self.label),
                })?;
                found = Some(v.into_owned());
            }
        }
        Ok(found)
    }

    fn required(&self, key: &str, missing: &'static str) -> Result<String, ChainError> {
        self.attr(key)?.ok_or_else(|| ChainError::Missing {
            element: self.label.clone(),
            missing,
            line: self.line,
        })
    }

    /// Checks that attribute `key`, if present, holds exactly `count` finite numbers.
    fn numbers(&self, key: &str, count: usize, expected: &'static str) -> Result<(), ChainError> {
        let Some(value) = self.attr(key)? else {
            return Ok(());
        };
        let parsed: Vec<Option<f64>> = value
            .split_whitespace()
            .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        if parsed.len() != count || parsed.iter().any(Option::is_none) {
            return Err(ChainError::InvalidNumber {
                element: self.label.clone(),
                attribute: key.to_owned(),
                value,
                expected,
                line: self.line,
            });
        }
        Ok(())
    }
}

fn local_name(start: &BytesStart<'_>) -> String {
    String::from_utf8_lossy(start.local_name().as_ref()).into_owned()
}

/// Scans `text`; every error names the element and its line.
pub(crate) fn scan(text: &str) -> Result<Scan, ChainError> {
    let lines = Lines::new(text);
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<(String, usize)> = Vec::new();
    let mut links = Vec::new();
    let mut joints: Vec<JointDecl> = Vec::new();
    let mut robot_tag: Option<(Range<usize>, bool)> = None;
    let mut current: Option<JointDecl> = None;
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| ChainError::Xml {
            line: lines.of(reader.error_position() as usize),
            message: e.to_string(),
        })?;
        let after = reader.buffer_position() as usize;
        let (start, empty) = match &event {
            Event::Start(s) => (s, false),
            Event::Empty(s) => (s, true),
            Event::End(_) => {
                stack.pop();
                if stack.len() == 1
                    && let Some(mut j) = current.take()
                {
                    j.span.end = after;
                    joints.push(j);
                }
                continue;
            }
            Event::Eof => {
                if let Some((name, line)) = stack.last() {
                    return Err(ChainError::Xml {
                        line: lines.of(text.len()),
                        message: format!("element <{name}> opened at line {line} is never closed"),
                    });
                }
                break;
            }
            _ => continue,
        };
        let name = local_name(start);
        let line = lines.of(before);
        let depth = stack.len();
        let parent = stack.last().map(|(n, _)| n.as_str());
        match (depth, parent, name.as_str()) {
            (0, _, root) => {
                if robot_tag.is_some() {
                    return Err(ChainError::Xml {
                        line,
                        message: format!("a second root element <{root}>"),
                    });
                }
                if root != "robot" {
                    return Err(ChainError::NotUrdf {
                        found: root.to_owned(),
                        line,
                    });
                }
                robot_tag = Some((before..after, empty));
            }
            (1, _, "link") => {
                let el = Element {
                    start,
                    line,
                    label: "<link>".into(),
                };
                let name = el.required("name", "name attribute")?;
                links.push(LinkDecl { name, line });
            }
            (1, _, "joint") => {
                let mut el = Element {
                    start,
                    line,
                    label: "<joint>".into(),
                };
                let name = el.required("name", "name attribute")?;
                el.label = format!("joint `{name}`");
                let kind = el.required("type", "type attribute")?;
                let decl = JointDecl {
                    name,
                    line,
                    kind,
                    span: before..after,
                    ..JointDecl::default()
                };
                if empty {
                    joints.push(decl);
                } else {
                    current = Some(decl);
                }
            }
            (2, Some("joint"), child) => {
                if let Some(j) = current.as_mut() {
                    let label = format!("joint `{}` <{child}>", j.name);
                    let el = Element { start, line, label };
                    match child {
                        "parent" => j.parent = Some(el.required("link", "link attribute")?),
                        "child" => j.child = Some(el.required("link", "link attribute")?),
                        "origin" => {
                            el.numbers("xyz", 3, "three finite numbers")?;
                            el.numbers("rpy", 3, "three finite numbers")?;
                            el.numbers("quat_xyzw", 4, "four finite numbers")?;
                        }
                        "axis" => el.numbers("xyz", 3, "three finite numbers")?,
                        "limit" => {
                            j.has_limit = true;
                            for key in ["lower", "upper", "effort", "velocity"] {
                                el.numbers(key, 1, "a finite number")?;
                            }
                        }
                        "mimic" => {
                            j.mimic = Some(el.required("joint", "joint attribute")?);
                            el.numbers("multiplier", 1, "a finite number")?;
                            el.numbers("offset", 1, "a finite number")?;
                        }
                        _ => {}
                    }
                }
            }
            _ => {}
        }
        if !empty {
            stack.push((name, line));
        }
    }
    let Some((robot_span, robot_empty)) = robot_tag else {
        return Err(ChainError::Xml {
            line: 1,
            message: "the file holds no XML element".into(),
        });
    };
    check_names(&links, &joints)?;
    let skeleton = skeleton(text, robot_span, robot_empty, &links, &joints);
    Ok(Scan {
        links,
        joints,
        skeleton,
    })
}

/// Duplicate names, missing parent/child elements and unknown joint types.
fn check_names(links: &[LinkDecl], joints: &[JointDecl]) -> Result<(), ChainError> {
    let mut seen = std::collections::HashMap::new();
    for l in links {
        if let Some(&first_line) = seen.get(l.name.as_str()) {
            return Err(ChainError::DuplicateLink {
                link: l.name.clone(),
                line: l.line,
                first_line,
            });
        }
        seen.insert(l.name.as_str(), l.line);
    }
    let mut seen = std::collections::HashMap::new();
    for j in joints {
        if let Some(&first_line) = seen.get(j.name.as_str()) {
            return Err(ChainError::DuplicateJoint {
                joint: j.name.clone(),
                line: j.line,
                first_line,
            });
        }
        seen.insert(j.name.as_str(), j.line);
        if !URDF_JOINT_TYPES.contains(&j.kind.as_str()) {
            return Err(ChainError::UnknownJointType {
                joint: j.name.clone(),
                kind: j.kind.clone(),
                line: j.line,
            });
        }
        for (role, value) in [
            ("<parent link=...>", &j.parent),
            ("<child link=...>", &j.child),
        ] {
            if value.is_none() {
                return Err(ChainError::Missing {
                    element: format!("joint `{}`", j.name),
                    missing: role,
                    line: j.line,
                });
            }
        }
    }
    Ok(())
}

/// `<robot ...>`, one empty `<link name=.../>` per link, the joints as written, `</robot>`.
fn skeleton(
    text: &str,
    robot: Range<usize>,
    robot_empty: bool,
    links: &[LinkDecl],
    joints: &[JointDecl],
) -> String {
    let mut out = String::with_capacity(text.len() / 4);
    let tag = &text[robot];
    if robot_empty {
        // `<robot .../>`: reopen it.
        out.push_str(tag.trim_end_matches("/>"));
        out.push('>');
    } else {
        out.push_str(tag);
    }
    for l in links {
        out.push_str("\n<link name=\"");
        out.push_str(&quick_xml::escape::escape(l.name.as_str()));
        out.push_str("\"/>");
    }
    for j in joints {
        out.push('\n');
        out.push_str(&text[j.span.clone()]);
    }
    out.push_str("\n</robot>\n");
    out
}
