//! The JSON robot format of docs/THEORY.md §10: serde types with field-naming validation.
//!
//! The file format *is* the serde form of [`DhRobot`] (and of [`Joint`]): both derive
//! `Serialize`/`Deserialize` through the raw structs below (`#[serde(try_from, into)]`), so a
//! robot embedded in a user's own config reads and writes exactly like a robot file, with the
//! same checks. Each check sits on the smallest type that can make it — a finite number, an
//! ordered limit pair, a rigid 4×4 pose, a joint's kind against its fixed parameter, a
//! non-empty chain — so that a path-tracking deserializer (`serde_path_to_error`, used by
//! [`DhRobot::from_json_str`]) names the exact field: `joints[2].limits: lower 1.0 > upper
//! 0.5`, `base[1][3]: invalid type: null, …`. Unknown and duplicate fields are errors (a
//! misspelt `"alhpa"` must not silently become 0), and objects are required where the format
//! has objects (a derived struct would also accept a positional array).

use std::fmt;
use std::marker::PhantomData;
use std::path::Path;

use kinedec_lie::Se3;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::joint::{Convention, Joint, JointKind};
use crate::{DhError, DhRobot};

/// What a number field expects; serde_json writes NaN and infinity as `null`, hence the hint.
const FINITE: &str =
    "a finite number (NaN and infinity are not allowed; serde_json writes them as null)";

/// A finite `f64`: the only kind of number a robot description holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
#[serde(transparent)]
struct Finite(f64);

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct FiniteVisitor;
        impl Visitor<'_> for FiniteVisitor {
            type Value = Finite;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(FINITE)
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Finite, E> {
                if x.is_finite() {
                    Ok(Finite(x))
                } else {
                    Err(E::invalid_value(de::Unexpected::Float(x), &self))
                }
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Finite, E> {
                Ok(Finite(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Finite, E> {
                Ok(Finite(x as f64))
            }
        }
        d.deserialize_f64(FiniteVisitor)
    }
}

/// An optional number that, when present, must be a number: `"d": null` is an error, not a
/// silent 0 (`Option`'s own impl would read `null` as absent).
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// Deserializes `T` from a map only: derived structs also accept a sequence, positionally,
/// which a robot file never means. `expecting` names what was wanted in the error.
fn from_map<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
    expecting: &'static str,
) -> Result<T, D::Error> {
    struct MapOnly<T>(PhantomData<T>, &'static str);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for MapOnly<T> {
        type Value = T;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(self.1)
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
            T::deserialize(de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_map(MapOnly(PhantomData, expecting))
}

/// Joint limits `[lower, upper]`, finite and ordered.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[Finite; 2]", into = "[f64; 2]")]
struct Limits(f64, f64);

impl TryFrom<[Finite; 2]> for Limits {
    type Error = String;
    fn try_from([Finite(lo), Finite(hi)]: [Finite; 2]) -> Result<Self, String> {
        if lo > hi {
            return Err(format!("lower {lo:?} > upper {hi:?}"));
        }
        Ok(Limits(lo, hi))
    }
}

impl From<Limits> for [f64; 2] {
    fn from(Limits(lo, hi): Limits) -> Self {
        [lo, hi]
    }
}

/// A base or tool transform: a row-major 4×4 matrix of a rigid motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[[Finite; 4]; 4]", into = "[[f64; 4]; 4]")]
struct Pose(Se3);

impl Default for Pose {
    fn default() -> Self {
        Pose(Se3::identity())
    }
}

impl TryFrom<[[Finite; 4]; 4]> for Pose {
    type Error = String;
    fn try_from(rows: [[Finite; 4]; 4]) -> Result<Self, String> {
        let m = rows.map(|row| row.map(|Finite(x)| x));
        Se3::from_rows(&m).map(Pose).map_err(|e| {
            format!(
                "not a rigid transform: {e} (write rotation entries with at least 9 \
                 significant digits)"
            )
        })
    }
}

impl From<Pose> for [[f64; 4]; 4] {
    fn from(Pose(t): Pose) -> Self {
        t.to_rows()
    }
}

/// The `type` of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
enum JointType {
    Revolute,
    Prismatic,
}

/// A joint as written in the file: `d` only on revolute, `theta` only on prismatic joints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFields {
    #[serde(rename = "type")]
    kind: JointType,
    #[serde(default)]
    a: Finite,
    #[serde(default)]
    alpha: Finite,
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    d: Option<Finite>,
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    theta: Option<Finite>,
    #[serde(default)]
    offset: Finite,
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    limits: Option<Limits>,
}

/// The serde form of [`Joint`]: an object (see [`JointFields`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(transparent)]
pub(crate) struct RawJoint(JointFields);

impl<'de> Deserialize<'de> for RawJoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_map(d, "a joint object").map(RawJoint)
    }
}

impl TryFrom<RawJoint> for Joint {
    type Error = String;
    fn try_from(RawJoint(j): RawJoint) -> Result<Self, String> {
        let kind = match (j.kind, j.d, j.theta) {
            (JointType::Revolute, d, None) => JointKind::Revolute {
                d: d.unwrap_or_default().0,
            },
            (JointType::Prismatic, None, theta) => JointKind::Prismatic {
                theta: theta.unwrap_or_default().0,
            },
            (JointType::Revolute, _, Some(_)) => {
                return Err(
                    "a revolute joint has no \"theta\": its θ is the joint variable; \
                     use \"offset\" for a constant added to it"
                        .to_owned(),
                );
            }
            (JointType::Prismatic, Some(_), _) => {
                return Err(
                    "a prismatic joint has no \"d\": its d is the joint variable; \
                     use \"offset\" for a constant added to it"
                        .to_owned(),
                );
            }
        };
        Ok(Joint {
            kind,
            a: j.a.0,
            alpha: j.alpha.0,
            offset: j.offset.0,
            limits: j.limits.map(|Limits(lo, hi)| (lo, hi)),
        })
    }
}

impl From<Joint> for RawJoint {
    fn from(j: Joint) -> Self {
        let (kind, d, theta) = match j.kind {
            JointKind::Revolute { d } => (JointType::Revolute, Some(Finite(d)), None),
            JointKind::Prismatic { theta } => (JointType::Prismatic, None, Some(Finite(theta))),
        };
        RawJoint(JointFields {
            kind,
            a: Finite(j.a),
            alpha: Finite(j.alpha),
            d,
            theta,
            offset: Finite(j.offset),
            limits: j.limits.map(|(lo, hi)| Limits(lo, hi)),
        })
    }
}

/// A non-empty joint list.
fn chain<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Joint>, D::Error> {
    let joints = Vec::<Joint>::deserialize(d)?;
    if joints.is_empty() {
        return Err(de::Error::custom(
            "the chain is empty; a robot needs at least one joint",
        ));
    }
    Ok(joints)
}

/// A robot as written in the file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFields {
    #[serde(default)]
    name: String,
    convention: Convention,
    #[serde(deserialize_with = "chain")]
    joints: Vec<Joint>,
    #[serde(default)]
    base: Pose,
    #[serde(default)]
    tool: Pose,
}

/// The serde form of [`DhRobot`]: an object (see [`RobotFields`]).
#[derive(Debug, Clone, Serialize)]
#[serde(transparent)]
pub(crate) struct RawRobot(RobotFields);

impl<'de> Deserialize<'de> for RawRobot {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_map(d, "a robot object").map(RawRobot)
    }
}

impl TryFrom<RawRobot> for DhRobot {
    type Error = DhError;
    fn try_from(RawRobot(r): RawRobot) -> Result<Self, DhError> {
        DhRobot::new(r.name, r.convention, r.joints, r.base.0, r.tool.0)
    }
}

impl From<DhRobot> for RawRobot {
    fn from(robot: DhRobot) -> Self {
        RawRobot(RobotFields {
            name: robot.name().to_owned(),
            convention: robot.convention(),
            joints: robot.joints().to_vec(),
            base: Pose(*robot.base()),
            tool: Pose(*robot.tool()),
        })
    }
}

/// A [`DhError::Json`] from a serde_json syntax error (position kept apart from the message).
pub(crate) fn json_error(e: serde_json::Error) -> DhError {
    DhError::Json {
        line: e.line(),
        column: e.column(),
        message: without_position(&e),
    }
}

/// serde_json's message without its trailing ` at line L column C`.
fn without_position(e: &serde_json::Error) -> String {
    let mut message = e.to_string();
    if let Some(at) = message.rfind(" at line ") {
        message.truncate(at);
    }
    message
}

/// A syntax error as [`DhError::Json`], anything else as [`DhError::InvalidRobot`] at the
/// path where it happened.
fn path_error(e: serde_path_to_error::Error<serde_json::Error>) -> DhError {
    let field = match e.path().to_string() {
        root if root == "." => "(top level)".to_owned(),
        path => path,
    };
    let inner = e.into_inner();
    match inner.classify() {
        serde_json::error::Category::Data => DhError::invalid(field, without_position(&inner)),
        _ => json_error(inner),
    }
}

impl TryFrom<&Value> for DhRobot {
    type Error = DhError;

    /// Reads the docs/THEORY.md §10 format from a parsed JSON value (see
    /// [`DhRobot::from_json_str`]; a value has already lost duplicate keys).
    fn try_from(v: &Value) -> Result<Self, DhError> {
        let raw: RawRobot = serde_path_to_error::deserialize(v).map_err(path_error)?;
        DhRobot::try_from(raw)
    }
}

impl DhRobot {
    /// Reads a robot from the JSON format of docs/THEORY.md §10, validated.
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
        let mut de = serde_json::Deserializer::from_str(text);
        let raw: RawRobot = serde_path_to_error::deserialize(&mut de).map_err(path_error)?;
        de.end().map_err(json_error)?;
        DhRobot::try_from(raw)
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

    /// The robot as a JSON value in the docs/THEORY.md §10 format (its serde form).
    pub fn to_json_value(&self) -> Value {
        // Finite numbers and string keys only: serialising a robot cannot fail.
        serde_json::to_value(self).expect("a DhRobot always serialises to JSON")
    }

    /// The robot as JSON in the docs/THEORY.md §10 format, laid out for people (fields in the format's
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
