//! The bag reader's memory on a large bag (docs/BENCHMARKS.md, "ROS 2 bags").
//!
//! ```text
//! cargo run --release -p kinedec-bag --example large_bag -- write BAG.mcap GIGABYTES
//! /usr/bin/time -v cargo run --release -p kinedec-bag --example large_bag -- read BAG.mcap
//! ```
//!
//! `write` records a campaign of a six-joint arm as an uncompressed MCAP (what `ros2 bag
//! record` writes by default): joint states at 500 Hz, a PoseStamped tracker at 200 Hz, a
//! 1 s move and a 1 s dwell per movement, until the file reaches the size asked. `read` finds
//! its settled samples and prints the count and the report; run it under `/usr/bin/time -v` for
//! the peak resident set size.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;

use kinedec_bag::cdr::{encode_joint_state, encode_pose_stamped};
use kinedec_bag::{
    BagOptions, JOINT_STATE, JOINT_STATE_SCHEMA, POSE_STAMPED, POSE_STAMPED_SCHEMA, read_settled,
};
use kinedec_lie::{Se3, Vector3};

const NAMES: [&str; 6] = ["j1", "j2", "j3", "j4", "j5", "j6"];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [cmd, path, gb] if cmd == "write" => write(path, gb.parse()?),
        [cmd, path] if cmd == "read" => {
            let names = NAMES.iter().map(|s| s.to_string()).collect();
            let start = std::time::Instant::now();
            let settled = read_settled(path, &BagOptions::new(names))?;
            let r = &settled.report;
            println!(
                "{} samples from {} joint states and {} tracker messages in {:.1} s; {}",
                settled.samples.len(),
                r.joint_states,
                r.tracker_messages,
                start.elapsed().as_secs_f64(),
                r.rejections_line()
            );
            Ok(())
        }
        _ => Err("usage: large_bag write BAG GIGABYTES | large_bag read BAG".into()),
    }
}

fn write(path: &str, gigabytes: f64) -> Result<(), Box<dyn std::error::Error>> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(None)
        .create(BufWriter::new(File::create(path)?))?;
    let meta = BTreeMap::new();
    let js = w.add_schema(JOINT_STATE, "ros2msg", JOINT_STATE_SCHEMA.as_bytes())?;
    let ps = w.add_schema(POSE_STAMPED, "ros2msg", POSE_STAMPED_SCHEMA.as_bytes())?;
    let joints = w.add_channel(js, "/joint_states", "cdr", &meta)?;
    let tracker = w.add_channel(ps, "/tracker/pose", "cdr", &meta)?;
    let names: Vec<String> = NAMES.iter().map(|s| s.to_string()).collect();
    let limit = (gigabytes * 1e9) as u64;
    let (mut bytes, mut k, mut movement) = (0u64, 0u64, 0u64);
    // Ticks of 1 ms: a joint state every 2 ms (500 Hz), a tracker pose every 5 ms (200 Hz).
    let t0 = 1_700_000_000_000_000_000u64;
    while bytes < limit {
        let t = k as f64 * 1e-3;
        let phase = t % 2.0;
        movement = (t / 2.0) as u64;
        // Joint targets per movement, a 1 s min-jerk move then a 1 s dwell.
        let target = |m: u64| -> [f64; 6] {
            std::array::from_fn(|j| ((m * 7 + j as u64 * 3) % 11) as f64 * 0.1 - 0.5)
        };
        let (a, b) = (target(movement.saturating_sub(1)), target(movement));
        let s = phase.min(1.0);
        let s = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        let q: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + (y - x) * s).collect();
        let stamp = t0 + k * 1_000_000;
        let header = |channel_id, sequence| mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: stamp,
            publish_time: stamp,
        };
        if k % 2 == 0 {
            let data = encode_joint_state(stamp, &names, &q);
            bytes += data.len() as u64 + 31;
            w.write_to_known_channel(&header(joints, k as u32), &data)?;
        }
        if k % 5 == 0 {
            let pose =
                Se3::from_translation(Vector3::new(q[0], q[1], q[2])) * Se3::from_rotation_z(q[3]);
            let data = encode_pose_stamped(stamp, "world", &pose);
            bytes += data.len() as u64 + 31;
            w.write_to_known_channel(&header(tracker, k as u32), &data)?;
        }
        k += 1;
    }
    w.finish()?;
    println!(
        "{path}: {movement} movements, {:.2} GB of messages",
        bytes as f64 / 1e9
    );
    Ok(())
}
