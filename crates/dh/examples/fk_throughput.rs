//! Measures batch FK throughput outside criterion, for `perf stat` and for loaded machines:
//! `cargo run --release -p kinedec-dh --example fk_throughput -- [dof] [rounds]`.
//!
//! Prints the wall-clock rate over all rounds and the rate of the fastest round (on a machine
//! shared with other work, the fastest round is the one least disturbed), with the
//! instruction set batch FK ran on; `KINEDEC_FK_SIMD=baseline|avx2|avx512` forces one.

use std::time::Instant;

use kinedec_chain::batch::SimdPath;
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
    let mut fastest = f64::INFINITY;
    let start = Instant::now();
    for _ in 0..rounds {
        let round = Instant::now();
        arm.fk_batch(&qs, &mut out)?;
        fastest = fastest.min(round.elapsed().as_secs_f64());
    }
    let seconds = start.elapsed().as_secs_f64();
    let configs = (count * rounds) as f64;
    println!(
        "{dof}-DOF batch FK ({}): {configs} configurations in {seconds:.3} s = {:.2} M/s \
         (wall clock); fastest round {:.2} M/s",
        SimdPath::selected().name(),
        configs / seconds / 1e6,
        count as f64 / fastest / 1e6
    );
    Ok(())
}
