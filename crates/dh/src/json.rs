//! The JSON robot format of SPEC §10: reading with field-naming validation, writing.
//!
//! Reading walks a `serde_json::Value` by hand rather than deriving `Deserialize`, so that
//! every error names the exact field (`joints[2].limits`, `base[1][3]`) and says what was
//! found instead (`null` is how serde_json writes NaN, so it gets its own message).

use std::path::Path;

use kinedec_lie::Se3;
use serde_json::{Map, Value, json};

use crate::joint::{Convention, Joint, JointKind};
use crate::{DhError, DhRobot};

const TOP_FIELDS: &[&str] = &["name", "convention", "joints", "base", "tool"];
const REVOLUTE_FIELDS: &[&str] = &["type", "a", "alpha", "d", "offset", "limits"];
const PRISMATIC_FIELDS: &[&str] = &["type", "a", "alpha", "theta", "offset", "limits"];

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn number(v: &Value, field: &str) -> Result<f64, DhError> {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(DhError::invalid(
                field,
                format!("{n} is not a finite number"),
            )),
        },
        Value::Null => Err(DhError::invalid(
            field,
            "expected a number, got null (NaN and infinity are not allowed; \
             serde_json writes them as null)",
        )),
        other => Err(DhError::invalid(
            field,
            format!("expected a number, got {}", kind_of(other)),
        )),
    }
}

fn optional_number(obj: &Map<String, Value>, key: &str, field: &str) -> Result<f64, DhError> {
    obj.get(key)
        .map_or(Ok(0.0), |v| number(v, &format!("{field}.{key}")))
}

fn check_fields(obj: &Map<String, Value>, allowed: &[&str], field: &str) -> Result<(), DhError> {
    match obj.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => Err(DhError::invalid(
            if field.is_empty() {
                k.clone()
            } else {
                format!("{field}.{k}")
            },
            format!("unknown field (expected one of: {})", allowed.join(", ")),
        )),
        None => Ok(()),
    }
}

fn matrix(v: &Value, field: &str) -> Result<Se3, DhError> {
    let rows = v.as_array().ok_or_else(|| {
        DhError::invalid(
            field,
            format!(
                "expected a 4×4 matrix as 4 arrays of 4 numbers, got {}",
                kind_of(v)
            ),
        )
    })?;
    if rows.len() != 4 {
        return Err(DhError::invalid(
            field,
            format!("expected 4 rows, got {}", rows.len()),
        ));
    }
    let mut m = [[0.0; 4]; 4];
    for (i, row) in rows.iter().enumerate() {
        let entries = row.as_array().ok_or_else(|| {
            DhError::invalid(
                format!("{field}[{i}]"),
                format!("expected a row of 4 numbers, got {}", kind_of(row)),
            )
        })?;
        if entries.len() != 4 {
            return Err(DhError::invalid(
                format!("{field}[{i}]"),
                format!("expected 4 entries, got {}", entries.len()),
            ));
        }
        for (j, e) in entries.iter().enumerate() {
            m[i][j] = number(e, &format!("{field}[{i}][{j}]"))?;
        }
    }
    Se3::from_rows(&m).map_err(|e| {
        DhError::invalid(
            field,
            format!(
                "not a rigid transform: {e} (write rotation entries with at least 9 \
                 significant digits)"
            ),
        )
    })
}

fn joint(v: &Value, field: &str) -> Result<Joint, DhError> {
    let obj = v.as_object().ok_or_else(|| {
        DhError::invalid(field, format!("expected an object, got {}", kind_of(v)))
    })?;
    let ty = match obj.get("type") {
        None => {
            return Err(DhError::invalid(
                format!("{field}.type"),
                "missing (\"revolute\" or \"prismatic\")",
            ));
        }
        Some(Value::String(s)) => s.as_str(),
        Some(other) => {
            return Err(DhError::invalid(
                format!("{field}.type"),
                format!(
                    "expected \"revolute\" or \"prismatic\", got {}",
                    kind_of(other)
                ),
            ));
        }
    };
    let kind = match ty {
        "revolute" => {
            if obj.contains_key("theta") {
                return Err(DhError::invalid(
                    format!("{field}.theta"),
                    "a revolute joint's θ is its joint variable; use \"offset\" for a constant \
                     added to it",
                ));
            }
            check_fields(obj, REVOLUTE_FIELDS, field)?;
            JointKind::Revolute {
                d: optional_number(obj, "d", field)?,
            }
        }
        "prismatic" => {
            if obj.contains_key("d") {
                return Err(DhError::invalid(
                    format!("{field}.d"),
                    "a prismatic joint's d is its joint variable; use \"offset\" for a constant \
                     added to it",
                ));
            }
            check_fields(obj, PRISMATIC_FIELDS, field)?;
            JointKind::Prismatic {
                theta: optional_number(obj, "theta", field)?,
            }
        }
        other => {
            return Err(DhError::invalid(
                format!("{field}.type"),
                format!("unknown joint type \"{other}\" (expected \"revolute\" or \"prismatic\")"),
            ));
        }
    };
    let limits = match obj.get("limits") {
        None => None,
        Some(Value::Array(pair)) if pair.len() == 2 => {
            let lo = number(&pair[0], &format!("{field}.limits[0]"))?;
            let hi = number(&pair[1], &format!("{field}.limits[1]"))?;
            if lo > hi {
                return Err(DhError::invalid(
                    format!("{field}.limits"),
                    format!("lower {lo:?} > upper {hi:?}"),
                ));
            }
            Some((lo, hi))
        }
        Some(Value::Array(pair)) => {
            return Err(DhError::invalid(
                format!("{field}.limits"),
                format!(
                    "expected [lower, upper], got an array of {} entries",
                    pair.len()
                ),
            ));
        }
        Some(other) => {
            return Err(DhError::invalid(
                format!("{field}.limits"),
                format!(
                    "expected [lower, upper] (omit the field for an unbounded joint), got {}",
                    kind_of(other)
                ),
            ));
        }
    };
    Ok(Joint {
        kind,
        a: optional_number(obj, "a", field)?,
        alpha: optional_number(obj, "alpha", field)?,
        offset: optional_number(obj, "offset", field)?,
        limits,
    })
}

/// A [`DhError::Json`] from a serde_json syntax error (position kept apart from the message).
pub(crate) fn json_error(e: serde_json::Error) -> DhError {
    let mut message = e.to_string();
    if let Some(at) = message.rfind(" at line ") {
        message.truncate(at);
    }
    DhError::Json {
        line: e.line(),
        column: e.column(),
        message,
    }
}

impl TryFrom<&Value> for DhRobot {
    type Error = DhError;

    /// Reads the SPEC §10 format from a parsed JSON value (see [`DhRobot::from_json_str`]).
    fn try_from(v: &Value) -> Result<Self, DhError> {
        let obj = v.as_object().ok_or_else(|| {
            DhError::invalid(
                "(top level)",
                format!("expected a robot object, got {}", kind_of(v)),
            )
        })?;
        check_fields(obj, TOP_FIELDS, "")?;
        let name = match obj.get("name") {
            None => String::new(),
            Some(Value::String(s)) => s.clone(),
            Some(other) => {
                return Err(DhError::invalid(
                    "name",
                    format!("expected a string, got {}", kind_of(other)),
                ));
            }
        };
        let convention = match obj.get("convention") {
            None => {
                return Err(DhError::invalid(
                    "convention",
                    "missing (\"standard\" or \"modified\")",
                ));
            }
            Some(Value::String(s)) if s == "standard" => Convention::Standard,
            Some(Value::String(s)) if s == "modified" => Convention::Modified,
            Some(Value::String(s)) => {
                return Err(DhError::invalid(
                    "convention",
                    format!("unknown convention \"{s}\" (expected \"standard\" or \"modified\")"),
                ));
            }
            Some(other) => {
                return Err(DhError::invalid(
                    "convention",
                    format!(
                        "expected \"standard\" or \"modified\", got {}",
                        kind_of(other)
                    ),
                ));
            }
        };
        let joints = match obj.get("joints") {
            None => return Err(DhError::invalid("joints", "missing")),
            Some(Value::Array(js)) => js
                .iter()
                .enumerate()
                .map(|(i, j)| joint(j, &format!("joints[{i}]")))
                .collect::<Result<Vec<_>, _>>()?,
            Some(other) => {
                return Err(DhError::invalid(
                    "joints",
                    format!("expected an array of joints, got {}", kind_of(other)),
                ));
            }
        };
        let base = obj
            .get("base")
            .map_or(Ok(Se3::identity()), |v| matrix(v, "base"))?;
        let tool = obj
            .get("tool")
            .map_or(Ok(Se3::identity()), |v| matrix(v, "tool"))?;
        DhRobot::new(name, convention, joints, base, tool)
    }
}

impl DhRobot {
    /// Reads a robot from the JSON format of SPEC §10, validated.
    ///
    /// `name` is optional (empty), `base` and `tool` optional (identity), `a`, `alpha`, `d`
    /// (revolute), `theta` (prismatic) and `offset` optional (0), `limits` optional
    /// (unbounded); `convention`, `joints` and each joint's `type` are required. Unknown
    /// fields are errors (a misspelt `"alhpa"` must not silently become 0).
    ///
    /// ```
    /// use kinedec_dh::DhRobot;
    /// let err = DhRobot::from_json_str(
    ///     r#"{"convention": "standard",
    ///         "joints": [{"type": "revolute", "a": 0.2, "limits": [1.0, 0.5]}]}"#,
    /// ).unwrap_err();
    /// assert_eq!(err.to_string(), "joints[0].limits: lower 1.0 > upper 0.5");
    /// ```
    pub fn from_json_str(text: &str) -> Result<Self, DhError> {
        let value: Value = serde_json::from_str(text).map_err(json_error)?;
        DhRobot::try_from(&value)
    }

    /// Reads a robot from a JSON file (see [`DhRobot::from_json_str`]).
    pub fn from_json_file(path: impl AsRef<Path>) -> Result<Self, DhError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| DhError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        DhRobot::from_json_str(&text)
    }

    /// The robot as a JSON value in the SPEC §10 format (all fields written).
    pub fn to_json_value(&self) -> Value {
        let joints: Vec<Value> = self
            .joints()
            .iter()
            .map(|j| {
                let mut obj = Map::new();
                let (ty, key, fixed) = match j.kind {
                    JointKind::Revolute { d } => ("revolute", "d", d),
                    JointKind::Prismatic { theta } => ("prismatic", "theta", theta),
                };
                obj.insert("type".into(), json!(ty));
                obj.insert("a".into(), json!(j.a));
                obj.insert("alpha".into(), json!(j.alpha));
                obj.insert(key.into(), json!(fixed));
                obj.insert("offset".into(), json!(j.offset));
                if let Some((lo, hi)) = j.limits {
                    obj.insert("limits".into(), json!([lo, hi]));
                }
                Value::Object(obj)
            })
            .collect();
        json!({
            "name": self.name(),
            "convention": self.convention().as_str(),
            "joints": joints,
            "base": self.base().to_rows(),
            "tool": self.tool().to_rows(),
        })
    }

    /// The robot as JSON in the SPEC §10 format, laid out for people (fields in the spec's
    /// order, one joint and one matrix row per line); reads back to an equal robot.
    pub fn to_json_string(&self) -> String {
        let num = |x: f64| Value::from(x).to_string();
        let matrix = |t: &Se3| {
            let rows: Vec<String> = t
                .to_rows()
                .iter()
                .map(|r| format!("[{}]", r.map(num).join(", ")))
                .collect();
            format!("[{}]", rows.join(",\n           "))
        };
        let joints: Vec<String> = self
            .joints()
            .iter()
            .map(|j| {
                let (ty, key, fixed) = match j.kind {
                    JointKind::Revolute { d } => ("revolute", "d", d),
                    JointKind::Prismatic { theta } => ("prismatic", "theta", theta),
                };
                let limits = j.limits.map_or(String::new(), |(lo, hi)| {
                    format!(", \"limits\": [{}, {}]", num(lo), num(hi))
                });
                format!(
                    "    {{\"type\": \"{ty}\", \"a\": {}, \"alpha\": {}, \"{key}\": {}, \"offset\": {}{limits}}}",
                    num(j.a),
                    num(j.alpha),
                    num(fixed),
                    num(j.offset)
                )
            })
            .collect();
        format!(
            "{{\n  \"name\": {},\n  \"convention\": \"{}\",\n  \"joints\": [\n{}\n  ],\n  \"base\": {},\n  \"tool\": {}\n}}",
            Value::from(self.name()),
            self.convention().as_str(),
            joints.join(",\n"),
            matrix(self.base()),
            matrix(self.tool())
        )
    }
}

impl serde::Serialize for DhRobot {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_json_value().serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for DhRobot {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(d)?;
        DhRobot::try_from(&value).map_err(serde::de::Error::custom)
    }
}
