//! `cargo xtask fuzz`: builds the cargo-fuzz targets of `fuzz/` and runs each for a bounded
//! time on the corpus kept in the repository; fails when a target finds a crash.
//!
//! cargo-fuzz is installed when missing, at a pinned version ([`CARGO_FUZZ_VERSION`], with
//! `--locked`). It needs nightly `-Z` flags; on the stable toolchain they are enabled for the
//! cargo-fuzz child processes only, with `RUSTC_BOOTSTRAP=1`.
//!
//! Each target runs on two corpus directories: a scratch one under `fuzz/target/corpus/`
//! first, where libFuzzer writes the inputs it finds interesting, and `fuzz/corpus/<target>/`
//! (the repository's seeds, read only). So a run never grows the repository's corpus; copy an
//! input there by hand when it is worth keeping. A crash (panic, allocation beyond the RSS
//! limit, an input running longer than the per-input timeout) is written to
//! `fuzz/artifacts/<target>/` and fails the task; keep it as a regression test
//! (`fuzz/regressions/`, docs/ROBUSTNESS.md).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The cargo-fuzz release the task installs and expects.
pub const CARGO_FUZZ_VERSION: &str = "0.13.2";

/// Seconds one input may take before libFuzzer reports it as a hang.
const INPUT_TIMEOUT_S: u32 = 10;

/// Memory (MB) a target may use, and the largest single allocation: beyond it, a crash.
const RSS_LIMIT_MB: u32 = 2048;

/// Usage of `cargo xtask fuzz`.
pub const USAGE: &str = "\
usage: cargo xtask fuzz [--seconds N] [--sanitizer none|address] [TARGET...]

Builds the cargo-fuzz targets in fuzz/ (installing cargo-fuzz when missing) and runs each
TARGET (default: all) for N seconds (default 20) on fuzz/corpus/TARGET; exit status 1 when a
target finds a crash (written to fuzz/artifacts/TARGET/). The default sanitizer is none: our
crates have no unsafe code, and what the targets check is that no input panics.";

/// What one target's run measured, from libFuzzer's closing lines.
struct RunStats {
    target: String,
    ok: bool,
    execs: Option<u64>,
    cov: Option<u64>,
    features: Option<u64>,
    corpus: Option<u64>,
    seconds: Option<u64>,
}

/// Runs `cargo xtask fuzz` with `args` (after `fuzz`).
pub fn fuzz(args: &[String]) -> ExitCode {
    match run(args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("xtask fuzz: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(args: &[String]) -> Result<bool, String> {
    let mut seconds: u64 = 20;
    let mut sanitizer = "none".to_owned();
    let mut targets = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(true);
            }
            "--seconds" => {
                let v = it.next().ok_or("--seconds needs a value")?;
                seconds =
                    v.parse().ok().filter(|&s| s > 0).ok_or_else(|| {
                        format!("--seconds {v}: expected a positive whole number")
                    })?;
            }
            "--sanitizer" => {
                let v = it.next().ok_or("--sanitizer needs a value")?;
                if !["none", "address"].contains(&v.as_str()) {
                    return Err(format!("--sanitizer {v}: expected none or address"));
                }
                sanitizer.clone_from(v);
            }
            t if t.starts_with('-') => return Err(format!("unknown option {t}\n\n{USAGE}")),
            t => targets.push(t.to_owned()),
        }
    }
    let root = repo_root();
    let fuzz_dir = root.join("fuzz");
    ensure_cargo_fuzz()?;
    let known = list_targets(&fuzz_dir)?;
    if targets.is_empty() {
        targets.clone_from(&known);
    }
    if let Some(t) = targets.iter().find(|t| !known.contains(t)) {
        return Err(format!(
            "no fuzz target {t} (there are: {})",
            known.join(", ")
        ));
    }
    let started = std::time::Instant::now();
    let status = cargo_fuzz(&fuzz_dir)
        .args(["build", "--sanitizer", &sanitizer])
        .status()
        .map_err(|e| format!("cannot run cargo fuzz build: {e}"))?;
    if !status.success() {
        return Err("cargo fuzz build failed".to_owned());
    }
    println!("xtask fuzz: built in {} s", started.elapsed().as_secs());
    let mut all = Vec::new();
    for t in &targets {
        all.push(run_target(&fuzz_dir, t, &sanitizer, seconds)?);
    }
    println!(
        "\n{:<14} {:>7} {:>12} {:>8} {:>8} {:>8} {:>8}",
        "target", "result", "execs", "cov", "ft", "corpus", "seconds"
    );
    let show = |v: Option<u64>| v.map_or_else(|| "?".to_owned(), |v| v.to_string());
    for s in &all {
        println!(
            "{:<14} {:>7} {:>12} {:>8} {:>8} {:>8} {:>8}",
            s.target,
            if s.ok { "clean" } else { "CRASH" },
            show(s.execs),
            show(s.cov),
            show(s.features),
            show(s.corpus),
            show(s.seconds)
        );
    }
    let crashed: Vec<&str> = all
        .iter()
        .filter(|s| !s.ok)
        .map(|s| s.target.as_str())
        .collect();
    if crashed.is_empty() {
        Ok(true)
    } else {
        eprintln!(
            "xtask fuzz: crash found by {}; the inputs are in fuzz/artifacts/ (replay one with \
             `RUSTC_BOOTSTRAP=1 cargo fuzz run --fuzz-dir fuzz --sanitizer {sanitizer} TARGET FILE`)",
            crashed.join(", ")
        );
        Ok(false)
    }
}

/// The repository root: xtask lives in `<root>/xtask`.
fn repo_root() -> PathBuf {
    let xtask = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    xtask.parent().map_or(xtask.clone(), Path::to_path_buf)
}

/// `cargo fuzz …` in `fuzz_dir`'s project, with the nightly flags enabled for it alone.
fn cargo_fuzz(fuzz_dir: &Path) -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
    c.arg("fuzz")
        .current_dir(fuzz_dir)
        .env("RUSTC_BOOTSTRAP", "1");
    c
}

/// Installs cargo-fuzz [`CARGO_FUZZ_VERSION`] unless that version is already installed.
fn ensure_cargo_fuzz() -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let installed = Command::new(&cargo)
        .args(["fuzz", "--version"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned());
    let wanted = format!("cargo-fuzz {CARGO_FUZZ_VERSION}");
    if installed.as_deref() == Some(wanted.as_str()) {
        return Ok(());
    }
    println!(
        "xtask fuzz: installing cargo-fuzz {CARGO_FUZZ_VERSION} (found: {})",
        installed.as_deref().unwrap_or("none")
    );
    let status = Command::new(&cargo)
        .args([
            "install",
            "cargo-fuzz",
            "--version",
            CARGO_FUZZ_VERSION,
            "--locked",
        ])
        .status()
        .map_err(|e| format!("cannot run cargo install: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "cargo install cargo-fuzz {CARGO_FUZZ_VERSION} failed"
        ))
    }
}

/// The targets `cargo fuzz list` names.
fn list_targets(fuzz_dir: &Path) -> Result<Vec<String>, String> {
    let out = cargo_fuzz(fuzz_dir)
        .arg("list")
        .output()
        .map_err(|e| format!("cannot run cargo fuzz list: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "cargo fuzz list failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(str::to_owned)
        .collect())
}

/// Runs one target for `seconds` on its scratch and seed corpus; its output goes to the
/// terminal and to `fuzz/target/logs/<target>.log`.
fn run_target(
    fuzz_dir: &Path,
    target: &str,
    sanitizer: &str,
    seconds: u64,
) -> Result<RunStats, String> {
    let scratch = fuzz_dir.join("target").join("corpus").join(target);
    let seeds = fuzz_dir.join("corpus").join(target);
    let logs = fuzz_dir.join("target").join("logs");
    for d in [&scratch, &seeds, &logs] {
        std::fs::create_dir_all(d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
    }
    println!("\nxtask fuzz: {target} for {seconds} s");
    let out = cargo_fuzz(fuzz_dir)
        .args(["run", "--sanitizer", sanitizer, target])
        .arg(&scratch)
        .arg(&seeds)
        .args([
            "--".to_owned(),
            format!("-max_total_time={seconds}"),
            format!("-timeout={INPUT_TIMEOUT_S}"),
            format!("-rss_limit_mb={RSS_LIMIT_MB}"),
            "-print_final_stats=1".to_owned(),
        ])
        .output()
        .map_err(|e| format!("cannot run cargo fuzz run {target}: {e}"))?;
    let log = String::from_utf8_lossy(&out.stderr);
    let log_path = logs.join(format!("{target}.log"));
    std::fs::write(&log_path, log.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", log_path.display()))?;
    let mut stats = parse_stats(target, &log);
    stats.ok = out.status.success();
    if !stats.ok {
        // The crash report: libFuzzer's lines from the panic on.
        let tail: Vec<&str> = log.lines().rev().take(40).collect();
        for l in tail.iter().rev() {
            eprintln!("{l}");
        }
    }
    Ok(stats)
}

/// The numbers of libFuzzer's last status line (`#N DONE cov: C ft: F corp: K/…`) and final
/// stats (`stat::number_of_executed_units`, `Done N runs in S second(s)`).
fn parse_stats(target: &str, log: &str) -> RunStats {
    let after = |line: &str, key: &str| -> Option<u64> {
        let rest = &line[line.find(key)? + key.len()..];
        let word = rest.split_whitespace().next()?;
        word.split('/').next()?.parse().ok()
    };
    let mut s = RunStats {
        target: target.to_owned(),
        ok: false,
        execs: None,
        cov: None,
        features: None,
        corpus: None,
        seconds: None,
    };
    for line in log.lines() {
        if line.starts_with('#') && line.contains(" cov: ") {
            s.cov = after(line, " cov: ").or(s.cov);
            s.features = after(line, " ft: ").or(s.features);
            s.corpus = after(line, " corp: ").or(s.corpus);
        }
        if line.starts_with("stat::number_of_executed_units:") {
            s.execs = after(line, "stat::number_of_executed_units:");
        }
        if line.starts_with("Done ") && line.contains(" runs in ") {
            s.execs = s.execs.or_else(|| after(line, "Done "));
            s.seconds = after(line, " runs in ");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::parse_stats;

    #[test]
    fn stats_are_read_from_libfuzzers_closing_lines() {
        let log = "\
#2\tINITED cov: 100 ft: 120 corp: 5/2kb exec/s: 0 rss: 40Mb
#4096\tpulse  cov: 150 ft: 300 corp: 20/9kb lim: 4096 exec/s: 2048 rss: 50Mb
#51234\tDONE   cov: 173 ft: 402 corp: 31/12kb lim: 4096 exec/s: 2561 rss: 60Mb
Done 51234 runs in 20 second(s)
stat::number_of_executed_units: 51234
stat::average_exec_per_sec:     2561
";
        let s = parse_stats("urdf", log);
        assert_eq!(s.execs, Some(51234));
        assert_eq!(s.cov, Some(173));
        assert_eq!(s.features, Some(402));
        assert_eq!(s.corpus, Some(31));
        assert_eq!(s.seconds, Some(20));
    }

    #[test]
    fn a_log_without_stats_gives_none() {
        let s = parse_stats(
            "model",
            "INFO: Seed: 1\n==1== ERROR: libFuzzer: deadly signal\n",
        );
        assert_eq!((s.execs, s.cov, s.seconds), (None, None, None));
    }
}
