//! The column mapping: which columns of a measurement table hold what, in which units and which
//! rotation convention. It is a JSON file (`serde`, unknown fields rejected so a misspelt key
//! is an error, not a silently ignored wish); every field has a default, and the defaults are
//! the plain CSV form (see the module notes of [`crate::campaign`]).

use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::DriverError;

/// Largest mapping file read (a mapping is a few hundred bytes; a bigger file is not one).
pub const MAPPING_MAX_BYTES: u64 = 1 << 20;

/// A column named in a mapping: by its header name (blanks around it and case do not matter)
/// or by its position, counted from 1 (the only way when the table has no header row).
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Column {
    /// The column's position, from 1.
    Index(usize),
    /// The column's header name.
    Name(String),
}

impl std::fmt::Display for Column {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Column::Index(i) => write!(f, "column {i}"),
            Column::Name(n) => write!(f, "column {n:?}"),
        }
    }
}

/// The field separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
pub enum Separator {
    /// Detected from the first line read: a tab when it has one, else `;` when it has one,
    /// else `,`.
    #[default]
    #[serde(rename = "auto")]
    Auto,
    /// `,`
    #[serde(rename = ",")]
    Comma,
    /// `;`
    #[serde(rename = ";")]
    Semicolon,
    /// A tab.
    #[serde(rename = "\t", alias = "tab")]
    Tab,
}

impl Separator {
    /// The byte, or `None` for [`Separator::Auto`].
    pub fn byte(self) -> Option<u8> {
        match self {
            Separator::Auto => None,
            Separator::Comma => Some(b','),
            Separator::Semicolon => Some(b';'),
            Separator::Tab => Some(b'\t'),
        }
    }

    /// The separator a line suggests (see [`Separator::Auto`]).
    pub fn detect(line: &[u8]) -> Separator {
        if line.contains(&b'\t') {
            Separator::Tab
        } else if line.contains(&b';') {
            Separator::Semicolon
        } else {
            Separator::Comma
        }
    }
}

/// The decimal mark of the numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
pub enum Decimal {
    /// `0.5`
    #[default]
    #[serde(rename = ".")]
    Point,
    /// `0,5` (a number with a `.` is then an error: it would be a thousands separator).
    #[serde(rename = ",")]
    Comma,
}

/// A joint's unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointUnit {
    /// Radians (revolute joints).
    Rad,
    /// Degrees (revolute joints).
    Deg,
    /// Metres (prismatic joints).
    M,
    /// Millimetres (prismatic joints).
    Mm,
}

impl JointUnit {
    /// The conversion to SI (radians or metres).
    pub fn scale(self) -> Scale {
        match self {
            JointUnit::Rad | JointUnit::M => Scale::ONE,
            JointUnit::Deg => Scale::DEGREES,
            JointUnit::Mm => Scale::shift(-3),
        }
    }
}

/// A unit conversion to SI: a power of ten applied to the decimal text (so `201.72621 mm`
/// becomes the `f64` nearest `0.20172621 m`, which dividing the parsed number by 1000 is not
/// always), then a factor (degrees to radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// The power of ten.
    pub exp10: i32,
    /// The factor after it.
    pub factor: f64,
}

impl Scale {
    /// No conversion.
    pub const ONE: Scale = Scale {
        exp10: 0,
        factor: 1.0,
    };
    /// Degrees to radians.
    pub const DEGREES: Scale = Scale {
        exp10: 0,
        factor: std::f64::consts::PI / 180.0,
    };

    const fn shift(exp10: i32) -> Scale {
        Scale { exp10, factor: 1.0 }
    }
}

/// The unit of the joints: one for all, or one per joint in chain order.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum JointUnits {
    /// The same unit for every joint.
    All(JointUnit),
    /// One unit per joint.
    Each(Vec<JointUnit>),
}

impl Default for JointUnits {
    fn default() -> Self {
        JointUnits::All(JointUnit::Rad)
    }
}

/// The unit of the positions (and of their standard deviations).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthUnit {
    /// Metres.
    #[default]
    M,
    /// Centimetres.
    Cm,
    /// Millimetres.
    Mm,
}

impl LengthUnit {
    /// The conversion to metres.
    pub fn scale(self) -> Scale {
        match self {
            LengthUnit::M => Scale::ONE,
            LengthUnit::Cm => Scale::shift(-2),
            LengthUnit::Mm => Scale::shift(-3),
        }
    }
}

/// The unit of angles: Euler angles, rotation vectors and the rotation's standard deviations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AngleUnit {
    /// Radians.
    #[default]
    Rad,
    /// Degrees.
    Deg,
}

impl AngleUnit {
    /// The conversion to radians.
    pub fn scale(self) -> Scale {
        match self {
            AngleUnit::Rad => Scale::ONE,
            AngleUnit::Deg => Scale::DEGREES,
        }
    }
}

/// The units of a table.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// The joints (default radians).
    #[serde(default)]
    pub joints: JointUnits,
    /// The positions and their standard deviations (default metres).
    #[serde(default)]
    pub position: LengthUnit,
    /// Euler angles, rotation vectors and rotational standard deviations (default radians).
    #[serde(default)]
    pub angles: AngleUnit,
}

/// The order of a quaternion's four columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum QuaternionOrder {
    /// Scalar first: `w, x, y, z` (Hamilton convention).
    #[default]
    Wxyz,
    /// Scalar last: `x, y, z, w` (ROS, Eigen's coefficient order, scipy).
    Xyzw,
}

/// How the three angles of an Euler sequence compose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EulerFrame {
    /// About the moving axes: sequence `ABC` with angles `(a, b, c)` is `R_A(a)·R_B(b)·R_C(c)`.
    Intrinsic,
    /// About the fixed axes: sequence `ABC` with angles `(a, b, c)` is `R_C(c)·R_B(b)·R_A(a)`.
    Extrinsic,
}

/// The rotation columns and their convention.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Rotation {
    /// No orientation: positions only.
    None,
    /// A unit quaternion in four columns, listed in `order`.
    Quaternion {
        /// The four columns, in the order `order` names.
        columns: [Column; 4],
        /// Scalar first or last (default `wxyz`).
        #[serde(default)]
        order: QuaternionOrder,
    },
    /// A rotation vector (axis × angle, in the angle unit).
    RotationVector {
        /// The three columns.
        columns: [Column; 3],
    },
    /// Three Euler angles (in the angle unit), listed in the order of `sequence`.
    Euler {
        /// The three columns, the first angle first.
        columns: [Column; 3],
        /// The axes, e.g. `"XYZ"` or `"ZYZ"`: three of X, Y, Z, no two neighbours equal.
        sequence: String,
        /// Intrinsic or extrinsic.
        frame: EulerFrame,
    },
    /// The rotation matrix entry by entry, row by row (`r11, r12, …, r33`).
    Matrix {
        /// The nine columns.
        columns: [Column; 9],
    },
}

/// The position columns: one reflector (three columns) or several (a list of triples).
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Position {
    /// One point: `x, y, z`.
    One([Column; 3]),
    /// Several points of the same rigid body, each `x, y, z`.
    Several(Vec<[Column; 3]>),
}

impl Position {
    /// The triples, one per point.
    pub fn points(&self) -> &[[Column; 3]] {
        match self {
            Position::One(p) => std::slice::from_ref(p),
            Position::Several(p) => p,
        }
    }
}

/// Per-sample standard deviations, used as weights downstream.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StdColumns {
    /// The positions' standard deviations (position unit): one column for all axes and
    /// points, three (`x, y, z`) for all points, or three per point.
    #[serde(default)]
    pub position: Vec<Column>,
    /// The rotation's standard deviation (angle unit): one column, or three (one per Euler
    /// angle or rotation-vector coordinate).
    #[serde(default)]
    pub rotation: Vec<Column>,
    /// Whether a table lacking these columns is an error (default `true`); with `false` a
    /// table that has none of them reads without standard deviations (one that has only some
    /// is still an error).
    #[serde(default = "yes")]
    pub required: bool,
}

fn yes() -> bool {
    true
}

/// A column mapping. Every field is optional; an absent one takes the plain CSV form's
/// default (see [`crate::campaign`]).
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Mapping {
    /// The field separator (default: detected).
    #[serde(default)]
    pub separator: Separator,
    /// The decimal mark (default `.`).
    #[serde(default)]
    pub decimal: Decimal,
    /// Whether the first line is a header row naming the columns (default `true`).
    #[serde(default = "yes")]
    pub header: bool,
    /// The joint columns in chain order (default: `q1, q2, …` by name).
    #[serde(default)]
    pub joints: Option<Vec<Column>>,
    /// The position columns (default: `x, y, z`, or `x1, y1, z1, x2, …` for several points).
    #[serde(default)]
    pub position: Option<Position>,
    /// The rotation (default: `qw, qx, qy, qz` or `r11 … r33` when the header has them, none
    /// otherwise or without a header).
    #[serde(default)]
    pub rotation: Option<Rotation>,
    /// The units (default metres and radians).
    #[serde(default)]
    pub units: Units,
    /// Standard-deviation columns (default: `std_x, std_y, std_z` and `std_r` or
    /// `std_rx, std_ry, std_rz` when the header has them).
    #[serde(default)]
    pub std: Option<StdColumns>,
    /// Columns read by nothing: never parsed, so they may hold anything. Every column of the
    /// table must be mapped or listed here; names the table lacks are allowed.
    #[serde(default)]
    pub ignore: Vec<Column>,
}

impl Mapping {
    /// The plain CSV form: every field at its default.
    pub fn plain() -> Self {
        Mapping {
            header: true,
            ..Mapping::default()
        }
    }

    /// Parses a mapping from JSON text; `name` stands for the file in messages.
    pub fn from_json(name: impl AsRef<Path>, text: &str) -> Result<Self, DriverError> {
        let name = name.as_ref();
        let de = &mut serde_json::Deserializer::from_str(text);
        let mapping: Mapping =
            Deserialize::deserialize(de).map_err(|e: serde_json::Error| DriverError::Line {
                path: name.to_path_buf(),
                line: e.line(),
                reason: format!("not a column mapping: {e}"),
            })?;
        mapping.check().map_err(|reason| DriverError::Line {
            path: name.to_path_buf(),
            line: 1,
            reason,
        })?;
        Ok(mapping)
    }

    /// Reads a mapping file (at most [`MAPPING_MAX_BYTES`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, DriverError> {
        let path = path.as_ref();
        let file = |what, source| DriverError::File {
            path: path.to_path_buf(),
            what,
            source,
        };
        let f = std::fs::File::open(path).map_err(|e| file("cannot open the mapping", e))?;
        let mut text = String::new();
        f.take(MAPPING_MAX_BYTES + 1)
            .read_to_string(&mut text)
            .map_err(|e| file("cannot read the mapping", e))?;
        if text.len() as u64 > MAPPING_MAX_BYTES {
            return Err(DriverError::Invalid(format!(
                "{}: a column mapping larger than {MAPPING_MAX_BYTES} bytes",
                path.display()
            )));
        }
        Self::from_json(path, &text)
    }

    /// The checks that need no table: unit and column counts, the Euler sequence, no table
    /// without a header addressed by name.
    pub fn check(&self) -> Result<(), String> {
        if let Some(joints) = &self.joints {
            if joints.is_empty() {
                return Err("`joints` lists no column".into());
            }
            if let JointUnits::Each(units) = &self.units.joints
                && units.len() != joints.len()
            {
                return Err(format!(
                    "`units.joints` gives {} units for {} joints",
                    units.len(),
                    joints.len()
                ));
            }
        }
        if let Some(position) = &self.position {
            let points = position.points();
            if points.is_empty() {
                return Err("`position` lists no point".into());
            }
            if points.len() > 1
                && let Some(r) = &self.rotation
                && *r != Rotation::None
            {
                return Err(format!(
                    "{} position triples with a rotation: a pose has one position (several points are for positions only)",
                    points.len()
                ));
            }
        }
        if let Some(Rotation::Euler { sequence, .. }) = &self.rotation {
            euler_axes(sequence)?;
        }
        if let Some(std) = &self.std {
            if ![0, 1, 3].contains(&std.rotation.len()) {
                return Err(format!(
                    "`std.rotation` names {} columns: one (all axes) or three",
                    std.rotation.len()
                ));
            }
            if std.rotation.len() == 3
                && matches!(
                    self.rotation,
                    Some(Rotation::Quaternion { .. } | Rotation::Matrix { .. })
                )
            {
                return Err(
                    "three `std.rotation` columns need Euler angles or a rotation vector; give one column for a quaternion or a matrix"
                        .into(),
                );
            }
        }
        let mut all = self.ignore.iter().collect::<Vec<_>>();
        all.extend(self.joints.iter().flatten());
        if let Some(p) = &self.position {
            all.extend(p.points().iter().flatten());
        }
        if !self.header
            && let Some(Column::Name(name)) = all.iter().find(|c| matches!(c, Column::Name(_)))
        {
            return Err(format!(
                "column {name:?} is named, but the table has no header row (`\"header\": false`): give positions from 1"
            ));
        }
        if !self.header && (self.joints.is_none() || self.position.is_none()) {
            return Err(
                "a table without a header row needs `joints` and `position` by column position"
                    .into(),
            );
        }
        if let Some(Column::Index(0)) = all.iter().find(|c| **c == &Column::Index(0)) {
            return Err("column positions count from 1, not 0".into());
        }
        Ok(())
    }
}

/// The axes of an Euler sequence (0 = X, 1 = Y, 2 = Z).
pub(crate) fn euler_axes(sequence: &str) -> Result<[usize; 3], String> {
    let bad = || {
        format!(
            "Euler sequence {sequence:?}: three of X, Y, Z with no two neighbours equal, e.g. \"XYZ\" or \"ZYZ\""
        )
    };
    let axes: Vec<usize> = sequence
        .chars()
        .map(|c| match c.to_ascii_uppercase() {
            'X' => Some(0),
            'Y' => Some(1),
            'Z' => Some(2),
            _ => None,
        })
        .collect::<Option<_>>()
        .ok_or_else(bad)?;
    match axes[..] {
        [a, b, c] if a != b && b != c => Ok([a, b, c]),
        _ => Err(bad()),
    }
}
