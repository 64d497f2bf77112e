//! kinedec's side of `bench/peers/side_by_side.py`: a small command server that loads the data
//! the script wrote and times one run of kinedec's own API per command, so the script can
//! interleave kinedec and each peer (kinedec, peer, kinedec, …) on identical inputs.
//!
//! `cargo run --release -p kinedec-benches --bin peers` reads one command per line on stdin,
//! a JSON array of strings (`["load", "q", "/tmp/data/q.f64"]`, so paths may hold spaces),
//! and answers each with one JSON line on stdout (`{"error": "..."}` for a bad command; the
//! server keeps going). Arrays are raw little-endian `f64` files; every `seconds` is the wall
//! time of one call of the public API, without loading or writing.
//!
//! | command | does |
//! |---|---|
//! | `load NAME FILE` | reads FILE into the array NAME |
//! | `preset ID NAME` | robot ID is the DH preset NAME; answers its DH JSON |
//! | `urdf ID FILE BASE TIP` | robot ID is the URDF chain BASE → TIP |
//! | `fk_single ID Q COUNT` | `fk` called on the first COUNT configurations of Q, one by one |
//! | `fk_batch ID Q [REPEATS]` | `fk_batch` of all of Q into a kept buffer, REPEATS (default 1) times back to back (one timed run) |
//! | `fk_write ID Q FILE` | writes `fk_batch`'s poses (4 × 4 row-major each) to FILE |
//! | `psom ID DIMS NODES LO HI OUTPUTS W` | map ID: equidistant grid, node-major weights W |
//! | `psom_eval ID P` / `psom_jacobian ID P` | `eval_batch_with` / `jacobian_batch_with` at P |
//! | `psom_write ID P VALUES JACOBIANS` | writes both outputs at P |
//! | `gemm N` | faer's square `N³` product on all threads (the machine's GEMM rate) |
//! | `fma_peak ITERS` | every rayon thread at once runs ITERS rounds of 12 independent vector FMAs in registers (the machine's FMA peak); seconds, `gfma_s`, `lanes` |
//! | `gmm_init D K SEED DATA PREFIX` | k-means++ start of `GmmParams` (full), to PREFIX.{weights,means,covariances} |
//! | `em D ITERS DATA PREFIX` | EM (`tol = 0`) from the start at PREFIX; seconds and mean log-likelihood |
//! | `info` | rayon threads and the PSOM batch backend (`faer`, or `openblas` with the feature) |

use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::time::Instant;

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use kinedec_chain::SerialChain;
use kinedec_core::atomic::write_atomic;
use kinedec_dh::{DhRobot, presets};
use kinedec_gmm::{CovarianceType, Gmm, GmmParams};
use kinedec_lie::Se3;
use kinedec_psom::{Axis, BatchWorkspace, Grid, Psom};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::{Value, json};

type Failure = Box<dyn std::error::Error>;

/// Independent FMA chains of the peak loop: at least latency × units (4 × 2 on the x86 cores
/// measured), and with the two constants within AVX2's 16 vector registers.
const FMA_CHAINS: usize = 12;

/// The machine's fused multiply-add ceiling on one thread: [`FMA_CHAINS`] chains of
/// `acc = acc·b + c` in registers, at the widest instruction set pulp dispatches to. Answers
/// the lanes per vector and a checksum that keeps the loop from being optimised away.
struct FmaPeak {
    iters: usize,
}

impl pulp::WithSimd for FmaPeak {
    type Output = (usize, f64);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> (usize, f64) {
        let (b, c) = (simd.splat_f64s(0.999_999), simd.splat_f64s(1e-9));
        let mut acc = [simd.splat_f64s(1.0); FMA_CHAINS];
        for _ in 0..self.iters {
            for a in &mut acc {
                *a = simd.mul_add_f64s(*a, b, c);
            }
        }
        let sum = acc.iter().map(|&a| simd.reduce_sum_f64s(a)).sum();
        (S::F64_LANES, sum)
    }
}

/// A robot of either kinematics crate, each driven through its own public API.
enum Arm {
    Dh(DhRobot),
    Chain(SerialChain),
}

impl Arm {
    fn dof(&self) -> usize {
        match self {
            Arm::Dh(r) => r.dof(),
            Arm::Chain(c) => c.dof(),
        }
    }

    fn fk(&self, q: &[f64]) -> Result<Se3, Failure> {
        Ok(match self {
            Arm::Dh(r) => r.fk(q)?,
            Arm::Chain(c) => c.fk(q)?,
        })
    }

    fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), Failure> {
        match self {
            Arm::Dh(r) => r.fk_batch(qs, out)?,
            Arm::Chain(c) => c.fk_batch(qs, out)?,
        }
        Ok(())
    }
}

/// Loaded arrays, robots, maps and the kept output buffers.
#[derive(Default)]
struct Server {
    arrays: HashMap<String, Vec<f64>>,
    arms: HashMap<String, Arm>,
    maps: HashMap<String, Psom>,
    poses: Vec<Se3>,
    values: Vec<f64>,
    jacobians: Vec<f64>,
    workspace: BatchWorkspace,
    jacobian_workspace: BatchWorkspace,
}

fn read_f64(path: &str) -> Result<Vec<f64>, Failure> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    if !bytes.len().is_multiple_of(8) {
        return Err(format!("{path}: {} bytes is not a whole number of f64", bytes.len()).into());
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
        .collect())
}

fn write_f64(path: &str, data: impl IntoIterator<Item = f64>) -> Result<(), Failure> {
    let bytes: Vec<u8> = data.into_iter().flat_map(f64::to_le_bytes).collect();
    write_atomic(path, &bytes).map_err(|e| format!("{path}: {e}"))?;
    Ok(())
}

fn parse<T: std::str::FromStr>(word: &str, what: &str) -> Result<T, Failure>
where
    T::Err: std::fmt::Display,
{
    word.parse()
        .map_err(|e| format!("{what} {word:?}: {e}").into())
}

fn seconds(start: Instant) -> Value {
    json!({ "seconds": start.elapsed().as_secs_f64() })
}

impl Server {
    fn array(&self, name: &str) -> Result<&[f64], Failure> {
        self.arrays
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| format!("no array {name:?} loaded").into())
    }

    fn arm(&self, id: &str) -> Result<&Arm, Failure> {
        self.arms
            .get(id)
            .ok_or_else(|| format!("no robot {id:?}").into())
    }

    fn map(&self, id: &str) -> Result<&Psom, Failure> {
        self.maps
            .get(id)
            .ok_or_else(|| format!("no map {id:?}").into())
    }

    /// Configurations `name` for robot `id`, and their count.
    fn configurations(&self, id: &str, name: &str) -> Result<(&Arm, &[f64], usize), Failure> {
        let (arm, qs) = (self.arm(id)?, self.array(name)?);
        if !qs.len().is_multiple_of(arm.dof()) {
            return Err(format!("{name}: {} values for {} joints", qs.len(), arm.dof()).into());
        }
        Ok((arm, qs, qs.len() / arm.dof()))
    }

    /// Map `id`, points `name` (checked to be whole points) and their count.
    fn points(&self, id: &str, name: &str) -> Result<(&Psom, &[f64], usize), Failure> {
        let (map, pts) = (self.map(id)?, self.array(name)?);
        if !pts.len().is_multiple_of(map.dims()) {
            return Err(format!("{name}: {} values for {} dims", pts.len(), map.dims()).into());
        }
        Ok((map, pts, pts.len() / map.dims()))
    }

    fn fk_batch(&mut self, id: &str, name: &str, repeats: usize) -> Result<Value, Failure> {
        let mut out = std::mem::take(&mut self.poses);
        let (arm, qs, count) = self.configurations(id, name)?;
        out.resize(count, Se3::identity());
        let start = Instant::now();
        for _ in 0..repeats {
            arm.fk_batch(qs, &mut out)?;
        }
        let answer = seconds(start);
        self.poses = out;
        Ok(answer)
    }

    fn psom_eval(&mut self, id: &str, name: &str, jacobian: bool) -> Result<Value, Failure> {
        let (mut values, mut jacobians) = (
            std::mem::take(&mut self.values),
            std::mem::take(&mut self.jacobians),
        );
        let (mut ws, mut jws) = (
            std::mem::take(&mut self.workspace),
            std::mem::take(&mut self.jacobian_workspace),
        );
        let (map, pts, count) = self.points(id, name)?;
        values.resize(count * map.outputs(), 0.0);
        let start = Instant::now();
        let run = if jacobian {
            jacobians.resize(count * map.outputs() * map.dims(), 0.0);
            map.jacobian_batch_with(&mut jws, pts, &mut values, &mut jacobians)
        } else {
            map.eval_batch_with(&mut ws, pts, &mut values)
        };
        let answer = seconds(start);
        (self.values, self.jacobians) = (values, jacobians);
        (self.workspace, self.jacobian_workspace) = (ws, jws);
        run?;
        Ok(answer)
    }

    fn handle(&mut self, words: &[&str]) -> Result<Value, Failure> {
        match words {
            ["load", name, file] => {
                let data = read_f64(file)?;
                let len = data.len();
                self.arrays.insert(name.to_string(), data);
                Ok(json!({ "len": len }))
            }
            ["preset", id, name] => {
                let robot = presets::by_name(name)?;
                let dh: Value = serde_json::from_str(&robot.to_json_string())?;
                self.arms.insert(id.to_string(), Arm::Dh(robot));
                Ok(json!({ "robot": dh }))
            }
            ["urdf", id, file, base, tip] => {
                let chain = SerialChain::from_urdf_file(file, Some(base), Some(tip))?;
                let dof = chain.dof();
                self.arms.insert(id.to_string(), Arm::Chain(chain));
                Ok(json!({ "dof": dof }))
            }
            ["fk_single", id, name, count] => {
                let count: usize = parse(count, "count")?;
                let (arm, qs, available) = self.configurations(id, name)?;
                if count > available {
                    return Err(format!("{name} has {available} configurations").into());
                }
                let dof = arm.dof();
                let start = Instant::now();
                for q in qs[..count * dof].chunks_exact(dof) {
                    std::hint::black_box(arm.fk(std::hint::black_box(q))?);
                }
                Ok(seconds(start))
            }
            ["fk_batch", id, name] => self.fk_batch(id, name, 1),
            ["fk_batch", id, name, repeats] => self.fk_batch(id, name, parse(repeats, "repeats")?),
            ["fk_write", id, name, file] => {
                self.fk_batch(id, name, 1)?;
                write_f64(
                    file,
                    self.poses
                        .iter()
                        .flat_map(|p| p.to_rows().into_iter().flatten()),
                )?;
                Ok(json!({ "poses": self.poses.len() }))
            }
            ["psom", id, dims, nodes, lo, hi, outputs, weights] => {
                let axis =
                    Axis::equidistant(parse(lo, "lo")?, parse(hi, "hi")?, parse(nodes, "nodes")?);
                let grid = Grid::uniform(parse(dims, "dims")?, axis)?;
                let map = Psom::from_values(
                    grid,
                    parse(outputs, "outputs")?,
                    self.array(weights)?.to_vec(),
                )?;
                let split = (map.batch_split(), map.jacobian_batch_split());
                self.maps.insert(id.to_string(), map);
                Ok(json!({ "batch_split": split.0, "jacobian_batch_split": split.1 }))
            }
            ["psom_eval", id, name] => self.psom_eval(id, name, false),
            ["psom_jacobian", id, name] => self.psom_eval(id, name, true),
            ["psom_write", id, name, values, jacobians] => {
                self.psom_eval(id, name, true)?;
                write_f64(jacobians, self.jacobians.iter().copied())?;
                self.psom_eval(id, name, false)?;
                write_f64(values, self.values.iter().copied())?;
                Ok(json!({ "values": self.values.len() }))
            }
            ["fma_peak", iters] => {
                let iters: usize = parse(iters, "iters")?;
                let arch = pulp::Arch::new();
                let start = Instant::now();
                let runs = rayon::broadcast(|_| arch.dispatch(FmaPeak { iters }));
                let seconds = start.elapsed().as_secs_f64();
                let lanes = runs.first().map_or(1, |r| r.0);
                let checksum: f64 = std::hint::black_box(runs.iter().map(|r| r.1).sum());
                let fmas = (runs.len() * iters * FMA_CHAINS * lanes) as f64;
                Ok(json!({
                    "seconds": seconds,
                    "gfma_s": fmas / seconds / 1e9,
                    "lanes": lanes,
                    "threads": runs.len(),
                    "finite": checksum.is_finite(),
                }))
            }
            ["gemm", n] => {
                let n: usize = parse(n, "n")?;
                let a = Mat::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 * 0.1);
                let mut c = Mat::<f64>::zeros(n, n);
                let start = Instant::now();
                matmul(
                    c.as_mut(),
                    Accum::Replace,
                    a.as_ref(),
                    a.as_ref(),
                    1.0,
                    Par::rayon(0),
                );
                let answer = seconds(start);
                std::hint::black_box(&c);
                Ok(answer)
            }
            ["gmm_init", d, k, seed, data, prefix] => {
                let d: usize = parse(d, "d")?;
                let params = GmmParams::new(parse(k, "k")?).covariance(CovarianceType::Full);
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(parse(seed, "seed")?);
                let start = params.initialize(self.array(data)?, d, &mut rng)?;
                write_f64(
                    &format!("{prefix}.weights"),
                    start.weights().iter().copied(),
                )?;
                write_f64(&format!("{prefix}.means"), start.means().iter().copied())?;
                write_f64(
                    &format!("{prefix}.covariances"),
                    start.covariances().iter().copied(),
                )?;
                Ok(json!({ "mean_log_likelihood": start.score(self.array(data)?)? }))
            }
            ["em", d, iters, data, prefix] => {
                let d: usize = parse(d, "d")?;
                let start = Gmm::from_parts(
                    CovarianceType::Full,
                    d,
                    read_f64(&format!("{prefix}.weights"))?,
                    read_f64(&format!("{prefix}.means"))?,
                    read_f64(&format!("{prefix}.covariances"))?,
                )?;
                let params = GmmParams::new(start.n_components())
                    .covariance(CovarianceType::Full)
                    .tol(0.0)
                    .max_iter(parse(iters, "iterations")?);
                let data = self.array(data)?;
                let t = Instant::now();
                let (gmm, report) = params.fit_from(data, &start)?;
                let secs = t.elapsed().as_secs_f64();
                Ok(json!({
                    "seconds": secs,
                    "iterations": report.iterations,
                    "mean_log_likelihood": gmm.score(data)?,
                    "reseeded": report.reseeded,
                }))
            }
            ["info"] => Ok(json!({
                "threads": rayon::current_num_threads(),
                "psom_backend": BatchWorkspace::backend(),
            })),
            _ => Err(format!("unknown command {:?}", words.join(" ")).into()),
        }
    }
}

fn main() -> Result<(), Failure> {
    let mut server = Server::default();
    let stdout = std::io::stdout();
    for line in std::io::stdin().lock().lines() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = serde_json::from_str::<Vec<String>>(&line)
            .map_err(|e| format!("command {line:?} is not a JSON array of strings: {e}").into())
            .and_then(|words| {
                let words: Vec<&str> = words.iter().map(String::as_str).collect();
                server.handle(&words)
            })
            .unwrap_or_else(|e: Failure| json!({ "error": e.to_string() }));
        let mut out = stdout.lock();
        writeln!(out, "{answer}")?;
        out.flush()?;
    }
    Ok(())
}
