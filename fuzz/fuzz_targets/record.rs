//! Fuzz target: record files (`kinedec_driver::read_record`, what `--resume FILE` reads: JSON
//! lines, the last one possibly cut by a killed run) and single record lines
//! (`kinedec_driver::parse_record_line`). Any bytes give a record or an error, never a panic;
//! a record's good part ends on a line boundary within the file.
#![no_main]

use std::io::Write;
use std::path::PathBuf;
use std::sync::OnceLock;

use kinedec_driver::{parse_record_line, read_record};
use libfuzzer_sys::fuzz_target;

/// One scratch file per fuzzing process (the reader takes a path), in memory when `/dev/shm`
/// exists.
fn scratch() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = if std::path::Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        dir.join(format!("kinedec-fuzz-record-{}.jsonl", std::process::id()))
    })
}

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        for line in text.lines().take(4) {
            let _ = parse_record_line(line);
        }
    }
    let path = scratch();
    let mut f = std::fs::File::create(path).expect("the scratch file can be written");
    f.write_all(data).expect("the scratch file can be written");
    drop(f);
    if let Ok(record) = read_record(path) {
        let good = record.good_bytes as usize;
        assert!(
            good <= data.len(),
            "good_bytes {good} beyond the file's {}",
            data.len()
        );
        assert!(good == 0 || data[good - 1] == b'\n' || good == data.len());
    }
});
