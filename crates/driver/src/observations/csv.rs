//! The CSV form of observation files, read as a stream through the campaign reader's plain
//! form ([`crate::campaign::Mapping::plain`], which owns the CSV format): a header naming the
//! columns (see the notes of [`crate::Observations`]), then one row per observation. An
//! observation of a movement is a pose, so a positions-only row is an error here.

use std::io::BufRead;
use std::path::Path;

use super::Observation;
use super::load::Limits;
use crate::DriverError;
use crate::campaign::{Campaign, Mapping, Measurement, ReadOptions};

/// Parses a CSV table with a header from `reader` (named `path` in messages): the observations
/// and their line numbers. `limits` bound the rows kept (checked once the first row gives the
/// joint count).
pub(super) fn parse_csv(
    path: &Path,
    reader: impl BufRead,
    limits: &Limits,
) -> Result<(Vec<Observation>, Vec<usize>), DriverError> {
    let mut rows: Vec<Observation> = Vec::new();
    let mut lines = Vec::new();
    Campaign::stream(
        path,
        reader,
        &Mapping::plain(),
        ReadOptions::default(),
        |row| {
            let Measurement::Pose(pose) = row.measurement else {
                return Err(DriverError::Line {
                    path: path.to_path_buf(),
                    line: row.line,
                    reason: "positions only (no qw, qx, qy, qz or r11 … r33): an observation \
                             of a movement needs the pose"
                        .into(),
                });
            };
            if rows.is_empty() {
                limits.reserve(path, row.joints.len(), &mut rows, &mut lines)?;
            }
            limits.check_kept(path, row.joints.len(), rows.len())?;
            rows.push(Observation {
                joints: row.joints,
                pose,
            });
            lines.push(row.line);
            Ok(())
        },
    )?;
    Ok((rows, lines))
}
