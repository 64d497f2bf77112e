//! Fuzz target: ROS 2 bags (`kinedec_bag::read_settled`, what `--observations BAG` reads: the
//! MCAP container, chunks uncompressed, zstd or lz4, and the CDR of the joint states and the
//! tracker) and single CDR messages (`kinedec_bag::cdr`). Any bytes give samples or an error,
//! never a panic; every sample's joints and measurement are finite.
#![no_main]

use std::io::Write;
use std::path::PathBuf;
use std::sync::OnceLock;

use kinedec_bag::{BagOptions, Measurement, cdr, read_settled};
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
        dir.join(format!("kinedec-fuzz-bag-{}.mcap", std::process::id()))
    })
}

fuzz_target!(|data: &[u8]| {
    let _ = cdr::joint_state(data);
    let _ = cdr::pose_stamped(data);
    let _ = cdr::point_stamped(data);
    let _ = cdr::tf_message(data);
    let path = scratch();
    let mut f = std::fs::File::create(path).expect("the scratch file can be written");
    f.write_all(data).expect("the scratch file can be written");
    drop(f);
    // The corpus bags' joints (crates/bag/tests/fixtures).
    let options = BagOptions::new(vec!["shoulder".into(), "elbow".into()]);
    if let Ok(settled) = read_settled(path, &options) {
        for s in &settled.samples {
            assert!(s.joints.iter().all(|v| v.is_finite()), "{s:?}");
            match &s.measurement {
                Measurement::Pose(p) => assert!(p.is_finite(), "{s:?}"),
                Measurement::Position(p) => assert!(p.iter().all(|v| v.is_finite()), "{s:?}"),
            }
        }
    }
});
