//! The CSV form of observation files: a header naming the columns (see the notes of
//! [`crate::Observations`]), then one row per observation, read as a stream.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use kinedec_lie::{Matrix3, Vector3};
use nalgebra::{Quaternion, UnitQuaternion};

use super::load::{CappedReader, Limits};
use super::{Observation, QUATERNION_TOLERANCE};
use crate::DriverError;
use crate::protocol::pose_from_parts;

/// Parses a CSV table with a header from `reader` (named `path` in messages): the observations
/// and their line numbers. `limits` bound the rows kept (checked once the header gives the
/// joint count).
pub(super) fn parse_csv(
    path: &Path,
    reader: impl Read,
    limits: &Limits,
) -> Result<(Vec<Observation>, Vec<usize>), DriverError> {
    let bad = |line: usize, reason: String| DriverError::Line {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let capped = CappedReader::new(reader);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(capped);
    let header = reader
        .headers()
        .map_err(|e| bad(1, csv_reason("cannot read the CSV header", &e)))?
        .clone();
    let layout = CsvLayout::from_header(header.iter()).map_err(|r| bad(1, r))?;
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    limits.reserve(path, layout.joints.len(), &mut rows, &mut lines)?;
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            bad(line, csv_reason("cannot read the CSV row", &e))
        })?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        if record.iter().all(str::is_empty) {
            continue;
        }
        if record.len() != header.len() {
            return Err(bad(
                line,
                format!("{} columns, the header has {}", record.len(), header.len()),
            ));
        }
        let mut values = Vec::with_capacity(record.len());
        for (field, name) in record.iter().zip(header.iter()) {
            let v: f64 = field
                .parse()
                .map_err(|_| bad(line, format!("column {name} = {field:?} is not a number")))?;
            if !v.is_finite() {
                return Err(bad(line, format!("column {name} = {field} is not finite")));
            }
            values.push(v);
        }
        limits.check_kept(path, layout.joints.len(), rows.len())?;
        rows.push(layout.observation(&values).map_err(|r| bad(line, r))?);
        lines.push(line);
    }
    Ok((rows, lines))
}

/// A CSV error for a message: the line cap's own reason when a line was too long.
fn csv_reason(what: &str, e: &csv::Error) -> String {
    if let csv::ErrorKind::Io(io) = e.kind()
        && let Some(reason) = super::load::too_long(io)
    {
        return reason;
    }
    format!("{what}: {e}")
}

/// Where the columns of a CSV observation table are.
#[derive(Debug)]
struct CsvLayout {
    joints: Vec<usize>,
    translation: [usize; 3],
    rotation: PoseColumns,
}

#[derive(Debug)]
enum PoseColumns {
    Quaternion([usize; 4]),
    Matrix([usize; 9]),
}

impl CsvLayout {
    fn from_header<'a>(names: impl Iterator<Item = &'a str>) -> Result<Self, String> {
        let names: Vec<&str> = names.collect();
        if !names.is_empty() && names.iter().all(|n| n.trim().parse::<f64>().is_ok()) {
            return Err(format!(
                "the header row is missing: the first row holds numbers ({}, …), no column \
                 names; an observation table starts with a header q1, …, qn, x, y, z, qw, qx, qy, \
                 qz (or r11 … r33)",
                names[0].trim()
            ));
        }
        let mut at: HashMap<String, usize> = HashMap::new();
        for (i, name) in names.into_iter().enumerate() {
            let key = name.trim().to_ascii_lowercase();
            if at.insert(key.clone(), i).is_some() {
                return Err(format!("column {key} appears twice in the header"));
            }
        }
        let mut joints = Vec::new();
        while let Some(&i) = at.get(&format!("q{}", joints.len() + 1)) {
            joints.push(i);
        }
        if joints.is_empty() {
            return Err("the header has no joint columns q1, q2, …".into());
        }
        let get = |name: &str| at.get(name).copied();
        let translation = match (get("x"), get("y"), get("z")) {
            (Some(x), Some(y), Some(z)) => [x, y, z],
            _ => return Err("the header lacks the position columns x, y, z".into()),
        };
        let quat = ["qw", "qx", "qy", "qz"];
        let mat = [
            "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
        ];
        let has_q = quat.iter().filter(|n| at.contains_key(**n)).count();
        let has_m = mat.iter().filter(|n| at.contains_key(**n)).count();
        let rotation = match (has_q, has_m) {
            (4, 0) => PoseColumns::Quaternion(quat.map(|n| at[n])),
            (0, 9) => PoseColumns::Matrix(mat.map(|n| at[n])),
            _ => {
                return Err(
                    "the orientation needs the columns qw, qx, qy, qz (unit quaternion) or r11 … r33 (rotation matrix), one set only"
                        .into(),
                );
            }
        };
        let known = joints.len() + 3 + has_q + has_m;
        if known != at.len() {
            let mut unknown: Vec<&String> = at
                .iter()
                .filter(|(k, _)| {
                    !(k.strip_prefix('q').is_some_and(|n| {
                        n.parse::<usize>()
                            .is_ok_and(|n| n >= 1 && n <= joints.len())
                    }) || ["x", "y", "z"].contains(&k.as_str())
                        || quat.contains(&k.as_str())
                        || mat.contains(&k.as_str()))
                })
                .map(|(k, _)| k)
                .collect();
            unknown.sort();
            return Err(format!(
                "unknown column(s) {unknown:?} (joints must be q1 … q{} without gaps)",
                joints.len()
            ));
        }
        Ok(CsvLayout {
            joints,
            translation,
            rotation,
        })
    }

    fn observation(&self, v: &[f64]) -> Result<Observation, String> {
        let joints = self.joints.iter().map(|&i| v[i]).collect();
        let t = Vector3::new(
            v[self.translation[0]],
            v[self.translation[1]],
            v[self.translation[2]],
        );
        let rotation = match &self.rotation {
            PoseColumns::Quaternion([w, x, y, z]) => {
                let q = Quaternion::new(v[*w], v[*x], v[*y], v[*z]);
                let norm = q.norm();
                if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
                    return Err(format!(
                        "quaternion (qw, qx, qy, qz) = ({}, {}, {}, {}) has norm {norm}, must be 1 (within {QUATERNION_TOLERANCE:e})",
                        v[*w], v[*x], v[*y], v[*z]
                    ));
                }
                UnitQuaternion::from_quaternion(q)
                    .to_rotation_matrix()
                    .into_inner()
            }
            PoseColumns::Matrix(idx) => Matrix3::from_fn(|i, j| v[idx[3 * i + j]]),
        };
        let pose = pose_from_parts(rotation, t).map_err(|e| e.to_string())?;
        Ok(Observation { joints, pose })
    }
}
