//! Loading observation files as streams: the line cap for every line, the memory the rows will
//! take checked against a budget before they are kept, and the JSON-lines form.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use super::Observation;
use crate::lines::{CappedLines, LineError, too_long_reason};
use crate::record::parse_record_line;
use crate::repeats::PoseTolerance;
use crate::{DriverError, MAX_LINE_BYTES};

/// Memory that loading observations may take: checked before the rows are kept (from the
/// file's line count, for a regular file) and as they are read (for a pipe).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObservationBudget {
    /// The most bytes the rows may take (`--max-memory`).
    pub max_bytes: u64,
    /// Bytes per row the caller adds to [`super::Observations::bytes_per_row`] (its own copies
    /// of the rows, e.g. predictions for every row).
    pub extra_bytes_per_row: u64,
}

/// How [`super::Observations::load_with`] reads a file.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadOptions {
    /// The memory budget, if any.
    pub budget: Option<ObservationBudget>,
    /// How far apart two rows of the same movement may be (see [`crate::find_repeats`]).
    pub tolerance: PoseTolerance,
}

/// The budget as applied to one file: the budget and the file's line count, when known.
#[derive(Debug, Clone, Copy)]
pub(super) struct Limits {
    budget: Option<ObservationBudget>,
    lines: Option<u64>,
}

impl Limits {
    /// No limit (text already in memory).
    pub(super) const NONE: Limits = Limits {
        budget: None,
        lines: None,
    };

    /// Bytes per row of `dof` joints under this budget.
    fn per_row(&self, dof: usize) -> u64 {
        super::Observations::bytes_per_row(dof) + self.budget.map_or(0, |b| b.extra_bytes_per_row)
    }

    /// Checks `rows` rows of `dof` joints against the budget.
    fn check(&self, path: &Path, dof: usize, rows: u64, up_front: bool) -> Result<(), DriverError> {
        let Some(budget) = self.budget else {
            return Ok(());
        };
        let per_row = self.per_row(dof);
        let needed = u128::from(rows) * u128::from(per_row);
        if needed <= u128::from(budget.max_bytes) {
            return Ok(());
        }
        Err(DriverError::TooLarge {
            path: path.to_path_buf(),
            rows,
            up_front,
            dof,
            per_row,
            needed,
            limit: budget.max_bytes,
        })
    }

    /// Once the joint count is known: refuses a file whose line count cannot fit, and reserves
    /// the rows of one that can (so the vectors do not double past the budget).
    pub(super) fn reserve(
        &self,
        path: &Path,
        dof: usize,
        rows: &mut Vec<Observation>,
        lines: &mut Vec<usize>,
    ) -> Result<(), DriverError> {
        if let Some(n) = self.lines {
            self.check(path, dof, n, true)?;
            if self.budget.is_some() {
                let n = usize::try_from(n).unwrap_or(usize::MAX);
                rows.reserve_exact(n);
                lines.reserve_exact(n);
            }
        }
        Ok(())
    }

    /// Checks the rows kept so far (for inputs whose line count was not known up front).
    pub(super) fn check_kept(
        &self,
        path: &Path,
        dof: usize,
        kept: usize,
    ) -> Result<(), DriverError> {
        if self.lines.is_none() && kept.is_multiple_of(1024) {
            self.check(path, dof, kept as u64, false)?;
        }
        Ok(())
    }
}

/// The line count of a regular file and its first non-blank byte, read in chunks (the first
/// line over the cap is an error naming it); `None` for anything else (a pipe can be read once
/// only).
fn count_lines(path: &Path, file: &File) -> Result<Option<(u64, Option<u8>)>, DriverError> {
    let regular = file.metadata().map(|m| m.is_file()).unwrap_or(false);
    if !regular {
        return Ok(None);
    }
    let fail = |source| DriverError::File {
        path: path.to_path_buf(),
        what: "cannot read the observation file",
        source,
    };
    let mut reader = file;
    let mut buf = vec![0u8; 1 << 16];
    let (mut lines, mut run, mut first) = (0u64, 0usize, None);
    loop {
        let n = match reader.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(fail(e)),
        };
        if first.is_none() {
            first = buf[..n].iter().copied().find(|b| !b.is_ascii_whitespace());
        }
        for &b in &buf[..n] {
            if b == b'\n' {
                lines += 1;
                run = 0;
            } else {
                run += 1;
                if run > MAX_LINE_BYTES {
                    return Err(DriverError::Line {
                        path: path.to_path_buf(),
                        line: usize::try_from(lines + 1).unwrap_or(usize::MAX),
                        reason: too_long_reason(),
                    });
                }
            }
        }
    }
    Ok(Some((lines + u64::from(run > 0), first)))
}

/// Whether the first non-blank byte in the buffer of `reader` is `{` (JSON lines); the bytes
/// stay in the reader. For inputs that cannot be read twice (a pipe): a regular file's first
/// byte is found by [`count_lines`].
fn starts_with_brace(reader: &mut impl BufRead) -> std::io::Result<bool> {
    let chunk = reader.fill_buf()?;
    Ok(chunk
        .iter()
        .find(|b| !b.is_ascii_whitespace())
        .is_some_and(|&b| b == b'{'))
}

/// Parses JSON lines in the record format from `reader` (blank lines skipped): the
/// observations and their line numbers.
pub(super) fn parse_jsonl(
    path: &Path,
    reader: impl BufRead,
    limits: &Limits,
) -> Result<(Vec<Observation>, Vec<usize>), DriverError> {
    let mut rows: Vec<Observation> = Vec::new();
    let mut lines = Vec::new();
    for raw in CappedLines::new(reader) {
        let raw = raw.map_err(|e| match e {
            LineError::TooLong { number } => DriverError::Line {
                path: path.to_path_buf(),
                line: number,
                reason: e.reason(),
            },
            LineError::Io(source) => DriverError::File {
                path: path.to_path_buf(),
                what: "cannot read the observation file",
                source,
            },
        })?;
        let bad = |reason: String| DriverError::Line {
            path: path.to_path_buf(),
            line: raw.number,
            reason,
        };
        let text =
            std::str::from_utf8(&raw.bytes).map_err(|_| bad("the line is not UTF-8".into()))?;
        if text.trim().is_empty() {
            continue;
        }
        let obs = parse_record_line(text.trim_end_matches('\r')).map_err(|e| bad(e.to_string()))?;
        if rows.is_empty() {
            limits.reserve(path, obs.joints.len(), &mut rows, &mut lines)?;
        }
        limits.check_kept(path, obs.joints.len(), rows.len())?;
        rows.push(obs);
        lines.push(raw.number);
    }
    Ok((rows, lines))
}

/// Opens `path` for loading: the file, its line count and its format (JSON lines or CSV).
pub(super) fn open(path: &Path) -> Result<(BufReader<File>, Option<u64>, bool), DriverError> {
    let fail = |source| DriverError::File {
        path: path.to_path_buf(),
        what: "cannot read the observation file",
        source,
    };
    let file = File::open(path).map_err(fail)?;
    match count_lines(path, &file)? {
        Some((lines, first)) => {
            let reader = BufReader::with_capacity(1 << 16, File::open(path).map_err(fail)?);
            Ok((reader, Some(lines), first == Some(b'{')))
        }
        None => {
            let mut reader = BufReader::with_capacity(1 << 16, file);
            let jsonl = starts_with_brace(&mut reader).map_err(fail)?;
            Ok((reader, None, jsonl))
        }
    }
}

impl Limits {
    pub(super) fn new(budget: Option<ObservationBudget>, lines: Option<u64>) -> Self {
        Limits { budget, lines }
    }
}
