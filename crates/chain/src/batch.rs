//! The batch driver shared by the structure-of-arrays FK kernels of `kinedec-chain` and
//! `kinedec-dh`: groups of [`LANES`] configurations through the lane kernel, the rest one by
//! one, and large batches split across rayon's threads in fixed-size tasks so every pose is the
//! same whatever the thread count.

use kinedec_lie::Se3;
use rayon::prelude::*;

/// Configurations a lane kernel evaluates together.
pub const LANES: usize = 8;
/// Batches with at least this many configurations are split across rayon's threads.
const PARALLEL_MIN_CONFIGS: usize = 4096;
/// Configurations per rayon task.
const CONFIGS_PER_TASK: usize = 1024;

/// Writes the pose of configuration `k` (row `k` of the row-major `qs`, `dof` joints each) to
/// `out[k]`: `lanes` gets [`LANES`] configurations and their [`LANES`] output slots at a time,
/// `single` the configurations left over. The caller has checked that
/// `qs.len() == out.len() * dof` and that every entry is finite.
pub fn fk_batch_with<L, S>(qs: &[f64], out: &mut [Se3], dof: usize, lanes: L, single: S)
where
    L: Fn(&[f64], &mut [Se3]) + Sync,
    S: Fn(&[f64]) -> Se3 + Sync,
{
    let serial = |qs: &[f64], out: &mut [Se3]| {
        let mut q_blocks = qs.chunks_exact(LANES * dof);
        let mut out_blocks = out.chunks_exact_mut(LANES);
        for (q, poses) in (&mut q_blocks).zip(&mut out_blocks) {
            lanes(q, poses);
        }
        let rest = q_blocks.remainder().chunks_exact(dof);
        for (q, pose) in rest.zip(out_blocks.into_remainder()) {
            *pose = single(q);
        }
    };
    if out.len() >= PARALLEL_MIN_CONFIGS {
        qs.par_chunks(CONFIGS_PER_TASK * dof)
            .zip(out.par_chunks_mut(CONFIGS_PER_TASK))
            .for_each(|(qs, out)| serial(qs, out));
    } else {
        serial(qs, out);
    }
}
