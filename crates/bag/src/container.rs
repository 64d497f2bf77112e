//! The files of a bag and the stream of their messages.
//!
//! A bag is a single `.mcap` file or a rosbag2 directory: `metadata.yaml` naming its
//! `relative_file_paths`, the storage `mcap`. Only those two keys are read from the YAML
//! (a small line parser, below), and a directory without `metadata.yaml` is read as its
//! `.mcap` files in name order, as `ros2 bag reindex` would rebuild it.
//!
//! Messages are streamed with [`mcap::io::MessageReader`]: memory grows with the largest chunk,
//! not with the file, and chunk CRCs are checked, so a corrupted chunk is an error, not a wrong
//! number.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use mcap::sans_io::LinearReaderOptions;

use crate::BagError;

/// The MCAP magic that starts every MCAP file.
pub const MCAP_MAGIC: &[u8] = mcap::MAGIC;

/// Largest record (or compressed chunk buffered for decompression) the reader accepts, bytes:
/// `ros2 bag record` writes chunks of about 1 MiB; this bounds the reader's memory on a
/// corrupt length field.
pub const RECORD_LIMIT: usize = 256 << 20;

/// Whether `path` looks like a bag rather than a JSON-lines or CSV observation file: a
/// directory, a file named `*.mcap`, or a file starting with the MCAP magic.
pub fn is_bag(path: &Path) -> bool {
    if path.is_dir() {
        return true;
    }
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    {
        return true;
    }
    let mut head = [0u8; 8];
    File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
        .is_ok_and(|()| head == MCAP_MAGIC)
}

/// The `.mcap` files of a bag, in reading order.
pub fn bag_files(path: &Path) -> Result<Vec<PathBuf>, BagError> {
    if !path.is_dir() {
        if !path.exists() {
            return Err(BagError::NotABag {
                path: path.to_path_buf(),
                reason: "no such file or directory".into(),
            });
        }
        return Ok(vec![path.to_path_buf()]);
    }
    let meta = path.join("metadata.yaml");
    if meta.exists() {
        let text = std::fs::read_to_string(&meta).map_err(|error| BagError::File {
            path: meta.clone(),
            what: "cannot read the bag's metadata",
            error,
        })?;
        let fields = metadata(&text).map_err(|reason| BagError::NotABag {
            path: meta.clone(),
            reason,
        })?;
        if let Some(storage) = fields.storage.filter(|s| s != "mcap") {
            return Err(BagError::NotABag {
                path: meta,
                reason: format!(
                    "storage {storage:?}: kinedec reads MCAP bags (`ros2 bag convert` converts others)"
                ),
            });
        }
        if fields.files.is_empty() {
            return Err(BagError::NotABag {
                path: meta,
                reason: "relative_file_paths lists no file".into(),
            });
        }
        return Ok(fields.files.iter().map(|f| path.join(f)).collect());
    }
    let listing = std::fs::read_dir(path).map_err(|error| BagError::File {
        path: path.to_path_buf(),
        what: "cannot list the bag directory",
        error,
    })?;
    let mut files: Vec<PathBuf> = listing
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(BagError::NotABag {
            path: path.to_path_buf(),
            reason: "a directory with neither metadata.yaml nor .mcap files".into(),
        });
    }
    Ok(files)
}

/// What kinedec needs of a rosbag2 `metadata.yaml`.
#[derive(Debug, Default, PartialEq)]
pub(crate) struct Metadata {
    pub(crate) storage: Option<String>,
    pub(crate) files: Vec<String>,
}

/// Reads `storage_identifier` and `relative_file_paths` (a block list or a flow list) from a
/// rosbag2 `metadata.yaml`; other keys are skipped.
pub(crate) fn metadata(text: &str) -> Result<Metadata, String> {
    let mut out = Metadata::default();
    let unquote = |s: &str| s.trim().trim_matches(|c| c == '"' || c == '\'').to_owned();
    let mut lines = text.lines().enumerate().peekable();
    while let Some((i, line)) = lines.next() {
        let indent = line.len() - line.trim_start().len();
        let body = line.trim();
        if let Some(v) = body.strip_prefix("storage_identifier:") {
            out.storage = Some(unquote(v));
        } else if let Some(v) = body.strip_prefix("relative_file_paths:") {
            let v = v.trim();
            if let Some(list) = v.strip_prefix('[') {
                let Some(list) = list.strip_suffix(']') else {
                    return Err(format!(
                        "line {}: relative_file_paths: an unclosed [ list",
                        i + 1
                    ));
                };
                out.files = list
                    .split(',')
                    .map(unquote)
                    .filter(|s| !s.is_empty())
                    .collect();
                continue;
            }
            if !v.is_empty() {
                return Err(format!(
                    "line {}: relative_file_paths: expected a list, found {v:?}",
                    i + 1
                ));
            }
            while let Some((_, next)) = lines.peek() {
                let t = next.trim_start();
                let item_indent = next.len() - t.len();
                match t.strip_prefix("- ") {
                    Some(item) if item_indent >= indent => {
                        out.files.push(unquote(item));
                        lines.next();
                    }
                    _ if t.is_empty() => {
                        lines.next();
                    }
                    _ => break,
                }
            }
        }
    }
    if let Some(f) = out
        .files
        .iter()
        .find(|f| Path::new(f).is_absolute() || f.contains(".."))
    {
        return Err(format!(
            "relative_file_paths: {f:?} is not a path inside the bag"
        ));
    }
    Ok(out)
}

/// One message handed to a visitor of [`each_message`].
#[derive(Debug)]
pub struct RawMessage<'a> {
    /// The topic.
    pub topic: &'a str,
    /// The schema (message type) name, `""` when the channel has none.
    pub schema: &'a str,
    /// The channel's message encoding (`cdr` for ROS 2).
    pub encoding: &'a str,
    /// The log time, nanoseconds.
    pub log_time: u64,
    /// The serialised message.
    pub data: &'a [u8],
}

/// Every message of the bag's `files` in order, handed to `visit`; the first error stops.
pub fn each_message(
    files: &[PathBuf],
    mut visit: impl FnMut(&Path, RawMessage<'_>) -> Result<(), BagError>,
) -> Result<(), BagError> {
    for path in files {
        let file = File::open(path).map_err(|error| BagError::File {
            path: path.clone(),
            what: "cannot open the bag file",
            error,
        })?;
        let options = LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LIMIT);
        let reader = mcap::io::MessageReader::new_with_options(
            BufReader::with_capacity(1 << 16, file),
            options,
        );
        for message in reader {
            let message = message.map_err(|error| BagError::Mcap {
                path: path.clone(),
                error,
            })?;
            let channel = &message.channel;
            let schema = channel.schema.as_ref().map_or("", |s| s.name.as_str());
            visit(
                path,
                RawMessage {
                    topic: &channel.topic,
                    schema,
                    encoding: &channel.message_encoding,
                    log_time: message.log_time,
                    data: &message.data,
                },
            )?;
        }
    }
    Ok(())
}

/// The topics of a bag with their types and message counts, by topic name.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Topics(pub BTreeMap<String, (String, u64)>);

impl Topics {
    /// Counts `message`.
    pub(crate) fn count(&mut self, message: &RawMessage<'_>) -> u64 {
        let entry = self
            .0
            .entry(message.topic.to_owned())
            .or_insert_with(|| (message.schema.to_owned(), 0));
        entry.1 += 1;
        entry.1 - 1
    }

    /// The type of `topic`, if the bag has it.
    pub fn kind(&self, topic: &str) -> Option<&str> {
        self.0.get(topic).map(|(t, _)| t.as_str())
    }

    /// The topics of type `kind`.
    pub fn of_kind(&self, kind: &str) -> Vec<&str> {
        self.0
            .iter()
            .filter(|(_, (t, _))| t == kind)
            .map(|(n, _)| n.as_str())
            .collect()
    }
}

impl std::fmt::Display for Topics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_empty() {
            return write!(f, "no messages");
        }
        for (i, (topic, (kind, n))) in self.0.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            let kind = if kind.is_empty() { "no schema" } else { kind };
            write!(f, "{topic} ({kind}, {n} messages)")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metadata_reads_the_file_list_and_storage() {
        let text = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  \
                    relative_file_paths:\n    - run_0.mcap\n    - \"run_1.mcap\"\n  duration:\n    \
                    nanoseconds: 12\n  files:\n    - path: run_0.mcap\n";
        let m = metadata(text).unwrap();
        assert_eq!(m.storage.as_deref(), Some("mcap"));
        assert_eq!(m.files, vec!["run_0.mcap", "run_1.mcap"]);
        let flow = metadata("relative_file_paths: [a.mcap, 'b.mcap']\n").unwrap();
        assert_eq!(flow.files, vec!["a.mcap", "b.mcap"]);
        assert!(metadata("relative_file_paths: [a.mcap\n").is_err());
        assert!(metadata("relative_file_paths:\n  - ../etc/passwd\n").is_err());
    }
}
