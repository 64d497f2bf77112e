//! Reading a record file back ([`read_record`]): streamed line by line under the line cap, a
//! file that is not a record refused before anything is changed, a cut last line tolerated
//! only after a good one, and repeated movements checked to agree.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use crate::DriverError;
use crate::lines::{CappedLines, LineError};
use crate::observations::Observation;
use crate::protocol::excerpt;
use crate::repeats::{PoseTolerance, find_repeats};

use super::parse_record_line;

/// A cut last line of a record file (what a kill in the middle of a write leaves), reported
/// and ignored by [`read_record`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CutLine {
    /// Its line number, from 1.
    pub line: usize,
    /// Its length in bytes.
    pub bytes: usize,
    /// Its beginning, for the report.
    pub excerpt: String,
}

/// A record file as read by [`read_record`].
#[derive(Debug, Clone)]
pub struct RecordFile {
    /// The observations, in file order.
    pub observations: Vec<Observation>,
    /// The line of each observation, from 1.
    pub lines: Vec<usize>,
    /// The cut last line, if any (ignored).
    pub cut: Option<CutLine>,
    /// Bytes up to the end of the last good line (where appending must continue).
    pub good_bytes: u64,
    /// Movements recorded more than once (every repeat agreeing with the first within the
    /// tolerance), as groups of observation indices: kept as they are, since a run that repeats
    /// a movement (a reference observed several times) replays them one each.
    pub repeats: Vec<Vec<usize>>,
}

/// Reads a record file written by [`crate::Recorder`], checking repeated movements against
/// [`PoseTolerance::DEFAULT`] (see [`read_record_with`]).
pub fn read_record(path: impl AsRef<Path>) -> Result<RecordFile, DriverError> {
    read_record_with(path, &PoseTolerance::DEFAULT)
}

/// Reads a record file written by [`crate::Recorder`].
///
/// Every line must be a record line (at most [`crate::MAX_LINE_BYTES`] long), except the
/// last one when it has no newline, does not parse and follows at least one good line: that is
/// where a killed run stopped writing, and it is reported in [`RecordFile::cut`] and ignored.
/// A file whose first line is not a record line is not a record ([`DriverError::NotARecord`]);
/// any other bad line is an error naming it. The same movement recorded twice with poses
/// farther apart than `tolerance` is an error naming both lines
/// ([`DriverError::Disagree`]). A missing file reads as empty. The file is never changed.
pub fn read_record_with(
    path: impl AsRef<Path>,
    tolerance: &PoseTolerance,
) -> Result<RecordFile, DriverError> {
    let path = path.as_ref();
    match File::open(path) {
        Ok(f) => parse_record(path, BufReader::new(f), tolerance),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            parse_record(path, &[][..], tolerance)
        }
        Err(source) => Err(DriverError::File {
            path: path.to_path_buf(),
            what: "cannot open the record file",
            source,
        }),
    }
}

pub(crate) fn parse_record(
    path: &Path,
    reader: impl std::io::BufRead,
    tolerance: &PoseTolerance,
) -> Result<RecordFile, DriverError> {
    let mut observations: Vec<Observation> = Vec::new();
    let mut lines = Vec::new();
    let mut cut = None;
    let mut good_bytes = 0u64;
    let line_error = |line: usize, reason: String| DriverError::Line {
        path: path.to_path_buf(),
        line,
        reason,
    };
    for raw in CappedLines::new(reader) {
        let raw = raw.map_err(|e| match e {
            LineError::TooLong { number } if lines.is_empty() => DriverError::NotARecord {
                path: path.to_path_buf(),
                line: number,
                reason: e.reason(),
            },
            LineError::TooLong { number } => line_error(number, e.reason()),
            LineError::Io(source) => DriverError::File {
                path: path.to_path_buf(),
                what: "cannot read the record file",
                source,
            },
        })?;
        let end = raw.start + raw.bytes.len() as u64 + u64::from(raw.newline);
        let parsed = match std::str::from_utf8(&raw.bytes) {
            Ok(t) if t.trim().is_empty() => None,
            Ok(t) => Some(parse_record_line(t.trim_end_matches('\r')).map_err(|e| e.to_string())),
            Err(_) => Some(Err("the line is not UTF-8".to_owned())),
        };
        match parsed {
            None => good_bytes = end,
            Some(Ok(obs)) => {
                if let Some(first) = observations.first()
                    && first.joints.len() != obs.joints.len()
                {
                    return Err(line_error(
                        raw.number,
                        format!(
                            "`move` has {} joints, earlier lines have {}",
                            obs.joints.len(),
                            first.joints.len()
                        ),
                    ));
                }
                observations.push(obs);
                lines.push(raw.number);
                good_bytes = end;
            }
            Some(Err(reason)) if observations.is_empty() => {
                return Err(DriverError::NotARecord {
                    path: path.to_path_buf(),
                    line: raw.number,
                    reason,
                });
            }
            Some(Err(_)) if !raw.newline => {
                cut = Some(CutLine {
                    line: raw.number,
                    bytes: raw.bytes.len(),
                    excerpt: excerpt(&String::from_utf8_lossy(&raw.bytes)),
                });
            }
            Some(Err(reason)) => return Err(line_error(raw.number, reason)),
        }
    }
    let repeats = find_repeats(
        observations.len(),
        |i| &observations[i].joints,
        |a, b| tolerance.pose_disagreement(&observations[a].pose, &observations[b].pose),
    )
    .map_err(|c| DriverError::Disagree {
        path: path.to_path_buf(),
        first: lines[c.first],
        second: lines[c.second],
        reason: c.reason,
    })?;
    Ok(RecordFile {
        observations,
        lines,
        cut,
        good_bytes,
        repeats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::record_line;
    use kinedec_lie::{Se3, Vector3};

    fn pose(x: f64) -> Se3 {
        Se3::from_translation(Vector3::new(x, 0.1, -0.2))
    }

    fn parse(text: &[u8]) -> Result<RecordFile, DriverError> {
        parse_record(Path::new("run.jsonl"), text, &PoseTolerance::DEFAULT)
    }

    #[test]
    fn only_a_cut_last_line_after_a_good_one_is_tolerated() {
        let a = record_line(&[0.0, 1.0], &pose(0.5));
        let b = record_line(&[0.5, 1.0], &pose(0.25));
        let whole = format!("{a}\n{b}\n");
        let cut = format!("{a}\n{}", &b[..b.len() / 2]);
        let r = parse(whole.as_bytes()).unwrap();
        assert_eq!(
            (r.observations.len(), r.cut.clone(), r.good_bytes),
            (2, None, whole.len() as u64)
        );
        let r = parse(cut.as_bytes()).unwrap();
        assert_eq!(r.observations.len(), 1);
        assert_eq!(r.good_bytes, a.len() as u64 + 1);
        let c = r.cut.unwrap();
        assert_eq!((c.line, c.bytes), (2, b.len() / 2));
        // The same damage before the last line is an error naming the line.
        let middle = format!("{a}\n{}\n{a}\n", &b[..b.len() / 2]);
        let e = parse(middle.as_bytes()).unwrap_err();
        assert!(e.to_string().starts_with("run.jsonl:2: "), "{e}");
        // A last line without newline that parses is kept.
        let r = parse(format!("{a}\n{b}").as_bytes()).unwrap();
        assert_eq!((r.observations.len(), r.cut), (2, None));
        let mixed = format!("{a}\n{}\n", record_line(&[0.5], &pose(0.25)));
        let e = parse(mixed.as_bytes()).unwrap_err();
        assert!(
            e.to_string().contains("run.jsonl:2: `move` has 1 joints"),
            "{e}"
        );
    }

    #[test]
    fn a_file_that_is_not_a_record_is_refused() {
        // A model file (one JSON line without newline), a binary file, a cut first line, a
        // gigabyte of zeros in miniature: none is "a record with a cut last line".
        let a = record_line(&[0.0, 1.0], &pose(0.5));
        for (text, line) in [
            (br#"{"format":"kinedec-model","version":2}"#.to_vec(), 1),
            (vec![0x7f, b'E', b'L', b'F', 0, 1, 2, 0xff], 1),
            (a.as_bytes()[..a.len() / 2].to_vec(), 1),
            (b"\n\n   \nq1,q2,x\n".to_vec(), 4),
            (vec![0u8; crate::MAX_LINE_BYTES + 10], 1),
        ] {
            let e = parse(&text).unwrap_err();
            assert!(
                matches!(&e, DriverError::NotARecord { line: l, .. } if *l == line),
                "{e:?}"
            );
            assert!(
                e.to_string()
                    .starts_with(&format!("run.jsonl:{line}: not a record file")),
                "{e}"
            );
        }
    }

    #[test]
    fn repeated_movements_must_agree() {
        let q = [0.0, 1.0];
        let a = record_line(&q, &pose(0.5));
        let near = record_line(&q, &pose(0.5004));
        let far = record_line(&q, &pose(1.5));
        let other = record_line(&[0.5, 1.0], &pose(0.25));
        let r = parse(format!("{a}\n{other}\n{near}\n").as_bytes()).unwrap();
        assert_eq!(r.repeats, vec![vec![0, 2]]);
        assert_eq!(r.observations.len(), 3, "repeats are kept for the replay");
        let e = parse(format!("{a}\n{other}\n{near}\n{far}\n").as_bytes()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "run.jsonl: lines 1 and 4 record the same movement (every joint within 1e-9) but \
             disagree: positions 1000.000 mm apart (the tolerance is 1.000 mm)"
        );
    }
}
