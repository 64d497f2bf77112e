//! The Rust side of `bench/fk_speed.py`: batch FK (`SerialChain::fk_batch`, the kinematics
//! crates' batch API) of the configurations the script wrote, timed the same way (best of
//! `rounds` wall-clock runs), so the Python binding's `Robot.fk` is compared with Rust on the
//! very same input.
//!
//! `fk_speed URDF BASE TIP CONFIGS.f64 ROUNDS [POSES.f64]`: CONFIGS.f64 holds row-major
//! little-endian f64 joint vectors; prints one JSON line; POSES.f64, when given, receives the
//! poses row-major as 4×4 matrices (for the script's agreement check).

use std::time::Instant;

use kinedec_chain::SerialChain;
use kinedec_lie::Se3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [urdf, base, tip, configs, rounds, rest @ ..] = args.as_slice() else {
        return Err("usage: fk_speed URDF BASE TIP CONFIGS.f64 ROUNDS [POSES.f64]".into());
    };
    let chain = SerialChain::from_urdf_file(urdf, Some(base.as_str()), Some(tip.as_str()))?;
    let rounds: usize = rounds.parse()?;
    let bytes = std::fs::read(configs)?;
    if bytes.len() % (8 * chain.dof()) != 0 {
        return Err(format!(
            "{configs}: not a whole number of {}-joint f64 rows",
            chain.dof()
        )
        .into());
    }
    let qs: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
        .collect();
    let count = qs.len() / chain.dof();
    let mut out = vec![Se3::identity(); count];
    let mut best = f64::INFINITY;
    for _ in 0..rounds.max(1) {
        let start = Instant::now();
        chain.fk_batch(&qs, &mut out)?;
        best = best.min(start.elapsed().as_secs_f64());
    }
    // The same API returning fresh poses each call (`fk_many`): what a caller pays who keeps
    // no output buffer, fresh memory included.
    let mut fresh = f64::INFINITY;
    for _ in 0..rounds.max(1) {
        let start = Instant::now();
        let poses = chain.fk_many(&qs)?;
        fresh = fresh.min(start.elapsed().as_secs_f64());
        std::hint::black_box(poses);
    }
    if let Some(path) = rest.first() {
        let mut data = Vec::with_capacity(count * 16 * 8);
        for pose in &out {
            for row in pose.to_rows() {
                for x in row {
                    data.extend_from_slice(&x.to_le_bytes());
                }
            }
        }
        std::fs::write(path, data)?;
    }
    println!(
        "{{\"configs\": {count}, \"best_seconds\": {best}, \"fresh_best_seconds\": {fresh}, \"rounds\": {rounds}, \"threads\": {}}}",
        rayon::current_num_threads()
    );
    Ok(())
}
