//! The driver protocol, version 1: its messages, how they are written, and the strict parsing
//! and validation of every line a driver sends (`docs/DRIVER.md` pins the format).
//!
//! Everything here is a pure function of one line of text, so the same code checks a live
//! driver's answers, a recorded run and a plan file. Numbers are written by `serde_json`
//! (shortest representation that reads back to the same `f64`) and read with exact rounding
//! (`float_roundtrip`), so a pose or a joint vector crosses the protocol bit for bit.
//!
//! Pose validation ([`pose_from_rows`]) is the one place that decides what an observed pose
//! may look like: finite entries, bottom row exactly `[0, 0, 0, 1]`, and a rotation block `R`
//! with `det R > 0` and `‖RᵀR − I‖_F ≤` [`ROTATION_REJECT`]. A block within
//! [`ROTATION_EXACT`] of orthonormal is kept as sent (a driver's own FK is orthonormal to
//! rounding, and projecting it would change the last bits); one between the two tolerances
//! (a tracker's rounded output) is replaced by the nearest rotation ([`Projection::Polar`]).

use kinedec_lie::{Matrix3, Projection, Se3, Vector3};
use serde::Deserialize;
use serde_json::Value;

/// The protocol version this crate speaks (the `kinedec_driver` field of the hello line).
pub const PROTOCOL_VERSION: u64 = 1;

/// Most joints a driver may announce: a hello's `dof` beyond this is refused before anything
/// is sized by it (the largest robot kinedec builds has as many).
pub const MAX_DOF: usize = 1000;

/// Largest `‖RᵀR − I‖_F` of an observed rotation block that is accepted (and re-orthonormalised).
pub const ROTATION_REJECT: f64 = 1e-3;

/// Largest `‖RᵀR − I‖_F` of an observed rotation block that is kept exactly as sent.
pub const ROTATION_EXACT: f64 = 1e-12;

/// How many characters of an offending line an error message quotes.
pub const EXCERPT_CHARS: usize = 120;

/// The first [`EXCERPT_CHARS`] characters of `line`, with `…` when it was longer.
pub fn excerpt(line: &str) -> String {
    let line = line.trim_end_matches(['\n', '\r']);
    let mut out: String = line.chars().take(EXCERPT_CHARS).collect();
    if line.chars().nth(EXCERPT_CHARS).is_some() {
        out.push('…');
    }
    out
}

/// What is wrong with an observed pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PoseError {
    /// An entry is NaN or infinite.
    #[error("pose row {row}, column {column} is not finite ({value})")]
    NonFinite {
        /// Row, from 0.
        row: usize,
        /// Column, from 0.
        column: usize,
        /// The value.
        value: f64,
    },
    /// The bottom row is not `[0, 0, 0, 1]`.
    #[error("pose bottom row is {row:?}, must be [0, 0, 0, 1]")]
    BottomRow {
        /// The row as sent.
        row: [f64; 4],
    },
    /// The rotation block is not a rotation.
    #[error(
        "pose rotation is not a rotation: ‖RᵀR − I‖ = {deviation:e} (at most {ROTATION_REJECT:e} is accepted), det R = {determinant}"
    )]
    NotARotation {
        /// `‖RᵀR − I‖_F`.
        deviation: f64,
        /// `det R`.
        determinant: f64,
    },
}

/// Builds a pose from a rotation block and a translation, validated as described in the
/// module notes (finite, `det R > 0`, `‖RᵀR − I‖_F ≤ 1e-3`, re-orthonormalised when not
/// orthonormal to 1e-12).
pub fn pose_from_parts(
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
) -> Result<Se3, PoseError> {
    for row in 0..3 {
        for column in 0..3 {
            let value = rotation[(row, column)];
            if !value.is_finite() {
                return Err(PoseError::NonFinite { row, column, value });
            }
        }
        let value = translation[row];
        if !value.is_finite() {
            return Err(PoseError::NonFinite {
                row,
                column: 3,
                value,
            });
        }
    }
    let deviation = (rotation.transpose() * rotation - Matrix3::identity()).norm();
    let determinant = rotation.determinant();
    if !(deviation <= ROTATION_REJECT && determinant > 0.0) {
        return Err(PoseError::NotARotation {
            deviation,
            determinant,
        });
    }
    let rotation = if deviation <= ROTATION_EXACT {
        rotation
    } else {
        Projection::Polar.apply(&rotation)
    };
    Ok(Se3::from_parts_unchecked(rotation, translation))
}

/// Builds a pose from row-major 4×4 rows (the protocol's pose format), validated like
/// [`pose_from_parts`] and with the bottom row exactly `[0, 0, 0, 1]`.
pub fn pose_from_rows(rows: &[[f64; 4]; 4]) -> Result<Se3, PoseError> {
    for (row, r) in rows.iter().enumerate() {
        for (column, &value) in r.iter().enumerate() {
            if !value.is_finite() {
                return Err(PoseError::NonFinite { row, column, value });
            }
        }
    }
    if rows[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(PoseError::BottomRow { row: rows[3] });
    }
    let rotation = Matrix3::from_fn(|i, j| rows[i][j]);
    let translation = Vector3::new(rows[0][3], rows[1][3], rows[2][3]);
    pose_from_parts(rotation, translation)
}

/// What is wrong with one line of the protocol (or of a recorded-run or plan file, which use
/// the same objects).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ProtocolError {
    /// The line is not JSON at all (a driver printing log lines to stdout, say).
    #[error("not a protocol line (not JSON: {reason}); drivers must log to stderr: {line:?}")]
    NotJson {
        /// The line, truncated to [`EXCERPT_CHARS`] characters.
        line: String,
        /// What the JSON parser said.
        reason: String,
    },
    /// The line holds `NaN`, `Infinity` or a number beyond the `f64` range, which JSON (and
    /// the protocol) cannot carry: the driver observed something non-finite.
    #[error("non-finite number in the line (NaN, Infinity or beyond ±1.8e308): {line:?}")]
    NonFiniteNumber {
        /// The line, truncated.
        line: String,
    },
    /// The line is JSON but not an object.
    #[error("not a protocol line (a JSON object is expected): {line:?}")]
    NotAnObject {
        /// The line, truncated.
        line: String,
    },
    /// The object has an unknown or duplicate field, or a field of the wrong type.
    #[error("malformed protocol object ({reason}): {line:?}")]
    Malformed {
        /// What the parser said.
        reason: String,
        /// The line, truncated.
        line: String,
    },
    /// A required field is missing.
    #[error("field `{field}` is missing: {line:?}")]
    Missing {
        /// The field.
        field: &'static str,
        /// The line, truncated.
        line: String,
    },
    /// A field has a value of the wrong kind or outside its domain.
    #[error("field `{field}` = {value}: {reason}")]
    BadField {
        /// The field.
        field: &'static str,
        /// The value as sent (JSON, truncated).
        value: String,
        /// What it must be.
        reason: &'static str,
    },
    /// The hello line announces a protocol version this crate does not speak.
    #[error(
        "driver speaks protocol version {version}; this kinedec speaks version {PROTOCOL_VERSION}"
    )]
    UnsupportedVersion {
        /// The version as sent (JSON).
        version: String,
    },
    /// An answer carries another movement's id.
    #[error("answer has id {got}, expected {expected}")]
    WrongId {
        /// The id as sent (JSON).
        got: String,
        /// The id of the request being answered.
        expected: u64,
    },
    /// A joint vector has the wrong number of entries.
    #[error("`{field}` has {got} entries, the robot has {expected} joints")]
    WrongDof {
        /// The field (`move` or `limits`).
        field: &'static str,
        /// Entries sent.
        got: usize,
        /// Joints announced.
        expected: usize,
    },
    /// The pose is not a valid rigid motion.
    #[error("{0}")]
    Pose(#[from] PoseError),
}

/// The first line a driver sends.
#[derive(Debug, Clone, PartialEq)]
pub struct Hello {
    /// A name for messages (optional).
    pub name: Option<String>,
    /// Number of joints, at least 1.
    pub dof: usize,
    /// Per joint `(lo, hi)`, radians or metres (optional: then the user gives ranges).
    pub limits: Option<Vec<(f64, f64)>>,
}

impl Hello {
    /// The hello line, without the newline; fields in the documented order
    /// (`kinedec_driver`, `name`, `dof`, `limits`).
    pub fn to_line(&self) -> String {
        let mut line = format!("{{\"kinedec_driver\":{PROTOCOL_VERSION}");
        if let Some(name) = &self.name {
            line += &format!(",\"name\":{}", Value::from(name.as_str()));
        }
        line += &format!(",\"dof\":{}", self.dof);
        if let Some(limits) = &self.limits {
            let pairs: Vec<[f64; 2]> = limits.iter().map(|&(lo, hi)| [lo, hi]).collect();
            line += &format!(",\"limits\":{}", serde_json::json!(pairs));
        }
        line.push('}');
        line
    }
}

/// One request: move to `joints` (movement `id`).
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The movement id: 0, 1, 2, … in order.
    pub id: u64,
    /// The joint vector, radians or metres.
    pub joints: Vec<f64>,
}

impl Request {
    /// The request line `{"id":k,"move":[…]}`, without the newline (also the plan format).
    pub fn to_line(&self) -> String {
        serde_json::json!({"id": self.id, "move": self.joints}).to_string()
    }
}

/// A driver's answer to one request.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// The observed end-effector pose `base_T_ee`, validated.
    Pose(Se3),
    /// The driver could not move or observe; its reason.
    Error(String),
}

/// The answer line `{"id":k,"pose":[[…],[…],[…],[0,0,0,1]]}`, without the newline.
pub fn pose_line(id: u64, pose: &Se3) -> String {
    format!(
        "{{\"id\":{id},\"pose\":{}}}",
        serde_json::json!(pose.to_rows())
    )
}

/// The answer line `{"id":k,"error":"why"}`, without the newline.
pub fn error_line(id: u64, why: &str) -> String {
    format!("{{\"id\":{id},\"error\":{}}}", Value::from(why))
}

/// Whether `line` looks like a JSON object with a bare `NaN`, `Infinity` (or `nan`, `inf`) where
/// a number belongs — what Python's `json.dumps`, C's `printf` and others write for
/// non-finite values.
pub(crate) fn has_non_finite_literal(line: &str) -> bool {
    if !line.trim_start().starts_with('{') {
        return false;
    }
    ["NaN", "Infinity", "nan", "inf"].iter().any(|token| {
        line.match_indices(token).any(|(at, _)| {
            let before = line[..at].trim_end().chars().next_back();
            let after = line[at + token.len()..].trim_start().chars().next();
            matches!(before, Some('[' | ',' | ':' | '-' | '+'))
                && matches!(after, Some(',' | ']' | '}'))
        })
    })
}

/// Parses `line` as a JSON object and then as `T` (which denies unknown and duplicate fields).
fn parse_object<'a, T: Deserialize<'a>>(line: &'a str) -> Result<T, ProtocolError> {
    let value: Value = serde_json::from_str(line).map_err(|e| {
        let reason = e.to_string();
        if reason.contains("number out of range") || has_non_finite_literal(line) {
            ProtocolError::NonFiniteNumber {
                line: excerpt(line),
            }
        } else {
            ProtocolError::NotJson {
                line: excerpt(line),
                reason,
            }
        }
    })?;
    if !value.is_object() {
        return Err(ProtocolError::NotAnObject {
            line: excerpt(line),
        });
    }
    serde_json::from_str(line).map_err(|e| ProtocolError::Malformed {
        reason: e.to_string(),
        line: excerpt(line),
    })
}

fn short(value: &Value) -> String {
    excerpt(&value.to_string())
}

fn number(field: &'static str, value: &Value) -> Result<f64, ProtocolError> {
    value.as_f64().ok_or_else(|| ProtocolError::BadField {
        field,
        value: short(value),
        reason: "must be a number",
    })
}

fn numbers(field: &'static str, value: &Value) -> Result<Vec<f64>, ProtocolError> {
    let items = value.as_array().ok_or_else(|| ProtocolError::BadField {
        field,
        value: short(value),
        reason: "must be an array of numbers",
    })?;
    items.iter().map(|v| number(field, v)).collect()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHello {
    kinedec_driver: Option<Value>,
    name: Option<Value>,
    dof: Option<Value>,
    limits: Option<Value>,
}

/// Parses and validates a driver's hello line.
///
/// ```
/// use kinedec_driver::protocol::parse_hello;
/// let hello = parse_hello(r#"{"kinedec_driver": 1, "dof": 2, "limits": [[-1, 1], [0, 0.5]]}"#)?;
/// assert_eq!(hello.dof, 2);
/// assert_eq!(hello.limits, Some(vec![(-1.0, 1.0), (0.0, 0.5)]));
/// assert!(parse_hello(r#"{"kinedec_driver": 2, "dof": 2}"#).is_err());
/// # Ok::<(), kinedec_driver::protocol::ProtocolError>(())
/// ```
pub fn parse_hello(line: &str) -> Result<Hello, ProtocolError> {
    let raw: RawHello = parse_object(line)?;
    let version = raw.kinedec_driver.ok_or_else(|| ProtocolError::Missing {
        field: "kinedec_driver",
        line: excerpt(line),
    })?;
    if version.as_u64() != Some(PROTOCOL_VERSION) {
        return Err(ProtocolError::UnsupportedVersion {
            version: short(&version),
        });
    }
    let name = match raw.name {
        None => None,
        Some(Value::String(s)) => Some(s),
        Some(other) => {
            return Err(ProtocolError::BadField {
                field: "name",
                value: short(&other),
                reason: "must be a string",
            });
        }
    };
    let dof_value = raw.dof.ok_or_else(|| ProtocolError::Missing {
        field: "dof",
        line: excerpt(line),
    })?;
    // Bounded before anything is sized by it: a hello claiming 10⁹ joints must not reserve
    // their limits.
    let dof = dof_value
        .as_u64()
        .filter(|&n| (1..=MAX_DOF as u64).contains(&n))
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| ProtocolError::BadField {
            field: "dof",
            value: short(&dof_value),
            reason: "must be an integer from 1 to 1000 (MAX_DOF)",
        })?;
    let limits = match raw.limits {
        None => None,
        Some(value) => {
            let bad = |reason| ProtocolError::BadField {
                field: "limits",
                value: short(&value),
                reason,
            };
            let pairs = value
                .as_array()
                .ok_or_else(|| bad("must be an array of [lo, hi] pairs"))?;
            if pairs.len() != dof {
                return Err(ProtocolError::WrongDof {
                    field: "limits",
                    got: pairs.len(),
                    expected: dof,
                });
            }
            let mut limits = Vec::with_capacity(dof);
            for pair in pairs {
                let p = numbers("limits", pair)?;
                match p[..] {
                    [lo, hi] if lo.is_finite() && hi.is_finite() && lo <= hi => {
                        limits.push((lo, hi))
                    }
                    _ => return Err(bad("every entry must be [lo, hi], finite, lo ≤ hi")),
                }
            }
            Some(limits)
        }
    };
    Ok(Hello { name, dof, limits })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRequest {
    id: Option<Value>,
    #[serde(rename = "move")]
    joints: Option<Value>,
}

/// Parses a request (or plan) line `{"id":k,"move":[…]}` for a robot with `dof` joints.
/// Drivers written in Rust use it; so does reading a plan file.
pub fn parse_request(line: &str, dof: usize) -> Result<Request, ProtocolError> {
    let raw: RawRequest = parse_object(line)?;
    let id_value = raw.id.ok_or_else(|| ProtocolError::Missing {
        field: "id",
        line: excerpt(line),
    })?;
    let id = id_value.as_u64().ok_or_else(|| ProtocolError::BadField {
        field: "id",
        value: short(&id_value),
        reason: "must be an integer ≥ 0",
    })?;
    let joints_value = raw.joints.ok_or_else(|| ProtocolError::Missing {
        field: "move",
        line: excerpt(line),
    })?;
    let joints = numbers("move", &joints_value)?;
    if joints.len() != dof {
        return Err(ProtocolError::WrongDof {
            field: "move",
            got: joints.len(),
            expected: dof,
        });
    }
    Ok(Request { id, joints })
}

/// Reads a `pose` value: an array of 4 arrays of 4 numbers, validated by [`pose_from_rows`].
pub fn pose_from_value(value: &Value) -> Result<Se3, ProtocolError> {
    let bad = || ProtocolError::BadField {
        field: "pose",
        value: short(value),
        reason: "must be 4 rows of 4 numbers (row-major homogeneous matrix)",
    };
    let rows = value.as_array().filter(|r| r.len() == 4).ok_or_else(bad)?;
    let mut m = [[0.0; 4]; 4];
    for (i, row) in rows.iter().enumerate() {
        let r = row.as_array().filter(|r| r.len() == 4).ok_or_else(bad)?;
        for (j, v) in r.iter().enumerate() {
            m[i][j] = number("pose", v)?;
        }
    }
    Ok(pose_from_rows(&m)?)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAnswer {
    id: Option<Value>,
    pose: Option<Value>,
    error: Option<Value>,
}

/// Parses and validates the answer line to request `expected_id`.
///
/// ```
/// use kinedec_driver::protocol::{parse_answer, Answer, ProtocolError};
/// let ok = r#"{"id": 3, "pose": [[1,0,0,0.5],[0,1,0,0],[0,0,1,0.2],[0,0,0,1]]}"#;
/// assert!(matches!(parse_answer(ok, 3)?, Answer::Pose(_)));
/// assert!(matches!(parse_answer(ok, 4), Err(ProtocolError::WrongId { expected: 4, .. })));
/// let refused = r#"{"id": 4, "error": "joint 2 blocked"}"#;
/// assert_eq!(parse_answer(refused, 4)?, Answer::Error("joint 2 blocked".into()));
/// # Ok::<(), ProtocolError>(())
/// ```
pub fn parse_answer(line: &str, expected_id: u64) -> Result<Answer, ProtocolError> {
    let raw: RawAnswer = parse_object(line)?;
    let id = raw.id.ok_or_else(|| ProtocolError::Missing {
        field: "id",
        line: excerpt(line),
    })?;
    if id.as_u64() != Some(expected_id) {
        return Err(ProtocolError::WrongId {
            got: short(&id),
            expected: expected_id,
        });
    }
    match (raw.pose, raw.error) {
        (Some(pose), None) => Ok(Answer::Pose(pose_from_value(&pose)?)),
        (None, Some(Value::String(why))) => Ok(Answer::Error(why)),
        (None, Some(other)) => Err(ProtocolError::BadField {
            field: "error",
            value: short(&other),
            reason: "must be a string",
        }),
        (Some(_), Some(_)) => Err(ProtocolError::Malformed {
            reason: "an answer has either `pose` or `error`, not both".into(),
            line: excerpt(line),
        }),
        (None, None) => Err(ProtocolError::Missing {
            field: "pose",
            line: excerpt(line),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "[[1,0,0,0.5],[0,1,0,0],[0,0,1,0.2],[0,0,0,1]]";

    fn answer(line: &str) -> Result<Answer, ProtocolError> {
        parse_answer(line, 7)
    }

    #[test]
    fn hello_fields_are_checked() {
        let h = parse_hello(r#"{"kinedec_driver":1,"name":"arm","dof":3}"#).unwrap();
        assert_eq!(
            h,
            Hello {
                name: Some("arm".into()),
                dof: 3,
                limits: None
            }
        );
        assert_eq!(parse_hello(&h.to_line()).unwrap(), h);
        type Check = fn(&ProtocolError) -> bool;
        let cases: &[(&str, Check)] = &[
            (r#"{"dof":3}"#, |e| {
                matches!(
                    e,
                    ProtocolError::Missing {
                        field: "kinedec_driver",
                        ..
                    }
                )
            }),
            (
                r#"{"kinedec_driver":2,"dof":3}"#,
                |e| matches!(e, ProtocolError::UnsupportedVersion { version } if version == "2"),
            ),
            (r#"{"kinedec_driver":1.5,"dof":3}"#, |e| {
                matches!(e, ProtocolError::UnsupportedVersion { .. })
            }),
            (r#"{"kinedec_driver":1,"dof":0}"#, |e| {
                matches!(e, ProtocolError::BadField { field: "dof", .. })
            }),
            // Refused before anything is sized by them (10⁹ joints would reserve 16 GB of
            // limits; u64::MAX overflowed the reservation).
            (r#"{"kinedec_driver":1,"dof":1000000000}"#, |e| {
                matches!(e, ProtocolError::BadField { field: "dof", .. })
            }),
            (r#"{"kinedec_driver":1,"dof":18446744073709551615}"#, |e| {
                matches!(e, ProtocolError::BadField { field: "dof", .. })
            }),
            (
                r#"{"kinedec_driver":1,"dof":1001}"#,
                |e| matches!(e, ProtocolError::BadField { field: "dof", reason, .. } if reason.contains("from 1 to 1000")),
            ),
            (r#"{"kinedec_driver":1}"#, |e| {
                matches!(e, ProtocolError::Missing { field: "dof", .. })
            }),
            (r#"{"kinedec_driver":1,"dof":2,"limits":[[0,1]]}"#, |e| {
                matches!(
                    e,
                    ProtocolError::WrongDof {
                        field: "limits",
                        got: 1,
                        expected: 2
                    }
                )
            }),
            (r#"{"kinedec_driver":1,"dof":1,"limits":[[1,0]]}"#, |e| {
                matches!(
                    e,
                    ProtocolError::BadField {
                        field: "limits",
                        ..
                    }
                )
            }),
            (
                r#"{"kinedec_driver":1,"dof":1,"limit":[[0,1]]}"#,
                |e| matches!(e, ProtocolError::Malformed { reason, .. } if reason.contains("limit")),
            ),
            (
                r#"{"kinedec_driver":1,"dof":1,"dof":2}"#,
                |e| matches!(e, ProtocolError::Malformed { reason, .. } if reason.contains("duplicate")),
            ),
            ("starting up...", |e| {
                matches!(e, ProtocolError::NotJson { .. })
            }),
            ("[1, 2]", |e| matches!(e, ProtocolError::NotAnObject { .. })),
        ];
        for (line, check) in cases {
            let e = parse_hello(line).unwrap_err();
            assert!(check(&e), "{line} gave {e:?}");
        }
    }

    #[test]
    fn answers_are_parsed_strictly() {
        let ok = format!(r#"{{"id":7,"pose":{GOOD}}}"#);
        let Answer::Pose(p) = answer(&ok).unwrap() else {
            panic!("not a pose")
        };
        assert_eq!(p.translation(), &Vector3::new(0.5, 0.0, 0.2));
        assert_eq!(answer(&pose_line(7, &p)).unwrap(), Answer::Pose(p));
        let e = answer(&ok.replace("\"id\":7", "\"id\":8")).unwrap_err();
        assert_eq!(e.to_string(), "answer has id 8, expected 7");
        let e = answer(&ok.replace("0.5", "NaN")).unwrap_err();
        assert!(matches!(e, ProtocolError::NonFiniteNumber { .. }), "{e:?}");
        let e = answer(&ok.replace("0.5", "-Infinity")).unwrap_err();
        assert!(matches!(e, ProtocolError::NonFiniteNumber { .. }), "{e:?}");
        let e = answer("info: nan check, inf loop]").unwrap_err();
        assert!(matches!(e, ProtocolError::NotJson { .. }), "{e:?}");
        let e = answer(&ok.replace("0.5", "1e999")).unwrap_err();
        assert!(matches!(e, ProtocolError::NonFiniteNumber { .. }), "{e:?}");
        let e = answer(&ok.replace("0.5", "null")).unwrap_err();
        assert!(
            matches!(e, ProtocolError::BadField { field: "pose", .. }),
            "{e:?}"
        );
        let e = answer(&ok.replace("[0,0,0,1]", "[0,0,0,2]")).unwrap_err();
        assert!(
            matches!(e, ProtocolError::Pose(PoseError::BottomRow { .. })),
            "{e:?}"
        );
        let e = answer(&ok.replace(",[0,0,0,1]", "")).unwrap_err();
        assert!(
            matches!(e, ProtocolError::BadField { field: "pose", .. }),
            "{e:?}"
        );
        let e = answer(&ok.replace("[1,0,0,0.5]", "[1.01,0,0,0.5]")).unwrap_err();
        assert!(
            matches!(e, ProtocolError::Pose(PoseError::NotARotation { .. })),
            "{e:?}"
        );
        let e = answer(&ok.replace("[1,0,0,0.5]", "[-1,0,0,0.5]")).unwrap_err();
        assert!(
            matches!(e, ProtocolError::Pose(PoseError::NotARotation { determinant, .. }) if determinant < 0.0),
            "{e:?}"
        );
        let e = answer(r#"{"id":7}"#).unwrap_err();
        assert!(
            matches!(e, ProtocolError::Missing { field: "pose", .. }),
            "{e:?}"
        );
        let e = answer(&format!(r#"{{"id":7,"pose":{GOOD},"error":"x"}}"#)).unwrap_err();
        assert!(matches!(e, ProtocolError::Malformed { .. }), "{e:?}");
        let e = answer(r#"{"id":7,"error":3}"#).unwrap_err();
        assert!(
            matches!(e, ProtocolError::BadField { field: "error", .. }),
            "{e:?}"
        );
        assert_eq!(
            answer(r#"{"id":7,"error":"no marker seen"}"#).unwrap(),
            Answer::Error("no marker seen".into())
        );
    }

    #[test]
    fn long_garbage_is_quoted_truncated() {
        let line = "x".repeat(1000);
        let e = answer(&line).unwrap_err();
        let ProtocolError::NotJson { line: quoted, .. } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(quoted.chars().count(), EXCERPT_CHARS + 1);
        assert!(quoted.ends_with('…'));
    }

    #[test]
    fn near_rotations_are_projected_exact_ones_kept() {
        let r = kinedec_lie::so3::exp(&Vector3::new(0.3, -0.2, 0.9));
        let t = Vector3::new(0.1, 0.2, 0.3);
        let kept = pose_from_parts(r, t).unwrap();
        assert_eq!(
            kept.rotation(),
            &r,
            "an orthonormal rotation is kept bit for bit"
        );
        let rounded = r.map(|x| (x * 1e5).round() / 1e5);
        let dev = (rounded.transpose() * rounded - Matrix3::identity()).norm();
        assert!(dev > ROTATION_EXACT && dev < ROTATION_REJECT, "{dev}");
        let fixed = pose_from_parts(rounded, t).unwrap();
        let after = (fixed.rotation().transpose() * fixed.rotation() - Matrix3::identity()).norm();
        assert!(after < 1e-14, "{after}");
        assert!((fixed.rotation() - r).norm() < 2e-5);
    }

    #[test]
    fn requests_round_trip_bit_for_bit() {
        let joints = vec![0.1, -1.0 / 3.0, std::f64::consts::PI, 1e-300, -0.0];
        let line = Request {
            id: 12,
            joints: joints.clone(),
        }
        .to_line();
        let back = parse_request(&line, 5).unwrap();
        assert_eq!(back.id, 12);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.joints), bits(&joints));
        assert!(matches!(
            parse_request(&line, 4),
            Err(ProtocolError::WrongDof {
                field: "move",
                got: 5,
                expected: 4
            })
        ));
    }
}
