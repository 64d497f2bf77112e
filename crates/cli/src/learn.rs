//! `kinedec learn`: learn a decomposed model of a (simulated) robot from end-effector poses and
//! save it as one JSON file; shared helpers of the model subcommands (`eval`, `ik`, `adapt`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use kinedec_core::{
    Blocks, Decomposed, DecompositionKind, LearnOptions, OutputProjection, PrefixMode, learn,
    seeded_rng,
};
use kinedec_dh::{DhRobot, JointKind, ObservationNoise, SimulatedRobot};
use kinedec_learners::{AnyModel, AnySpec, GmmSpec, PsomSamples, PsomSpec};
use kinedec_psom::AxisKind;
use serde_json::json;

use crate::io::RobotArgs;

/// One-line help of `kinedec learn`.
pub const ABOUT: &str = "Learn a decomposed kinematics model from end-effector observations";

/// Full help of `kinedec learn`.
pub const LONG_ABOUT: &str = "Learns the forward kinematics of a simulated robot, decomposed \
into sub-chains of adjacent joints (Algorithms 1 and 2 of Ulbrich et al., generalised to d \
blocks), observing only end-effector poses, and writes the model (blocks, references, \
sub-models) to --out as JSON.\n\n\
Learners: psom (equidistant nodes, the paper's), psom-chebyshev (C-PSOM), psom-trig \
(trigonometric basis on revolute joints, 2 linear nodes on prismatic ones: exact with 3 nodes), \
gmm or gmm:K (Gaussian mixture regression with K components; grid data from --nodes, or \
--gmm-samples N random samples per block).\n\n\
Split: --blocks 4,4 (block sizes in joint order) or --chains d (the paper's rule: first \
block ceil(n/d) joints, recursively); default --chains 2; --chains 1 is the single model.\n\n\
Noise and least squares: --noise POS_M,ROT_RAD makes the simulated robot observe every pose \
with Gaussian noise (standard deviation per position coordinate in metres and per \
rotation-vector component in radians, seeded from --seed); --samples N fits each block's PSOM \
by least squares from N uniformly random movements instead of one movement per grid node, \
which averages the noise out (N must be at least the block's node count; about 4-16x is \
useful). With noise, Algorithm 2's single reference movement puts its noise into every later \
block; --per-sample-prefix (a random prefix per sample, target N1(ζ)⁻¹·T, no reference \
movement) lets least squares average that out too. `kinedec eval` always measures against \
the true, noise-free robot.\n\n\
Prints JSON with the number of samples (robot movements, reference movements included).";

/// Examples of `kinedec learn`.
pub const AFTER_HELP: &str = "Examples:\n  \
kinedec learn --preset paper-arm-8 --learner psom --nodes 5 --blocks 4,4 --out model.json\n  \
kinedec learn --robot arm.json --learner psom-trig --chains 3 --out exact.json\n  \
kinedec learn --preset paper-gmm-arm-8 --learner gmm:40 --nodes 3 --out gmm.json\n  \
kinedec learn --preset paper-arm-8 --learner psom-trig --blocks 4,4 --noise 0.001,0.001 \
--samples 1296 --out noisy.json";

/// Arguments of `kinedec learn`.
#[derive(Debug, Args)]
pub struct LearnArgs {
    #[command(flatten)]
    robot: RobotArgs,

    /// psom, psom-chebyshev, psom-trig, gmm or gmm:K.
    #[arg(long, default_value = "psom")]
    learner: String,

    /// Nodes per joint: one number for all joints, or one per joint (5,5,4,...).
    /// Default 5 (3 for psom-trig).
    #[arg(long, value_name = "Q[,Q...]")]
    nodes: Option<String>,

    /// Block sizes in joint order, e.g. 4,4.
    #[arg(long, value_name = "K1,K2,...", conflicts_with = "chains")]
    blocks: Option<String>,

    /// Number of blocks by the paper's rule (default 2).
    #[arg(long, value_name = "D")]
    chains: Option<usize>,

    /// Reference configuration θ̃, one value per joint (default: middle of the limits).
    #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
    reference: Option<String>,

    /// Fixed prefix θ̂, one value per joint (default: the reference).
    #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
    prefix: Option<String>,

    /// Training ranges lo:hi per joint (needed for joints without limits).
    #[arg(long, value_name = "LO:HI,...", allow_hyphen_values = true)]
    ranges: Option<String>,

    /// Projection of block outputs: gram-schmidt, polar or none.
    #[arg(long, default_value = "gram-schmidt")]
    projection: String,

    /// Learn later blocks with a random prefix per sample (target N1(ζ)⁻¹·T) instead of
    /// Algorithm 2's fixed prefix and reference movement.
    #[arg(long, conflicts_with = "prefix")]
    per_sample_prefix: bool,

    /// Use the alternative decomposition K = L2(ζ)·L1(µ).
    #[arg(long)]
    alternative: bool,

    /// GMM only: random samples per block instead of grid data.
    #[arg(long, value_name = "N")]
    gmm_samples: Option<usize>,

    /// PSOM only: fit each block by least squares from N random movements (N >= its nodes)
    /// instead of one movement per node.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    samples: Option<String>,

    /// Observation noise of the simulated robot: position sigma (m) and orientation sigma
    /// (rad per rotation-vector component), e.g. 0.001,0.001.
    #[arg(long, value_name = "POS_M,ROT_RAD", allow_hyphen_values = true)]
    noise: Option<String>,

    /// Seed of the random generator (training inputs and, derived from it, the noise).
    #[arg(long, default_value_t = 0)]
    seed: u64,

    /// Where to write the model.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

/// Parses a comma-separated list; errors name the option and the entry.
pub fn parse_list<T: std::str::FromStr>(text: &str, option: &str) -> Result<Vec<T>> {
    text.split(',')
        .enumerate()
        .map(|(i, s)| {
            s.trim()
                .parse::<T>()
                .map_err(|_| anyhow!("{option}: entry {i} ({:?}) is not a valid number", s.trim()))
        })
        .collect()
}

fn parse_ranges(text: &str) -> Result<Vec<(f64, f64)>> {
    text.split(',')
        .enumerate()
        .map(|(i, s)| {
            let (a, b) = s
                .split_once(':')
                .ok_or_else(|| anyhow!("--ranges: entry {i} ({s:?}) is not LO:HI"))?;
            let lo: f64 = a
                .trim()
                .parse()
                .map_err(|_| anyhow!("--ranges: entry {i}: {a:?} is not a number"))?;
            let hi: f64 = b
                .trim()
                .parse()
                .map_err(|_| anyhow!("--ranges: entry {i}: {b:?} is not a number"))?;
            Ok((lo, hi))
        })
        .collect()
}

/// Parses `--projection`.
pub fn parse_projection(text: &str) -> Result<OutputProjection> {
    match text {
        "gram-schmidt" => Ok(OutputProjection::GramSchmidt),
        "polar" => Ok(OutputProjection::Polar),
        "none" => Ok(OutputProjection::None),
        other => bail!("--projection: unknown {other:?} (use gram-schmidt, polar or none)"),
    }
}

/// The per-block learner specs for `learner` (see the help) on `robot` split by `blocks`.
pub fn block_specs(
    learner: &str,
    nodes: Option<&str>,
    gmm_samples: Option<usize>,
    robot: &DhRobot,
    blocks: &Blocks,
) -> Result<Vec<AnySpec>> {
    let n = robot.dof();
    let default_nodes = if learner == "psom-trig" { 3 } else { 5 };
    let nodes: Vec<usize> = match nodes {
        Some(t) => parse_list(t, "--nodes")?,
        None => vec![default_nodes],
    };
    let nodes = match nodes.len() {
        1 => vec![nodes[0]; n],
        len if len == n => nodes,
        len => bail!("--nodes: {len} entries for a robot with {n} joints (give 1 or {n})"),
    };
    if let Some(j) = nodes.iter().position(|&q| q == 0) {
        bail!("--nodes: joint {j} has 0 nodes");
    }
    let revolute: Vec<bool> = robot
        .joints()
        .iter()
        .map(|j| matches!(j.kind, JointKind::Revolute { .. }))
        .collect();
    blocks
        .ranges()
        .into_iter()
        .map(|r| {
            let q = nodes[r.clone()].to_vec();
            Ok(match learner {
                "psom" => PsomSpec::per_joint(q, vec![AxisKind::Equidistant]).into(),
                "psom-chebyshev" => PsomSpec::per_joint(q, vec![AxisKind::Chebyshev]).into(),
                "psom-trig" => {
                    let (q, kinds): (Vec<usize>, Vec<AxisKind>) = q
                        .iter()
                        .zip(&revolute[r.clone()])
                        .map(|(&q, &rev)| {
                            if rev {
                                (q, AxisKind::Trigonometric)
                            } else {
                                (2, AxisKind::Equidistant)
                            }
                        })
                        .unzip();
                    if let Some(bad) = q
                        .iter()
                        .zip(&kinds)
                        .position(|(q, k)| *k == AxisKind::Trigonometric && q % 2 == 0)
                    {
                        bail!(
                            "--nodes: psom-trig needs an odd node count on revolute joints \
                             (joint {} has {})",
                            r.start + bad,
                            q[bad]
                        );
                    }
                    PsomSpec::per_joint(q, kinds).into()
                }
                g if g == "gmm" || g.starts_with("gmm:") => {
                    let count = match gmm_samples {
                        Some(c) => c,
                        None => q.iter().product(),
                    };
                    let k = match g.strip_prefix("gmm:") {
                        Some(k) => k.parse::<usize>().map_err(|_| {
                            anyhow!("--learner: {g:?}: the component count {k:?} is not a number")
                        })?,
                        None => (count / 10).max(1),
                    };
                    let mut spec = match gmm_samples {
                        Some(c) => GmmSpec::random(k, c),
                        None => GmmSpec::grid(k, 1),
                    };
                    if gmm_samples.is_none() {
                        spec.inputs = kinedec_learners::GmmInputs::Grid(q);
                    }
                    spec.into()
                }
                other => bail!(
                    "--learner: unknown {other:?} (use psom, psom-chebyshev, psom-trig, gmm or gmm:K)"
                ),
            })
        })
        .collect()
}

/// Parses `--noise POS_M,ROT_RAD`: two finite standard deviations `>= 0`.
pub fn parse_noise(text: &str) -> Result<ObservationNoise> {
    let v: Vec<f64> = parse_list(text, "--noise")?;
    if v.len() != 2 {
        bail!(
            "--noise: {} entries ({text:?}); give POS_M,ROT_RAD, e.g. 0.001,0.001",
            v.len()
        );
    }
    for (value, what) in [
        (v[0], "position sigma (m)"),
        (v[1], "orientation sigma (rad)"),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            bail!("--noise: {what} = {value} must be finite and >= 0");
        }
    }
    Ok(ObservationNoise {
        position_sigma: v[0],
        orientation_sigma: v[1],
    })
}

/// Parses `--samples N` (a positive integer).
pub fn parse_samples(text: &str) -> Result<usize> {
    match text.trim().parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => bail!(
            "--samples: {:?} is not a positive whole number of movements",
            text.trim()
        ),
    }
}

/// Switches every PSOM spec to least squares from `samples` random movements per block;
/// errors for non-PSOM learners or a block with more nodes than `samples`.
pub fn least_squares_specs(specs: Vec<AnySpec>, samples: usize) -> Result<Vec<AnySpec>> {
    specs
        .into_iter()
        .enumerate()
        .map(|(j, spec)| match spec {
            AnySpec::Psom(p) => {
                let nodes: usize = p.nodes.iter().product();
                if nodes > samples {
                    bail!(
                        "--samples {samples}: block {j} has {nodes} nodes; least squares needs \
                         at least one movement per node"
                    );
                }
                Ok(AnySpec::Psom(p.least_squares(PsomSamples::Random(samples))))
            }
            _ => bail!("--samples is for PSOM learners; use --gmm-samples with gmm"),
        })
        .collect()
}

/// The split from `--blocks` / `--chains` (default 2 chains).
pub fn parse_blocks(blocks: Option<&str>, chains: Option<usize>, n: usize) -> Result<Blocks> {
    let b = match (blocks, chains) {
        (Some(t), _) => Blocks::from_sizes(&parse_list::<usize>(t, "--blocks")?)?,
        (None, Some(d)) => Blocks::paper_rule(n, d)?,
        (None, None) => Blocks::paper_rule(n, 2.min(n))?,
    };
    b.check_dof(n)?;
    Ok(b)
}

/// Loads and validates a model file.
pub fn load_model(path: &Path) -> Result<Decomposed<AnyModel>> {
    Ok(Decomposed::<AnyModel>::load(path)?)
}

/// Checks that a model and a robot have the same number of joints.
pub fn check_model_robot(model: &Decomposed<AnyModel>, robot: &DhRobot) -> Result<()> {
    if model.dof() != robot.dof() {
        bail!(
            "the model has {} joints but the robot {:?} has {}",
            model.dof(),
            robot.name(),
            robot.dof()
        );
    }
    Ok(())
}

/// Prints a JSON value on stdout.
pub fn print_json(v: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(v).context("cannot serialise the result")?;
    println!("{text}");
    Ok(())
}

/// Runs `kinedec learn`.
pub fn run(args: LearnArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let n = robot.dof();
    let blocks = parse_blocks(args.blocks.as_deref(), args.chains, n)?;
    let specs = block_specs(
        &args.learner,
        args.nodes.as_deref(),
        args.gmm_samples,
        &robot,
        &blocks,
    )?;
    let mut options =
        LearnOptions::new(blocks.clone()).projection(parse_projection(&args.projection)?);
    if let Some(r) = &args.reference {
        options = options.reference(parse_list(r, "--reference")?);
    }
    if let Some(p) = &args.prefix {
        options = options.prefix(parse_list(p, "--prefix")?);
    }
    if let Some(r) = &args.ranges {
        options = options.ranges(parse_ranges(r)?);
    }
    if args.alternative {
        options = options.decomposition(DecompositionKind::Alternative);
    }
    if args.per_sample_prefix {
        options = options.prefix_mode(PrefixMode::PerSample);
    }
    let samples = args.samples.as_deref().map(parse_samples).transpose()?;
    let specs = match samples {
        Some(n) => least_squares_specs(specs, n)?,
        None => specs,
    };
    let noise = args.noise.as_deref().map(parse_noise).transpose()?;
    // The noise stream must not replay the training-input stream: derive its seed.
    let noise_seed = args.seed ^ 0x9e37_79b9_7f4a_7c15;
    let mut sim = match noise {
        Some(noise) => SimulatedRobot::with_noise(robot.clone(), noise, noise_seed)?,
        None => SimulatedRobot::new(robot.clone()),
    };
    let mut rng = seeded_rng(args.seed);
    eprintln!(
        "kinedec: learning {} ({} joints) with {} in blocks {:?}",
        robot.name(),
        n,
        args.learner,
        blocks.sizes()
    );
    let model = learn(&mut sim, &specs, &options, &mut rng)?;
    model
        .save(&args.out)
        .with_context(|| format!("cannot write the model to {}", args.out.display()))?;
    print_json(&json!({
        "samples": model.samples(),
        "blocks": blocks.sizes(),
        "learner": args.learner,
        "reference": model.reference(),
        "fit": if samples.is_some() { "least-squares" } else { "one-per-node" },
        "samples_per_block": samples,
        "noise": noise.map(|n| json!({
            "position_sigma_m": n.position_sigma,
            "orientation_sigma_rad": n.orientation_sigma,
        })),
        "out": args.out.display().to_string(),
    }))
}
