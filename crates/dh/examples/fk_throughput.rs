//! Measures batch FK throughput outside criterion, for `perf stat` (cycles per configuration
//! do not depend on how loaded the machine is):
//! `cargo run --release -p kinedec-dh --example fk_throughput -- [dof] [rounds]`.

use std::time::Instant;

use kinedec_lie::Se3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dof: usize = args.next().map_or(Ok(8), |s| s.parse())?;
    let rounds: usize = args.next().map_or(Ok(100), |s| s.parse())?;
    let arm = kinedec_dh::presets::paper_arm(dof)?;
    let count = 100_000;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let qs = arm.random_configurations(count, &mut rng)?.concat();
    let mut out = vec![Se3::identity(); count];
    let start = Instant::now();
    for _ in 0..rounds {
        arm.fk_batch(&qs, &mut out)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let configs = (count * rounds) as f64;
    println!(
        "{dof}-DOF batch FK: {configs} configurations in {seconds:.3} s = {:.2} M/s (wall clock)",
        configs / seconds / 1e6
    );
    Ok(())
}
