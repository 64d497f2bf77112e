//! Line-by-line reading of text inputs with every line capped at [`MAX_LINE_BYTES`]: a record
//! file, an observation file and a driver's output are read through the same rule, so a file
//! without newlines (a gigabyte of zeros, a binary file) costs at most one capped line of memory
//! before it is refused, whatever its size.

use std::io::{BufRead, Read};

use crate::MAX_LINE_BYTES;

/// One line as read: its number, where it starts, its bytes (without the newline) and whether a
/// newline ended it (the last line of a file may lack one).
#[derive(Debug)]
pub(crate) struct RawLine {
    /// Line number, from 1.
    pub number: usize,
    /// Byte offset of its first byte in the input.
    pub start: u64,
    /// The line without its `\n` (a `\r` before it is kept).
    pub bytes: Vec<u8>,
    /// Whether a `\n` ended it.
    pub newline: bool,
}

/// Why a line could not be read.
#[derive(Debug)]
pub(crate) enum LineError {
    /// Line `number` is longer than [`MAX_LINE_BYTES`] (the rest is not read).
    TooLong {
        /// Line number, from 1.
        number: usize,
    },
    /// The input failed.
    Io(std::io::Error),
}

impl LineError {
    /// The message for this error when reading a file: the line and the cap, or the I/O reason.
    pub(crate) fn reason(&self) -> String {
        match self {
            LineError::TooLong { .. } => too_long_reason(),
            LineError::Io(e) => e.to_string(),
        }
    }
}

/// What a too-long line is told: the cap in bytes and in MiB.
pub(crate) fn too_long_reason() -> String {
    format!(
        "the line is longer than {MAX_LINE_BYTES} bytes ({} MiB, the longest line kinedec reads); \
         this is not a file of JSON lines or CSV rows",
        MAX_LINE_BYTES >> 20
    )
}

/// Lines of `reader`, each at most [`MAX_LINE_BYTES`] long.
pub(crate) struct CappedLines<R> {
    reader: R,
    number: usize,
    offset: u64,
    done: bool,
}

impl<R: BufRead> CappedLines<R> {
    pub(crate) fn new(reader: R) -> Self {
        CappedLines {
            reader,
            number: 0,
            offset: 0,
            done: false,
        }
    }
}

impl<R: BufRead> Iterator for CappedLines<R> {
    type Item = Result<RawLine, LineError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let mut bytes = Vec::new();
        let read = (&mut self.reader)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut bytes);
        let n = match read {
            Ok(0) => {
                self.done = true;
                return None;
            }
            Ok(n) => n,
            Err(e) => {
                self.done = true;
                return Some(Err(LineError::Io(e)));
            }
        };
        self.number += 1;
        let newline = bytes.last() == Some(&b'\n');
        if newline {
            bytes.pop();
        }
        if bytes.len() > MAX_LINE_BYTES {
            self.done = true;
            return Some(Err(LineError::TooLong {
                number: self.number,
            }));
        }
        let start = self.offset;
        self.offset += n as u64;
        Some(Ok(RawLine {
            number: self.number,
            start,
            bytes,
            newline,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_carry_numbers_offsets_and_their_newline() {
        let text = b"ab\n\ncd\r\nlast";
        let lines: Vec<RawLine> = CappedLines::new(&text[..]).map(Result::unwrap).collect();
        let got: Vec<(usize, u64, &[u8], bool)> = lines
            .iter()
            .map(|l| (l.number, l.start, &l.bytes[..], l.newline))
            .collect();
        assert_eq!(
            got,
            vec![
                (1, 0, &b"ab"[..], true),
                (2, 3, &b""[..], true),
                (3, 4, &b"cd\r"[..], true),
                (4, 8, &b"last"[..], false),
            ]
        );
    }

    #[test]
    fn a_line_over_the_cap_stops_the_reading() {
        // Exactly at the cap (with or without its newline) is a line; one byte more is not.
        let at_cap = vec![b'x'; MAX_LINE_BYTES];
        let mut with_newline = at_cap.clone();
        with_newline.push(b'\n');
        for input in [&at_cap, &with_newline] {
            let lines: Vec<_> = CappedLines::new(&input[..]).collect();
            assert_eq!(lines.len(), 1);
            assert_eq!(lines[0].as_ref().unwrap().bytes.len(), MAX_LINE_BYTES);
        }
        let mut over = b"ok\n".to_vec();
        over.extend(vec![0u8; MAX_LINE_BYTES + 1]);
        over.extend(b"\nnever read\n");
        let mut lines = CappedLines::new(&over[..]);
        assert!(lines.next().unwrap().is_ok());
        assert!(matches!(
            lines.next(),
            Some(Err(LineError::TooLong { number: 2 }))
        ));
        assert!(lines.next().is_none());
    }
}
