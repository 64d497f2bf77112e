//! Measurement campaigns as they come: tables of joint configurations and what a tracker
//! measured there, in whatever spreadsheet dialect the lab writes, read through a column
//! [`Mapping`] into SI units.
//!
//! A calibration engineer's file is rarely in kinedec's own form: `;` between fields, decimal
//! commas, millimetres and degrees, named columns in the lab's own words, a rotation in some
//! Euler convention or none at all (one reflector on a laser tracker gives positions only),
//! a column a spreadsheet damaged, the odd empty field. Rather than asking the user to convert
//! (and get a convention silently wrong), the mapping states what each column is, and the
//! reader checks that statement against the file: every column is read or explicitly ignored,
//! every number parses, every rotation is a rotation.
//!
//! # The plain CSV form
//!
//! With [`Mapping::plain`] (every field of the mapping at its default) a table needs no
//! mapping: a header row names the columns (case, blanks and order do not matter), fields are
//! separated by `,` (or `;` or a tab, detected), numbers use a decimal point, and
//!
//! * the joints are `q1 … qn` (consecutive from 1, radians or metres);
//! * the position is `x, y, z` in metres, or `x1, y1, z1, x2, …` for several points of the
//!   same rigid body (several reflectors);
//! * the orientation is `qw, qx, qy, qz` (a unit quaternion, Hamilton, scalar first; norms
//!   within [`crate::QUATERNION_TOLERANCE`] of 1 are normalised, others rejected), or
//!   `r11 … r33` (the matrix row by row), or absent (positions only);
//! * optional standard deviations: `std_x, std_y, std_z` (metres; `std_x1 …` per point) and
//!   `std_rx, std_ry, std_rz` (radians).
//!
//! Any other column is an error. This is also the CSV form [`crate::Observations`] reads.
//!
//! # Rows
//!
//! Each line after the header is a row; blank lines are skipped, a line is at most
//! [`crate::MAX_LINE_BYTES`] long and the file is read a line at a time. A row with a wrong
//! number of fields, an empty or unparseable or non-finite field in a column read, a standard
//! deviation that is not positive, or a rotation that is not one is a *bad row*. Bad rows are
//! never dropped silently: by default reading fails with [`DriverError::Rows`], which lists
//! them by file line (1-based, the header is line 1); with [`InvalidRows::Skip`] they are left
//! out and listed in [`Campaign::skipped`]. Ignored columns are never parsed.
//!
//! ```
//! use kinedec_driver::campaign::{Campaign, Mapping, Measurement, ReadOptions};
//! let mapping = Mapping::from_json("lab.json", r#"{
//!     "separator": ";", "decimal": ",",
//!     "joints": ["A1", "A2"],
//!     "position": ["X", "Y", "Z"],
//!     "rotation": {"kind": "euler", "columns": ["RX", "RY", "RZ"],
//!                  "sequence": "XYZ", "frame": "intrinsic"},
//!     "units": {"joints": "deg", "position": "mm", "angles": "deg"},
//!     "ignore": ["Time"]
//! }"#)?;
//! let table = "Time;A1;A2;X;Y;Z;RX;RY;RZ\n12:00;90;0;1000;0;0,5;0;0;90\n";
//! let campaign = Campaign::from_reader("lab.csv", table.as_bytes(), &mapping, ReadOptions::default())?;
//! let row = &campaign.rows[0];
//! assert!((row.joints[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
//! let Measurement::Pose(pose) = &row.measurement else { unreachable!() };
//! assert!((pose.translation().z - 0.0005).abs() < 1e-15);
//! assert!((pose.rotation()[(1, 0)] - 1.0).abs() < 1e-15);
//! # Ok::<(), kinedec_driver::DriverError>(())
//! ```

mod fields;
mod layout;
mod mapping;
mod plain;
mod rotation;

use std::io::BufRead;
use std::path::{Path, PathBuf};

use kinedec_lie::{Se3, Vector3};
use serde::Serialize;

use crate::DriverError;
use crate::lines::{CappedLines, LineError};
use fields::split;
use layout::Layout;
pub use mapping::{
    AngleUnit, Column, Decimal, EulerFrame, JointUnit, JointUnits, LengthUnit, MAPPING_MAX_BYTES,
    Mapping, Position, QuaternionOrder, Rotation, Scale, Separator, StdColumns, Units,
};
pub use plain::{plain_csv_header, plain_csv_row};
pub use rotation::{Convention, QUATERNION_TOLERANCE, axis_rotation, euler};

/// A line's number and its text (`Err`: why it is no text).
type Text = (usize, Result<String, String>);

/// How many bad rows a [`DriverError::Rows`] message shows (all are counted).
pub const ROWS_SHOWN: usize = 20;

/// What one row measured, in SI units in the measuring device's frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Measurement {
    /// A full pose `tracker_T_probe`.
    Pose(Se3),
    /// Positions only: one point or several of the same rigid body, in mapping order.
    Points(Vec<Vector3<f64>>),
}

/// Per-row standard deviations as the file states them, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Sigmas {
    /// Per point and axis, metres (empty: none given). A single column given for all axes
    /// or all points is repeated.
    pub position: Vec<Vector3<f64>>,
    /// Per rotation coordinate as the file gives them (each Euler angle or rotation-vector
    /// coordinate), radians; one column is repeated thrice.
    pub rotation: Option<Vector3<f64>>,
}

/// One row of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignRow {
    /// Its line in the file, from 1.
    pub line: usize,
    /// The joints in chain order, radians or metres.
    pub joints: Vec<f64>,
    /// What was measured.
    pub measurement: Measurement,
    /// The stated standard deviations, when the table has them.
    pub sigmas: Option<Sigmas>,
}

/// A row that could not be read.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct BadRow {
    /// Its line in the file, from 1.
    pub line: usize,
    /// Every problem found in it.
    pub reason: String,
}

/// What to do with bad rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum InvalidRows {
    /// Fail, listing them (the default).
    #[default]
    Error,
    /// Leave them out and list them in [`Campaign::skipped`].
    Skip,
}

/// Options of a read beyond the mapping (what the user decides at reading time, not what the
/// file is).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// Bad rows: an error or skipped.
    pub invalid_rows: InvalidRows,
}

/// The table's format as resolved: what was detected and what each number was taken to be.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Format {
    /// The field separator (`","`, `";"` or `"\t"`).
    pub separator: String,
    /// The decimal mark.
    pub decimal: String,
    /// The joint columns, in chain order.
    pub joints: Vec<String>,
    /// The position columns, one triple per point.
    pub points: Vec<[String; 3]>,
    /// The rotation's convention.
    pub rotation: Convention,
    /// The rotation columns.
    pub rotation_columns: Vec<String>,
    /// The units the file was read in.
    pub units: Units,
    /// The standard-deviation columns (positions, then rotation).
    pub std_columns: Vec<String>,
    /// The ignored columns the table has.
    pub ignored: Vec<String>,
}

/// What [`Campaign::stream`] read besides the rows it handed on.
#[derive(Debug, Clone)]
pub struct CampaignSummary {
    /// The file (or the name given to [`Campaign::stream`]).
    pub path: PathBuf,
    /// The rows handed on.
    pub rows: usize,
    /// The bad rows left out ([`InvalidRows::Skip`]); empty otherwise.
    pub skipped: Vec<BadRow>,
    /// How the file was read.
    pub format: Format,
}

/// A campaign read from a table.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The file (or the name given to [`Campaign::from_reader`]).
    pub path: PathBuf,
    /// The rows read, in file order.
    pub rows: Vec<CampaignRow>,
    /// The bad rows left out ([`InvalidRows::Skip`]); empty otherwise.
    pub skipped: Vec<BadRow>,
    /// How the file was read.
    pub format: Format,
}

impl Campaign {
    /// Reads the table at `path` through `mapping`.
    pub fn load(
        path: impl AsRef<Path>,
        mapping: &Mapping,
        options: ReadOptions,
    ) -> Result<Self, DriverError> {
        let path = path.as_ref();
        let file = std::fs::File::open(path).map_err(|source| DriverError::File {
            path: path.to_path_buf(),
            what: "cannot open the measurement table",
            source,
        })?;
        Self::from_reader(path, std::io::BufReader::new(file), mapping, options)
    }

    /// Reads a table from `reader` (named `name` in messages) through `mapping`.
    pub fn from_reader(
        name: impl AsRef<Path>,
        reader: impl BufRead,
        mapping: &Mapping,
        options: ReadOptions,
    ) -> Result<Self, DriverError> {
        let mut rows = Vec::new();
        let summary = Self::stream(name, reader, mapping, options, |row| {
            rows.push(row);
            Ok(())
        })?;
        Ok(Campaign {
            path: summary.path,
            rows,
            skipped: summary.skipped,
            format: summary.format,
        })
    }

    /// Reads a table from `reader` (named `name` in messages) through `mapping` as a stream:
    /// every good row is handed to `keep` as soon as it is read (which may refuse it, e.g. for
    /// a memory budget), so a reader that keeps less than a [`CampaignRow`] per row (the
    /// observation loader) never holds the whole table twice.
    pub fn stream(
        name: impl AsRef<Path>,
        reader: impl BufRead,
        mapping: &Mapping,
        options: ReadOptions,
        mut keep: impl FnMut(CampaignRow) -> Result<(), DriverError>,
    ) -> Result<CampaignSummary, DriverError> {
        let path = name.as_ref();
        let at = |line: usize, reason: String| DriverError::Line {
            path: path.to_path_buf(),
            line,
            reason,
        };
        mapping.check().map_err(|r| {
            DriverError::Invalid(format!("{}: the column mapping: {r}", path.display()))
        })?;
        let mut lines = CappedLines::new(reader);
        // The next non-blank line: its number and its text (`Err`: not UTF-8, a bad row).
        let next = |lines: &mut CappedLines<_>| -> Result<Option<Text>, DriverError> {
            for raw in lines.by_ref() {
                match raw {
                    Ok(raw) => {
                        let number = raw.number;
                        let mut bytes = raw.bytes;
                        if bytes.last() == Some(&b'\r') {
                            bytes.pop();
                        }
                        // Spreadsheets often start a UTF-8 export with a byte-order mark; it
                        // is not part of the first column's name.
                        if number == 1 && bytes.starts_with(b"\xEF\xBB\xBF") {
                            bytes.drain(..3);
                        }
                        if bytes.iter().all(u8::is_ascii_whitespace) {
                            continue;
                        }
                        let text = String::from_utf8(bytes)
                            .map_err(|_| "the line is not UTF-8 text".to_owned());
                        return Ok(Some((number, text)));
                    }
                    Err(LineError::Io(source)) => {
                        return Err(DriverError::File {
                            path: path.to_path_buf(),
                            what: "cannot read the measurement table",
                            source,
                        });
                    }
                    Err(e @ LineError::TooLong { number }) => return Err(at(number, e.reason())),
                }
            }
            Ok(None)
        };
        let mut separator = mapping.separator;
        let mut pending = None;
        let header = if mapping.header {
            let Some((n, text)) = next(&mut lines)? else {
                return Err(DriverError::Invalid(format!(
                    "{}: empty, not even a header row",
                    path.display()
                )));
            };
            let text = text.map_err(|r| at(n, format!("the header row: {r}")))?;
            if separator == Separator::Auto {
                separator = Separator::detect(text.as_bytes());
            }
            let sep = separator.byte().unwrap_or(b',');
            Some((
                n,
                split(&text, sep).map_err(|r| at(n, format!("the header row: {r}")))?,
            ))
        } else {
            pending = next(&mut lines)?;
            if let (Separator::Auto, Some((_, Ok(text)))) = (separator, &pending) {
                separator = Separator::detect(text.as_bytes());
            }
            None
        };
        let sep = separator.byte().unwrap_or(b',');
        let header_line = header.as_ref().map_or(1, |(n, _)| *n);
        let layout =
            Layout::new(mapping, header.map(|(_, h)| h)).map_err(|r| at(header_line, r))?;

        let mut kept = 0usize;
        let mut bad = Vec::new();
        let mut bad_count = 0usize;
        while let Some((n, text)) = match pending.take() {
            Some(item) => Some(item),
            None => next(&mut lines)?,
        } {
            match text
                .and_then(|t| split(&t, sep))
                .and_then(|f| layout.row(n, &f))
            {
                Ok(row) => {
                    kept += 1;
                    keep(row)?;
                }
                Err(reason) => {
                    bad_count += 1;
                    if options.invalid_rows == InvalidRows::Skip || bad.len() < ROWS_SHOWN {
                        bad.push(BadRow { line: n, reason });
                    }
                }
            }
        }
        if bad_count > 0 && options.invalid_rows == InvalidRows::Error {
            return Err(DriverError::Rows {
                path: path.to_path_buf(),
                count: bad_count,
                rows: bad,
            });
        }
        if kept == 0 {
            return Err(DriverError::Invalid(format!(
                "{}: no rows{}",
                path.display(),
                if bad_count > 0 {
                    format!(" left after skipping {bad_count} bad rows")
                } else {
                    String::new()
                }
            )));
        }
        let name = |i: &usize| layout.names.get(*i).cloned().unwrap_or((i + 1).to_string());
        let format = Format {
            separator: (sep as char).to_string(),
            decimal: match mapping.decimal {
                Decimal::Point => ".".into(),
                Decimal::Comma => ",".into(),
            },
            joints: layout.joints.iter().map(name).collect(),
            points: layout
                .points
                .iter()
                .map(|p| [name(&p[0]), name(&p[1]), name(&p[2])])
                .collect(),
            rotation: layout.convention,
            rotation_columns: layout.rotation.iter().map(name).collect(),
            units: mapping.units.clone(),
            std_columns: layout
                .std_position
                .iter()
                .chain(&layout.std_rotation)
                .map(name)
                .collect(),
            ignored: layout.ignored.clone(),
        };
        Ok(CampaignSummary {
            path: path.to_path_buf(),
            rows: kept,
            skipped: bad,
            format,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.format.joints.len()
    }

    /// Whether the rows are positions only (no orientation).
    pub fn is_positions_only(&self) -> bool {
        self.format.rotation == Convention::None
    }

    /// Points per row (1 for poses).
    pub fn points(&self) -> usize {
        self.format.points.len()
    }
}

#[cfg(test)]
mod tests;
