//! EM timing on the paper's GMM arm, from a start that another implementation can share.
//!
//! ```text
//! cargo run --release -p kinedec-gmm --example em_bench -- [options]
//!   --n N            samples of the paper arm (default 4096; 20 dimensions each)
//!   --k K            components (default 64)
//!   --iter I         EM iterations, run exactly (tol = 0; default 100)
//!   --cov full|diagonal   covariance shape (default full)
//!   --reg R          reg_covar (default 1e-6)
//!   --data-seed S    seed of the samples (default 2024)
//!   --init-seed S    seed of the k-means++ initialisation (default 1)
//!   --repeat R       timed EM runs (default 1)
//!   --write DIR      also write DIR/data.json (n × 20 rows) and DIR/start.json (the start)
//! ```
//!
//! stdout is one JSON object: `seconds` (one per run), `final_mean_log_likelihood`,
//! `iterations`, `history` (mean log-likelihood after the start and after every iteration),
//! `threads`, and the problem's shape. `DIR/start.json` holds `weights` (K), `means` (K × d),
//! `covariances` and `precisions` (K × d × d, the precisions symmetrised inverses, what
//! scikit-learn's `precisions_init` takes), `reg_covar`, `max_iter`, `covariance_type` and
//! `initial_mean_log_likelihood`; `examples/sklearn_compare.py` runs scikit-learn from it.
//! Errors (bad option, failed fit, unwritable file) print one line on stderr and exit 2.

use std::path::Path;
use std::time::Instant;

use kinedec_gmm::{CovarianceType, Gmm, GmmParams};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[path = "paper_arm_data/mod.rs"]
mod common;

/// The options of one run.
struct Options {
    n: usize,
    k: usize,
    iter: usize,
    cov: CovarianceType,
    reg: f64,
    data_seed: u64,
    init_seed: u64,
    repeat: usize,
    write: Option<String>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        n: 4096,
        k: 64,
        iter: 100,
        cov: CovarianceType::Full,
        reg: 1e-6,
        data_seed: 2024,
        init_seed: 1,
        repeat: 1,
        write: None,
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = it
            .next()
            .ok_or_else(|| format!("option {flag} needs a value"))?;
        let bad = |e: &dyn std::fmt::Display| format!("option {flag} {value}: {e}");
        match flag.as_str() {
            "--n" => o.n = value.parse().map_err(|e| bad(&e))?,
            "--k" => o.k = value.parse().map_err(|e| bad(&e))?,
            "--iter" => o.iter = value.parse().map_err(|e| bad(&e))?,
            "--reg" => o.reg = value.parse().map_err(|e| bad(&e))?,
            "--data-seed" => o.data_seed = value.parse().map_err(|e| bad(&e))?,
            "--init-seed" => o.init_seed = value.parse().map_err(|e| bad(&e))?,
            "--repeat" => o.repeat = value.parse().map_err(|e| bad(&e))?,
            "--write" => o.write = Some(value.clone()),
            "--cov" => {
                o.cov = match value.as_str() {
                    "full" => CovarianceType::Full,
                    "diagonal" => CovarianceType::Diagonal,
                    _ => return Err(bad(&"expected full or diagonal")),
                }
            }
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    if o.repeat == 0 {
        return Err("option --repeat 0: need at least one run".into());
    }
    Ok(o)
}

/// Writes `text` to `path` through a temporary file in the same directory, so a reader never
/// sees a partial file.
fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).map_err(|e| format!("writing {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("renaming to {}: {e}", path.display()))
}

/// The start as scikit-learn's `GaussianMixture` takes it.
fn start_json(init: &Gmm, data: &[f64], o: &Options) -> Result<serde_json::Value, String> {
    let d = init.dim();
    let rows =
        |v: &[f64], w: usize| -> Vec<Vec<f64>> { v.chunks_exact(w).map(<[f64]>::to_vec).collect() };
    let mut covariances = Vec::with_capacity(init.n_components());
    let mut precisions = Vec::with_capacity(init.n_components());
    for k in 0..init.n_components() {
        let c = init
            .covariance(k)
            .ok_or_else(|| format!("no component {k}"))?;
        let p = nalgebra::DMatrix::from_row_slice(d, d, c)
            .try_inverse()
            .ok_or_else(|| format!("covariance of component {k} is not invertible"))?;
        let p = (&p + p.transpose()) * 0.5;
        covariances.push(rows(c, d));
        precisions.push(
            (0..d)
                .map(|i| (0..d).map(|j| p[(i, j)]).collect())
                .collect::<Vec<Vec<f64>>>(),
        );
    }
    Ok(serde_json::json!({
        "weights": init.weights(),
        "means": rows(init.means(), d),
        "covariances": covariances,
        "precisions": precisions,
        "covariance_type": match o.cov { CovarianceType::Diagonal => "diagonal", _ => "full" },
        "reg_covar": o.reg,
        "max_iter": o.iter,
        "initial_mean_log_likelihood": init.score(data).map_err(|e| e.to_string())?,
    }))
}

fn run(o: &Options) -> Result<serde_json::Value, String> {
    let d = common::DIM;
    let data = common::random_samples(o.n, &mut Xoshiro256PlusPlus::seed_from_u64(o.data_seed));
    let params = GmmParams::new(o.k)
        .covariance(o.cov)
        .reg_covar(o.reg)
        .tol(0.0)
        .max_iter(o.iter);
    let init = params
        .initialize(
            &data,
            d,
            &mut Xoshiro256PlusPlus::seed_from_u64(o.init_seed),
        )
        .map_err(|e| format!("initialisation: {e}"))?;
    if let Some(dir) = &o.write {
        let dir = Path::new(dir);
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
        let rows: Vec<&[f64]> = data.chunks_exact(d).collect();
        let text = serde_json::to_string(&rows).map_err(|e| e.to_string())?;
        write_atomic(&dir.join("data.json"), &text)?;
        let start = start_json(&init, &data, o)?;
        write_atomic(&dir.join("start.json"), &start.to_string())?;
    }
    let mut seconds = Vec::with_capacity(o.repeat);
    let mut last = None;
    for _ in 0..o.repeat {
        let t = Instant::now();
        let fit = params
            .fit_from(&data, &init)
            .map_err(|e| format!("EM: {e}"))?;
        seconds.push(t.elapsed().as_secs_f64());
        last = Some(fit);
    }
    let (gmm, report) = last.ok_or("no run")?;
    Ok(serde_json::json!({
        "implementation": "kinedec",
        "n": o.n,
        "d": d,
        "k": o.k,
        "covariance_type": match o.cov { CovarianceType::Diagonal => "diagonal", _ => "full" },
        "threads": rayon::current_num_threads(),
        "seconds": seconds,
        "iterations": report.iterations,
        "final_mean_log_likelihood": gmm.score(&data).map_err(|e| e.to_string())?,
        "lower_bound": report.lower_bound,
        "reseeded": report.reseeded,
        "history": report.history,
    }))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match parse(&args).and_then(|o| run(&o)) {
        Ok(v) => println!("{v}"),
        Err(e) => {
            eprintln!("em_bench: {e}");
            std::process::exit(2);
        }
    }
}
