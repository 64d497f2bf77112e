//! A mapping resolved against a table's header: the position of every column read, the unit
//! factors, and the checks that every column is read or ignored. [`Layout::row`] turns the
//! fields of one row into a [`CampaignRow`].

use std::collections::HashMap;

use kinedec_lie::Vector3;

use super::fields::number;
use super::mapping::{Column, Decimal, JointUnits, Mapping, Position, Rotation, Scale, StdColumns};
use super::rotation::Convention;
use super::{CampaignRow, Measurement, Sigmas};
use crate::protocol::pose_from_parts;

/// Where the columns are and how their numbers convert to SI units.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Columns per row (the header's, or `None` without a header).
    pub(crate) width: Option<usize>,
    /// Every column's name for messages (`column 7` without a header).
    pub(crate) names: Vec<String>,
    pub(crate) joints: Vec<usize>,
    pub(crate) joint_scale: Vec<Scale>,
    pub(crate) points: Vec<[usize; 3]>,
    pub(crate) convention: Convention,
    pub(crate) rotation: Vec<usize>,
    pub(crate) std_position: Vec<usize>,
    pub(crate) std_rotation: Vec<usize>,
    pub(crate) length_scale: Scale,
    pub(crate) angle_scale: Scale,
    pub(crate) decimal: Decimal,
    /// The highest column position read, from 0.
    pub(crate) last: usize,
    /// The ignored columns present in the table, by name.
    pub(crate) ignored: Vec<String>,
}

/// The header's columns by lower-case trimmed name.
struct Header {
    at: HashMap<String, usize>,
    names: Vec<String>,
}

impl Header {
    fn new(names: Vec<String>) -> Result<Self, String> {
        let numeric = |n: &String| n.trim().replace(',', ".").parse::<f64>().is_ok();
        if !names.is_empty() && names.iter().all(numeric) {
            return Err(format!(
                "the header row is missing: the first row holds numbers ({}, …), no column \
                 names; a table starts with a header naming its columns (q1, …, qn, x, y, z, \
                 and qw, qx, qy, qz or r11 … r33 in the plain form)",
                names[0].trim()
            ));
        }
        let mut at = HashMap::new();
        for (i, name) in names.iter().enumerate() {
            let key = name.trim().to_lowercase();
            if key.is_empty() {
                continue;
            }
            if at.insert(key.clone(), i).is_some() {
                return Err(format!("column {key} appears twice in the header"));
            }
        }
        Ok(Header { at, names })
    }

    fn get(&self, name: &str) -> Option<usize> {
        self.at.get(&name.trim().to_lowercase()).copied()
    }

    /// Consecutive columns `{prefix}1, {prefix}2, …` (`{prefix}{k}{suffix}`).
    fn numbered(&self, prefix: &str, suffix: &str) -> Vec<usize> {
        let mut found = Vec::new();
        while let Some(i) = self.get(&format!("{prefix}{}{suffix}", found.len() + 1)) {
            found.push(i);
        }
        found
    }
}

const QUATERNION: [&str; 4] = ["qw", "qx", "qy", "qz"];
const MATRIX: [&str; 9] = [
    "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
];

impl Layout {
    /// Resolves `mapping` against the header row `header` (`None`: the table has none, and
    /// `width` is unknown until the rows come).
    pub(crate) fn new(mapping: &Mapping, header: Option<Vec<String>>) -> Result<Self, String> {
        let header = header.map(Header::new).transpose()?;
        let width = header.as_ref().map(|h| h.names.len());
        let find = |c: &Column| -> Result<usize, String> {
            match (c, &header) {
                (Column::Index(i), _) if *i == 0 => Err("column positions count from 1".into()),
                (Column::Index(i), Some(h)) if *i > h.names.len() => Err(format!(
                    "the mapping reads column {i}, the header has {}",
                    h.names.len()
                )),
                (Column::Index(i), _) => Ok(i - 1),
                (Column::Name(n), Some(h)) => h
                    .get(n)
                    .ok_or_else(|| format!("the header has no column {n:?}")),
                (Column::Name(n), None) => Err(format!(
                    "column {n:?} is named, but the table has no header row"
                )),
            }
        };
        let find_all = |cs: &[Column]| cs.iter().map(find).collect::<Result<Vec<_>, _>>();
        let plain = || header.as_ref().ok_or("the plain form needs a header row");

        let joints = match &mapping.joints {
            Some(j) => find_all(j)?,
            None => {
                let j = plain()?.numbered("q", "");
                if j.is_empty() {
                    return Err("the header has no joint columns q1, q2, …".into());
                }
                j
            }
        };
        let joint_scale = match &mapping.units.joints {
            JointUnits::All(u) => vec![u.scale(); joints.len()],
            JointUnits::Each(us) if us.len() == joints.len() => {
                us.iter().map(|u| u.scale()).collect()
            }
            JointUnits::Each(us) => {
                return Err(format!(
                    "`units.joints` gives {} units for {} joints",
                    us.len(),
                    joints.len()
                ));
            }
        };
        let points: Vec<[usize; 3]> = match &mapping.position {
            Some(p) => points(p, &find)?,
            None => plain_points(plain()?)?,
        };
        let (convention, rotation) = match &mapping.rotation {
            Some(r) => rotation(r, &find)?,
            // Without a header nothing can be found by name: positions only.
            None => match &header {
                Some(h) => plain_rotation(h)?,
                None => (Convention::None, Vec::new()),
            },
        };
        if points.len() > 1 && convention != Convention::None {
            return Err(format!(
                "{} position triples with a rotation: a pose has one position (several points are for positions only)",
                points.len()
            ));
        }
        let (std_position, std_rotation) = match &mapping.std {
            Some(s) => std_columns(s, &find, header.is_some())?,
            None => match &header {
                Some(h) => plain_std(h, points.len()),
                None => (Vec::new(), Vec::new()),
            },
        };
        if ![0, 1, 3, 3 * points.len()].contains(&std_position.len()) {
            return Err(format!(
                "{} position standard deviations for {} point(s): give 1, 3 or 3 per point",
                std_position.len(),
                points.len()
            ));
        }
        if ![0, 1, 3].contains(&std_rotation.len()) {
            return Err(format!(
                "{} rotation standard deviations: give 1 or 3",
                std_rotation.len()
            ));
        }
        if !std_rotation.is_empty() && convention == Convention::None {
            return Err("rotation standard deviations without a rotation".into());
        }

        let mut used: Vec<usize> = joints.clone();
        used.extend(points.iter().flatten());
        used.extend(&rotation);
        used.extend(&std_position);
        used.extend(&std_rotation);
        let mut seen = HashMap::new();
        for &i in &used {
            if seen.insert(i, ()).is_some() {
                return Err(format!(
                    "column {} is mapped twice",
                    column_name(header.as_ref(), i)
                ));
            }
        }
        let mut ignored = Vec::new();
        if let Some(h) = &header {
            let ignore: Vec<usize> = mapping.ignore.iter().filter_map(|c| find(c).ok()).collect();
            let mut unknown = Vec::new();
            for i in 0..h.names.len() {
                if ignore.contains(&i) {
                    ignored.push(column_name(Some(h), i));
                } else if !seen.contains_key(&i) {
                    unknown.push(column_name(Some(h), i));
                }
            }
            if !unknown.is_empty() {
                let hint = if mapping.joints.is_none() {
                    format!(" (joints must be q1 … q{} without gaps)", joints.len())
                } else {
                    " (map them or list them under \"ignore\")".into()
                };
                return Err(format!("unknown column(s) {unknown:?}{hint}"));
            }
        }
        let names = match &header {
            Some(h) => (0..h.names.len())
                .map(|i| column_name(Some(h), i))
                .collect(),
            None => Vec::new(),
        };
        Ok(Layout {
            width,
            names,
            last: used.iter().copied().max().unwrap_or(0),
            joints,
            joint_scale,
            points,
            convention,
            rotation,
            std_position,
            std_rotation,
            length_scale: mapping.units.position.scale(),
            angle_scale: mapping.units.angles.scale(),
            decimal: mapping.decimal,
            ignored,
        })
    }

    fn name(&self, i: usize) -> String {
        self.names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("{}", i + 1))
    }

    /// The row of file line `line` from its fields, or why it is not one (every bad field
    /// named).
    pub(crate) fn row(&self, line: usize, fields: &[String]) -> Result<CampaignRow, String> {
        match self.width {
            Some(w) if fields.len() != w => {
                return Err(format!("{} columns, the header has {w}", fields.len()));
            }
            None if fields.len() <= self.last => {
                return Err(format!(
                    "{} columns, the mapping reads column {}",
                    fields.len(),
                    self.last + 1
                ));
            }
            _ => {}
        }
        let mut problems = Vec::new();
        let mut read = |cols: &[usize], scale: Scale| -> Vec<f64> {
            cols.iter()
                .map(|&i| {
                    number(
                        &fields[i],
                        self.decimal,
                        scale,
                        &format!("column {}", self.name(i)),
                    )
                    .unwrap_or_else(|e| {
                        problems.push(e);
                        f64::NAN
                    })
                })
                .collect()
        };
        let joints: Vec<f64> = self
            .joints
            .iter()
            .zip(&self.joint_scale)
            .flat_map(|(&i, &s)| read(&[i], s))
            .collect();
        let points: Vec<Vector3<f64>> = self
            .points
            .iter()
            .map(|p| Vector3::from_column_slice(&read(p, self.length_scale)))
            .collect();
        let angle = if self.convention.is_angles() {
            self.angle_scale
        } else {
            Scale::ONE
        };
        let rotation = read(&self.rotation, angle);
        let std_position = read(&self.std_position, self.length_scale);
        let std_rotation = read(&self.std_rotation, self.angle_scale);
        if !problems.is_empty() {
            return Err(problems.join("; "));
        }
        let positive = |v: &[f64], cols: &[usize]| {
            v.iter().zip(cols).find(|(s, _)| **s <= 0.0).map(|(s, &i)| {
                format!(
                    "column {} = {s} is not a positive standard deviation",
                    self.name(i)
                )
            })
        };
        if let Some(e) = positive(&std_position, &self.std_position)
            .or_else(|| positive(&std_rotation, &self.std_rotation))
        {
            return Err(e);
        }
        let measurement = if self.convention == Convention::None {
            Measurement::Points(points)
        } else {
            let r = self.convention.matrix(&rotation)?;
            Measurement::Pose(pose_from_parts(r, points[0]).map_err(|e| e.to_string())?)
        };
        let sigmas = (!std_position.is_empty() || !std_rotation.is_empty()).then(|| Sigmas {
            position: match std_position.len() {
                0 => Vec::new(),
                1 => vec![Vector3::repeat(std_position[0]); self.points.len()],
                3 => vec![Vector3::from_column_slice(&std_position); self.points.len()],
                _ => std_position
                    .chunks_exact(3)
                    .map(Vector3::from_column_slice)
                    .collect(),
            },
            rotation: match std_rotation.len() {
                0 => None,
                1 => Some(Vector3::repeat(std_rotation[0])),
                _ => Some(Vector3::from_column_slice(&std_rotation)),
            },
        });
        Ok(CampaignRow {
            line,
            joints,
            measurement,
            sigmas,
        })
    }
}

fn column_name(header: Option<&Header>, i: usize) -> String {
    match header.map(|h| h.names[i].trim()) {
        Some(n) if !n.is_empty() => n.to_lowercase(),
        _ => format!("{}", i + 1),
    }
}

type Find<'a> = dyn Fn(&Column) -> Result<usize, String> + 'a;

fn points(p: &Position, find: &Find<'_>) -> Result<Vec<[usize; 3]>, String> {
    if p.points().is_empty() {
        return Err("`position` lists no point".into());
    }
    p.points()
        .iter()
        .map(|t| Ok([find(&t[0])?, find(&t[1])?, find(&t[2])?]))
        .collect()
}

fn plain_points(h: &Header) -> Result<Vec<[usize; 3]>, String> {
    if let (Some(x), Some(y), Some(z)) = (h.get("x"), h.get("y"), h.get("z")) {
        return Ok(vec![[x, y, z]]);
    }
    let (x, y, z) = (
        h.numbered("x", ""),
        h.numbered("y", ""),
        h.numbered("z", ""),
    );
    if x.is_empty() || x.len() != y.len() || x.len() != z.len() {
        return Err(
            "the header lacks the position columns x, y, z (or x1, y1, z1, x2, … for several points)"
                .into(),
        );
    }
    Ok((0..x.len()).map(|k| [x[k], y[k], z[k]]).collect())
}

fn rotation(r: &Rotation, find: &Find<'_>) -> Result<(Convention, Vec<usize>), String> {
    let all = |cs: &[Column]| cs.iter().map(find).collect::<Result<Vec<_>, _>>();
    Ok(match r {
        Rotation::None => (Convention::None, Vec::new()),
        Rotation::Quaternion { columns, order } => {
            (Convention::Quaternion { order: *order }, all(columns)?)
        }
        Rotation::RotationVector { columns } => (Convention::RotationVector, all(columns)?),
        Rotation::Euler {
            columns,
            sequence,
            frame,
        } => (
            Convention::Euler {
                axes: super::mapping::euler_axes(sequence)?,
                frame: *frame,
            },
            all(columns)?,
        ),
        Rotation::Matrix { columns } => (Convention::Matrix, all(columns)?),
    })
}

fn plain_rotation(h: &Header) -> Result<(Convention, Vec<usize>), String> {
    let q: Vec<usize> = QUATERNION.iter().filter_map(|n| h.get(n)).collect();
    let m: Vec<usize> = MATRIX.iter().filter_map(|n| h.get(n)).collect();
    match (q.len(), m.len()) {
        (0, 0) => Ok((Convention::None, Vec::new())),
        (4, 0) => Ok((
            Convention::Quaternion {
                order: super::mapping::QuaternionOrder::Wxyz,
            },
            q,
        )),
        (0, 9) => Ok((Convention::Matrix, m)),
        _ => Err(
            "the orientation needs the columns qw, qx, qy, qz (unit quaternion) or r11 … r33 (rotation matrix), one set only, or none of them (positions only)"
                .into(),
        ),
    }
}

fn std_columns(
    s: &StdColumns,
    find: &Find<'_>,
    has_header: bool,
) -> Result<(Vec<usize>, Vec<usize>), String> {
    let all = |cs: &[Column]| cs.iter().map(find).collect::<Result<Vec<_>, _>>();
    if !s.required && has_header {
        let present = s
            .position
            .iter()
            .chain(&s.rotation)
            .filter(|c| find(c).is_ok())
            .count();
        if present == 0 {
            return Ok((Vec::new(), Vec::new()));
        }
    }
    Ok((all(&s.position)?, all(&s.rotation)?))
}

fn plain_std(h: &Header, points: usize) -> (Vec<usize>, Vec<usize>) {
    let triple = |suffix: &str| -> Option<[usize; 3]> {
        Some([
            h.get(&format!("std_x{suffix}"))?,
            h.get(&format!("std_y{suffix}"))?,
            h.get(&format!("std_z{suffix}"))?,
        ])
    };
    // Per point only when every point has its triple (a partial set is then an unknown
    // column, not a misread one).
    let position = match triple("") {
        Some(t) => t.to_vec(),
        None => {
            let each: Vec<usize> = (1..=points)
                .map_while(|k| triple(&k.to_string()))
                .flatten()
                .collect();
            if each.len() == 3 * points {
                each
            } else {
                Vec::new()
            }
        }
    };
    let rotation = ["std_rx", "std_ry", "std_rz"]
        .iter()
        .filter_map(|n| h.get(n))
        .collect();
    (position, rotation)
}
