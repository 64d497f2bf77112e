//! `kinedec learn`: learn a decomposed model of a (simulated) robot from end-effector poses and
//! save it as one JSON file.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use kinedec_core::{
    Blocks, DecompositionKind, LearnOptions, OutputProjection, PrefixMode, RefineOptions, learn,
    seeded_rng,
};
use kinedec_dh::{DhRobot, ObservationNoise};
use kinedec_driver::{ObservationRobot, Observations, PlanRecorder, plan_lines};
use kinedec_learners::{AnySpec, LearnerChoice, OptionNames, SpecOptions, block_specs};
use kinedec_robot::Robot;
use serde_json::json;

use crate::common::{MemoryArgs, check_finite, print_json, save_model, show};
use crate::free::{FreeArgs, FreeLearn, FreeLearner};
use crate::source::SourceArgs;

/// One-line help of `kinedec learn`.
pub const ABOUT: &str = "Learn a decomposed kinematics model from end-effector observations";

/// Full help of `kinedec learn`.
pub const LONG_ABOUT: &str = "Learns the forward kinematics of a robot, decomposed \
into sub-chains of adjacent joints (Algorithms 1 and 2 of Ulbrich et al., generalised to d \
blocks), observing only end-effector poses, and writes the model (blocks, references, \
sub-models) to --out as JSON.\n\n\
Robot: a DH file (--robot), a preset, the chain of a URDF file (--urdf FILE [--base LINK] \
[--tip LINK]), a live robot behind a driver (--driver \"COMMAND ARGS\" or tcp://HOST:PORT, \
docs/DRIVER.md; --record FILE keeps every observation, --resume FILE replays a killed run's \
record and moves only for the missing movements), or recorded observations (--observations \
FILE, in the --record format or CSV, any row order; give the same options as for `kinedec \
plan` and --ranges; the plan's movements are checked up front). Without a robot model \
(driver, observations) psom-trig treats every joint as revolute.\n\n\
Free observations (any joint configurations with measured poses or positions, e.g. a laser-tracker \
campaign; used when --observations comes without a planned --learner and without --ranges): a \
plain CSV (header q1..qn,x,y,z for positions only, or with qw,qx,qy,qz; metres, radians, joints \
over any range, several reflectors as x1,y1,z1,x2,...) or any table through --mapping FILE \
(separator, decimal comma, named columns, units, Euler conventions; examples/campaigns/). All \
blocks are fitted jointly (alternating least squares, then Levenberg–Marquardt) on the product \
of Fourier blocks (--order, default 1: exact for a rigid chain; default one block per joint). \
With --robot/--preset/--urdf beside the data the fit starts from that nominal robot's exact \
conversion; without one, from seeded random starts (--restarts) until two agree, or it says \
that none was found. The tracker's frame and the probe's offset are absorbed by the first and \
last blocks. --learner calib calibrates the nominal robot instead (Levenberg–Marquardt over \
every joint frame, the tip, the tracker frame and the probe offsets); --learner hybrid starts \
the Fourier model from that calibration with a ridge toward it. --holdout, --folds and \
--learning-curve report held-out errors; rows whose residual exceeds 5 × the median are \
listed by file line. Refused up front, naming the numbers: fewer samples than identifiable \
parameters, rows with the same joints that disagree (--duplicate-tolerance); a joint that \
never moves is reported and held constant.\n\n\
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
movement) lets least squares average that out too; --refine SWEEPS then re-fits every block \
from every movement made (joint least squares on the product, rotation residuals weighted by \
--refine-weight σ_pos/σ_rot), which uses each movement for all blocks. `kinedec eval` always \
measures against the true, noise-free robot.\n\n\
Prints JSON with the number of samples (robot movements, reference movements included).";

/// Examples of `kinedec learn`.
pub const AFTER_HELP: &str = "Examples:\n  \
kinedec learn --preset paper-arm-8 --learner psom --nodes 5 --blocks 4,4 --out model.json\n  \
kinedec learn --robot arm.json --learner psom-trig --chains 3 --out exact.json\n  \
kinedec learn --preset paper-gmm-arm-8 --learner gmm:40 --nodes 3 --out gmm.json\n  \
kinedec learn --preset paper-arm-8 --learner psom-trig --blocks 4,4 --noise 0.001,0.001 \
--samples 1296 --out noisy.json\n  \
kinedec learn --driver \"kinedec-sim-driver --preset ur5\" --ranges -1:1,-1:1,-1:1,-1:1,-1:1,-1:1 \
--learner psom-trig --record ur5.jsonl --out ur5.json\n  \
kinedec learn --observations ur5.jsonl --ranges -1:1,-1:1,-1:1,-1:1,-1:1,-1:1 --learner psom-trig \
--out ur5.json\n  \
kinedec learn --observations train.csv --out m.json\n  \
kinedec learn --observations measurements.csv --mapping examples/campaigns/ipa-ur10.json \
--positions-only --holdout 0.25 --learning-curve curve.svg --out ur10.json\n  \
kinedec learn --observations measurements.csv --mapping examples/campaigns/ipa-ur10.json \
--positions-only --preset ur10 --learner calib --out calib.json";

/// Arguments of `kinedec learn`.
#[derive(Debug, Args)]
pub struct LearnArgs {
    #[command(flatten)]
    source: SourceArgs,

    #[command(flatten)]
    memory: MemoryArgs,

    /// psom, psom-chebyshev, psom-trig, gmm or gmm:K (planned learning; default psom);
    /// fourier, calib or hybrid (free observations; default fourier).
    #[arg(long, value_parser = parse_learner)]
    learner: Option<LearnerArg>,

    /// Nodes per joint: one number for all joints, or one per joint (5,5,4,...).
    /// Default 5 (3 for psom-trig).
    #[arg(long, value_name = "Q[,Q...]", value_delimiter = ',')]
    nodes: Option<Vec<usize>>,

    /// Block sizes in joint order, e.g. 4,4.
    #[arg(
        long,
        value_name = "K1,K2,...",
        value_delimiter = ',',
        conflicts_with = "chains"
    )]
    blocks: Option<Vec<usize>>,

    /// Number of blocks by the paper's rule (default 2).
    #[arg(long, value_name = "D")]
    chains: Option<usize>,

    /// Reference configuration θ̃, one value per joint (default: middle of the limits).
    #[arg(
        long,
        value_name = "Q1,Q2,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_parser = parse_joint_value
    )]
    reference: Option<Vec<f64>>,

    /// Fixed prefix θ̂, one value per joint (default: the reference).
    #[arg(
        long,
        value_name = "Q1,Q2,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_parser = parse_joint_value
    )]
    prefix: Option<Vec<f64>>,

    /// Training ranges lo:hi per joint (needed for joints without limits).
    #[arg(
        long,
        value_name = "LO:HI,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_parser = parse_range
    )]
    ranges: Option<Vec<(f64, f64)>>,

    /// Projection of block outputs.
    #[arg(long, value_enum, default_value_t = Projection::GramSchmidt)]
    projection: Projection,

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
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = parse_samples)]
    samples: Option<usize>,

    /// Algorithm 2's fixed prefix: observe each reference movement K times and average the poses
    /// on SE(3) (default 1).
    #[arg(
        long,
        value_name = "K",
        conflicts_with = "per_sample_prefix",
        allow_hyphen_values = true,
        value_parser = parse_repeats
    )]
    reference_observations: Option<usize>,

    /// After the block-wise fit, refine all blocks jointly by least squares over every movement
    /// made, SWEEPS times (PSOM learners; docs/THEORY.md §11).
    #[arg(long, value_name = "SWEEPS", allow_hyphen_values = true, value_parser = parse_sweeps)]
    refine: Option<usize>,

    /// Weight of rotation-entry residuals against position residuals in --refine, in metres
    /// per radian (sigma_pos / sigma_rot weighs both by their precision; default 1).
    #[arg(long, value_name = "M_PER_RAD", requires = "refine", value_parser = parse_weight)]
    refine_weight: Option<f64>,

    /// Observation noise of the simulated robot: position sigma (m) and orientation sigma
    /// (rad per rotation-vector component), e.g. 0.001,0.001.
    #[arg(
        long,
        value_name = "POS_M,ROT_RAD",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    noise: Option<Vec<f64>>,

    /// Seed of the random generator (training inputs and, derived from it, the noise).
    #[arg(long, default_value_t = 0)]
    seed: u64,

    #[command(flatten)]
    free: FreeArgs,

    /// Where to write the model (plan: the plan, instead of stdout).
    #[arg(long, value_name = "FILE", required = true)]
    out: Option<PathBuf>,
}

/// A `--learner`: a planned learner, or one of free observations.
#[derive(Debug, Clone)]
enum LearnerArg {
    /// A learner of planned movements.
    Planned(LearnerChoice),
    /// A learner of free observations.
    Free(FreeLearner),
}

/// Parses `--learner` ([`LearnerChoice`]: a family name, and `:K` after `gmm`; or `fourier`,
/// `calib`, `hybrid`).
fn parse_learner(text: &str) -> Result<LearnerArg, String> {
    if let Some(free) = FreeLearner::parse(text) {
        return Ok(LearnerArg::Free(free));
    }
    text.parse()
        .map(LearnerArg::Planned)
        .map_err(|e: kinedec_learners::LearnerError| e.to_string())
}

impl LearnArgs {
    /// The planned learner (default psom); a free-observation learner is refused.
    fn planned_learner(&self) -> Result<LearnerChoice> {
        match &self.learner {
            None => Ok("psom".parse()?),
            Some(LearnerArg::Planned(c)) => Ok(*c),
            Some(LearnerArg::Free(f)) => bail!(
                "--learner {} learns from free observations: give them with --observations FILE \
                 (and no --ranges)",
                f.name()
            ),
        }
    }

    /// Whether `--observations` are free observations rather than a plan's records: no
    /// planned learner named and no `--ranges` (a plan is defined by its learner and ranges).
    fn free_observations(&self) -> bool {
        match &self.learner {
            Some(LearnerArg::Planned(_)) => false,
            Some(LearnerArg::Free(_)) => true,
            None => self.ranges.is_none(),
        }
    }
}

/// How learner messages name this command's options.
const OPTION_NAMES: OptionNames = OptionNames {
    nodes: "--nodes",
    samples: "--samples",
    gmm_samples: "--gmm-samples",
};

/// `--projection`, mapped onto [`OutputProjection`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Projection {
    /// Gram–Schmidt on the rotation columns (the paper's).
    GramSchmidt,
    /// The nearest rotation (polar decomposition).
    Polar,
    /// No projection of block outputs (raw affine composition).
    None,
}

impl From<Projection> for OutputProjection {
    fn from(p: Projection) -> Self {
        match p {
            Projection::GramSchmidt => OutputProjection::GramSchmidt,
            Projection::Polar => OutputProjection::Polar,
            Projection::None => OutputProjection::None,
        }
    }
}

/// Parses one `--ranges` entry `LO:HI`.
fn parse_range(text: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = text
        .split_once(':')
        .ok_or_else(|| format!("{text:?} is not LO:HI"))?;
    let number = |s: &str| {
        let x = s
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("{s:?} in {text:?} is not a number"))?;
        parse_joint_value(s).map_err(|e| format!("{text:?}: {e}"))?;
        Ok::<f64, String>(x)
    };
    Ok((number(lo)?, number(hi)?))
}

/// Parses one joint value (radians or metres): finite and within ±[`DhRobot::MAX_MAGNITUDE`],
/// like every number of a robot.
fn parse_joint_value(text: &str) -> Result<f64, String> {
    let x: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{:?} is not a number", text.trim()))?;
    if !x.is_finite() || x.abs() > DhRobot::MAX_MAGNITUDE {
        return Err(format!(
            "{x:e} is not a joint value (finite, within ±{:e} rad or m)",
            DhRobot::MAX_MAGNITUDE
        ));
    }
    Ok(x)
}

/// Parses `--refine SWEEPS` (1 to 1000).
fn parse_sweeps(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=1000).contains(&n) => Ok(n),
        _ => Err(format!(
            "{:?} is not a sweep count (a whole number from 1 to 1000)",
            text.trim()
        )),
    }
}

/// Parses `--reference-observations K` (1 to 10000).
fn parse_repeats(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=10_000).contains(&n) => Ok(n),
        _ => Err(format!(
            "{:?} is not an observation count (a whole number from 1 to 10000)",
            text.trim()
        )),
    }
}

/// Parses `--refine-weight M_PER_RAD` (finite, > 0).
fn parse_weight(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(w) if w.is_finite() && w > 0.0 && w <= 1e9 => Ok(w),
        _ => Err(format!(
            "{:?} is not a weight (a number of metres per radian, > 0 and <= 1e9)",
            text.trim()
        )),
    }
}

/// Parses `--samples N` (a positive integer).
fn parse_samples(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!(
            "{:?} is not a positive whole number of movements",
            text.trim()
        )),
    }
}

/// Checks `--noise POS_M,ROT_RAD`: two finite standard deviations `>= 0`.
fn noise_from(values: &[f64]) -> Result<ObservationNoise> {
    let &[position_sigma, orientation_sigma] = values else {
        bail!(
            "--noise: {} entries; give POS_M,ROT_RAD, e.g. 0.001,0.001",
            values.len()
        );
    };
    // Beyond these a pose is meaningless: positions farther than any robot reaches, rotation
    // vectors that wrap around more than half a turn.
    for (value, what, max, max_text) in [
        (
            position_sigma,
            "position sigma (m)",
            DhRobot::MAX_MAGNITUDE,
            "1e9 m",
        ),
        (
            orientation_sigma,
            "orientation sigma (rad)",
            std::f64::consts::PI,
            "π rad",
        ),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            bail!("--noise: {what} = {} must be finite and >= 0", show(value));
        }
        if value > max {
            bail!(
                "--noise: {what} = {} is larger than {max_text}",
                show(value)
            );
        }
    }
    Ok(ObservationNoise {
        position_sigma,
        orientation_sigma,
    })
}

/// What learning needs besides the robot: the split, the learners and the options.
struct Setup {
    blocks: Blocks,
    specs: Vec<AnySpec>,
    options: LearnOptions,
}

/// The learning set-up of `args` for a robot whose joints rotate where `rotary` is true.
fn setup(args: &LearnArgs, rotary: &[bool]) -> Result<Setup> {
    let n = rotary.len();
    let blocks = Blocks::requested(args.blocks.as_deref(), args.chains, n)?;
    let spec_options = SpecOptions {
        nodes: args.nodes.as_deref(),
        samples: args.samples,
        gmm_samples: args.gmm_samples,
    };
    let learner = args.planned_learner()?;
    let specs = block_specs(&learner, &spec_options, rotary, &blocks, &OPTION_NAMES)?;
    let mut options = LearnOptions::new(blocks.clone())
        .projection(args.projection.into())
        .max_memory(args.memory.budget());
    if let Some(r) = &args.reference {
        options = options.reference(r.clone());
    }
    if let Some(p) = &args.prefix {
        options = options.prefix(p.clone());
    }
    if let Some(r) = &args.ranges {
        options = options.ranges(r.clone());
    }
    if args.alternative {
        options = options.decomposition(DecompositionKind::Alternative);
    }
    if args.per_sample_prefix {
        options = options.prefix_mode(PrefixMode::PerSample);
    }
    if let Some(k) = args.reference_observations {
        options = options.reference_observations(k);
    }
    if let Some(sweeps) = args.refine {
        if !matches!(specs.first(), Some(AnySpec::Psom(_))) {
            bail!("--refine is for PSOM learners (a GMM is not linear in its weights)");
        }
        options = options.refine(RefineOptions::new(
            sweeps,
            args.refine_weight.unwrap_or(1.0),
        ));
    }
    Ok(Setup {
        blocks,
        specs,
        options,
    })
}

/// The joint limits `--ranges` gives for `dof` joints (unbounded without it: learning then
/// asks for `--ranges`).
fn ranges_or_unbounded(args: &LearnArgs, dof: usize) -> Result<Vec<(f64, f64)>> {
    match &args.ranges {
        Some(r) if r.len() != dof => bail!(
            "--ranges: {} entries for a robot with {dof} joints",
            r.len()
        ),
        Some(r) => Ok(r.clone()),
        None => Ok(vec![(f64::NEG_INFINITY, f64::INFINITY); dof]),
    }
}

/// The movements learning with `args` makes on a robot with `limits` and `rotary` joints,
/// in order: learning on a robot that only writes requests down.
fn plan_movements(
    args: &LearnArgs,
    limits: Vec<(f64, f64)>,
    rotary: &[bool],
) -> Result<Vec<Vec<f64>>> {
    let setup = setup(args, rotary)?;
    let mut planner = PlanRecorder::new(limits)?;
    learn(
        &mut planner,
        &setup.specs,
        &setup.options,
        &mut seeded_rng(args.seed),
    )?;
    Ok(planner.into_plan())
}

/// Runs `kinedec plan`: the movements `kinedec learn` with the same options would make,
/// one `{"id": k, "move": [...]}` line each, on stdout or in `--out`.
pub fn plan(args: LearnArgs) -> Result<()> {
    if args.noise.is_some() {
        bail!("--noise is for learning on a simulated robot; a plan has no observations");
    }
    if let Some(name) = args.free.first_given() {
        bail!("{name} is for learning from free observations; a plan has none");
    }
    let (limits, rotary) = match (args.source.model.load()?, args.source.dof) {
        (Some(model), _) => (model.limits(), model.rotary()),
        (None, Some(dof)) => {
            if dof == 0 {
                bail!("--dof must be at least 1");
            }
            (ranges_or_unbounded(&args, dof)?, vec![true; dof])
        }
        (None, None) => bail!(
            "give a robot with --robot FILE, --preset NAME or --urdf FILE, or its joint count \
             with --dof N --ranges LO:HI,..."
        ),
    };
    if args.source.driver.is_some() || args.source.observations.is_some() {
        bail!("plan needs --robot, --preset, --urdf or --dof, not a driver or observations");
    }
    let text = plan_lines(&plan_movements(&args, limits, &rotary)?);
    match &args.out {
        Some(path) => kinedec_core::write_atomic(path, text.as_bytes())
            .with_context(|| format!("cannot write the plan to {}", path.display())),
        None => {
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes())
                .and_then(|()| out.flush())
                .context("cannot write to stdout")
        }
    }
}

/// Runs `kinedec learn`.
pub fn run(args: LearnArgs) -> Result<()> {
    let Some(out) = args.out.clone() else {
        bail!("--out FILE is required: where to write the model");
    };
    let noise = args.noise.as_deref().map(noise_from).transpose()?;
    if let Some(path) = &args.source.observations
        && args.free_observations()
    {
        if noise.is_some() {
            bail!("--noise is for simulated robots; recorded observations carry their own");
        }
        let learner = match &args.learner {
            Some(LearnerArg::Free(f)) => *f,
            _ => FreeLearner::Fourier,
        };
        return crate::free::learn(
            &args.free,
            FreeLearn {
                path,
                learner,
                blocks: args.blocks.as_deref(),
                chains: args.chains,
                nominal: args.source.model.load()?,
                seed: args.seed,
                out: &out,
            },
        );
    }
    if let Some(name) = args.free.first_given() {
        bail!("{name} is for free observations (--observations FILE without a plan's --ranges)");
    }
    args.source.model_beside_observations()?;
    // The noise stream must not replay the training-input stream: derive its seed.
    let noise_seed = ObservationNoise::stream_seed(args.seed);
    let (model, blocks) = match &args.source.observations {
        Some(path) => {
            if noise.is_some() {
                bail!("--noise is for simulated robots; recorded observations carry their own");
            }
            let observations = Observations::load(path)?;
            let n = observations.dof();
            if let Some(dof) = args.source.dof
                && dof != n
            {
                bail!(
                    "--dof {dof}, but the observations in {} have {n} joints",
                    path.display()
                );
            }
            let rotary = vec![true; n];
            let limits = ranges_or_unbounded(&args, n)?;
            let plan = plan_movements(&args, limits.clone(), &rotary)?;
            observations.check_plan(&plan)?;
            let setup = setup(&args, &rotary)?;
            let mut robot = ObservationRobot::new(observations, Some(limits))?;
            let model = learn(
                &mut robot,
                &setup.specs,
                &setup.options,
                &mut seeded_rng(args.seed),
            )?;
            (model, setup.blocks)
        }
        None => {
            let mut opened = args.source.open(noise, noise_seed)?;
            let rotary = match &opened.model {
                Some(m) => m.rotary(),
                None => vec![true; opened.live.dof()],
            };
            let n = rotary.len();
            let setup = setup(&args, &rotary)?;
            if std::io::stderr().is_terminal() {
                // Only for people watching: a script sees one line, the result or the error.
                eprintln!(
                    "kinedec: learning {} ({} joints) with {} in blocks {:?}",
                    opened.name,
                    n,
                    args.planned_learner()?,
                    setup.blocks.sizes()
                );
            }
            let model = learn(
                &mut opened.live,
                &setup.specs,
                &setup.options,
                &mut seeded_rng(args.seed),
            )?;
            opened.live.finish()?;
            (model, setup.blocks)
        }
    };
    let mut result = json!({
        "samples": model.samples(),
        "blocks": blocks.sizes(),
        "learner": args.planned_learner()?.to_string(),
        "reference": model.reference(),
        "fit": if args.samples.is_some() { "least-squares" } else { "one-per-node" },
        "out": out.display().to_string(),
    });
    if let Some(n) = args.samples {
        result["samples_per_block"] = json!(n);
    }
    if let Some(sweeps) = args.refine {
        result["refine"] = json!({
            "sweeps": sweeps,
            "rotation_weight_m_per_rad": args.refine_weight.unwrap_or(1.0),
        });
    }
    if let Some(n) = noise {
        result["noise"] = json!({
            "position_sigma_m": n.position_sigma,
            "orientation_sigma_rad": n.orientation_sigma,
        });
    }
    check_finite(&result)?;
    save_model(&model, &out)?;
    print_json(&result)
}
