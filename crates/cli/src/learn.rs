//! `kinedec learn`: learn a decomposed model of a (simulated) robot from end-effector poses and
//! save it as one JSON file.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{ArgGroup, Args, ValueEnum};
use kinedec_chain::SerialChain;
use kinedec_core::{OutputProjection, learn, seeded_rng};
use kinedec_dh::{DhRobot, ObservationNoise};
use kinedec_driver::{ObservationRobot, PlanRecorder, plan_lines};
use kinedec_learners::{LearnRequest, LearningRun, RobotFacts, Spelling};
use kinedec_robot::Robot;
use serde_json::json;

use crate::common::{
    MemoryArgs, check_finite, load_observations, print_json, repeats_json, save_model,
};
use crate::free::{FreeArgs, FreeLearn};
use crate::io::read_input;
use crate::source::{Model, SourceArgs};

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
--gmm-samples N random samples per block), local-psom (the PSOM grid evaluated on a window of \
--window M nodes per axis, default 4), calib (parametric calibration of the nominal robot \
given by --robot, --preset or --urdf from --samples N random poses, default 20 per joint and \
one more: one block of all joints).\n\n\
Requests: every learning option below is a field of one request, written next to the model \
(--out m.json writes m.request.json; the same fields as Python's kinedec.learn keywords). \
--request FILE replays one: with the same robot options it gives the same model byte for \
byte; learning options cannot be given with it (--max-memory, if given, replaces the \
request's budget).\n\n\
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
kinedec learn --preset ur5 --learner calib --samples 200 --out calib.json\n  \
kinedec learn --preset paper-arm-8 --request model.request.json --out again.json\n  \
kinedec learn --observations train.csv --out m.json\n  \
kinedec learn --observations measurements.csv --mapping examples/campaigns/ipa-ur10.json \
--positions-only --holdout 0.25 --learning-curve curve.svg --out ur10.json\n  \
kinedec learn --observations measurements.csv --mapping examples/campaigns/ipa-ur10.json \
--positions-only --preset ur10 --learner calib --out calib.json";

/// Arguments of `kinedec learn`: the robot, `--out`, and the fields of a [`LearnRequest`]
/// (the argument group `learning`, each option named as its field with dashes), or
/// `--request FILE` instead of them.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("learning").multiple(true)))]
pub struct LearnArgs {
    #[command(flatten)]
    source: SourceArgs,

    #[command(flatten)]
    memory: MemoryArgs,

    /// A saved request (the NAME.request.json written beside a model) instead of the learning
    /// options.
    #[arg(long, value_name = "FILE", conflicts_with = "learning")]
    request: Option<PathBuf>,

    /// psom, psom-chebyshev, psom-trig, gmm or gmm:K, local-psom, calib, fourier (planned
    /// learning; default psom); fourier, calib or hybrid on free observations (default
    /// fourier).
    #[arg(long, group = "learning")]
    learner: Option<String>,

    /// Nodes per joint: one number for all joints, or one per joint (5,5,4,...).
    /// Default 5 (3 for psom-trig).
    #[arg(
        long,
        value_name = "Q[,Q...]",
        value_delimiter = ',',
        group = "learning"
    )]
    nodes: Option<Vec<usize>>,

    /// Block sizes in joint order, e.g. 4,4.
    #[arg(
        long,
        value_name = "K1,K2,...",
        value_delimiter = ',',
        conflicts_with = "chains",
        group = "learning"
    )]
    blocks: Option<Vec<usize>>,

    /// Number of blocks by the paper's rule (default 2).
    #[arg(long, value_name = "D", group = "learning")]
    chains: Option<usize>,

    /// Reference configuration θ̃, one value per joint (default: middle of the limits).
    #[arg(
        long,
        value_name = "Q1,Q2,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_parser = parse_joint_value,
        group = "learning"
    )]
    reference: Option<Vec<f64>>,

    /// Fixed prefix θ̂, one value per joint (default: the reference).
    #[arg(
        long,
        value_name = "Q1,Q2,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_parser = parse_joint_value,
        group = "learning"
    )]
    prefix: Option<Vec<f64>>,

    /// Training ranges lo:hi per joint (needed for joints without limits).
    #[arg(
        long,
        value_name = "LO:HI,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_parser = parse_range,
        group = "learning"
    )]
    ranges: Option<Vec<(f64, f64)>>,

    /// Projection of block outputs.
    #[arg(long, value_enum, default_value_t = Projection::GramSchmidt, group = "learning")]
    projection: Projection,

    /// Learn later blocks with a random prefix per sample (target N1(ζ)⁻¹·T) instead of
    /// Algorithm 2's fixed prefix and reference movement.
    #[arg(long, conflicts_with = "prefix", group = "learning")]
    per_sample_prefix: bool,

    /// Use the alternative decomposition K = L2(ζ)·L1(µ).
    #[arg(long, group = "learning")]
    alternative: bool,

    /// GMM only: random samples per block instead of grid data.
    #[arg(long, value_name = "N", group = "learning")]
    gmm_samples: Option<usize>,

    /// PSOM: fit each block by least squares from N random movements (N >= its nodes)
    /// instead of one movement per node; calib: the random poses to observe.
    #[arg(
        long,
        value_name = "N",
        allow_hyphen_values = true,
        value_parser = parse_samples,
        group = "learning"
    )]
    samples: Option<usize>,

    /// local-psom only: nodes per axis of the evaluation window (default 4; an even count
    /// keeps the map continuous).
    #[arg(long, value_name = "M", group = "learning")]
    window: Option<usize>,

    /// Algorithm 2's fixed prefix: observe each reference movement K times and average the poses
    /// on SE(3) (default 1).
    #[arg(
        long,
        value_name = "K",
        conflicts_with = "per_sample_prefix",
        allow_hyphen_values = true,
        value_parser = parse_repeats,
        group = "learning"
    )]
    reference_observations: Option<usize>,

    /// After the block-wise fit, refine all blocks jointly by least squares over every movement
    /// made, SWEEPS times (PSOM learners; docs/THEORY.md §11).
    #[arg(
        long,
        value_name = "SWEEPS",
        allow_hyphen_values = true,
        value_parser = parse_sweeps,
        group = "learning"
    )]
    refine: Option<usize>,

    /// Weight of rotation-entry residuals against position residuals in --refine, in metres
    /// per radian (sigma_pos / sigma_rot weighs both by their precision; default 1).
    #[arg(
        long,
        value_name = "M_PER_RAD",
        requires = "refine",
        value_parser = parse_weight,
        group = "learning"
    )]
    refine_weight: Option<f64>,

    /// Observation noise of the simulated robot: position sigma (m) and orientation sigma
    /// (rad per rotation-vector component), e.g. 0.001,0.001.
    #[arg(
        long,
        value_name = "POS_M,ROT_RAD",
        value_delimiter = ',',
        allow_hyphen_values = true,
        group = "learning"
    )]
    noise: Option<Vec<f64>>,

    /// Seed of the random generator (training inputs and, derived from it, the noise).
    #[arg(long, default_value_t = 0, group = "learning")]
    seed: u64,

    #[command(flatten)]
    free: FreeArgs,

    /// Where to write the model (plan: the plan, instead of stdout).
    #[arg(long, value_name = "FILE", required = true)]
    out: Option<PathBuf>,
}

/// The learner of free observations when none is named (a registered name).
const DEFAULT_FREE_LEARNER: &str = "fourier";

/// Whether `request` on `--observations` asks for a fit of free observations rather than the
/// learning of a plan's records: `hybrid`, or `fourier` or `calib` without `--ranges` (a plan
/// is defined by its learner and ranges; a request without a learner on observations without
/// ranges names `fourier`, [`LearnArgs::request`]).
fn is_free_fit(request: &LearnRequest) -> bool {
    match request.learner.as_str() {
        "hybrid" => true,
        "fourier" | "calib" => request.ranges.is_none(),
        _ => false,
    }
}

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

impl LearnArgs {
    /// The request these arguments make: the file of `--request`, or the learning options
    /// mapped field by field; `--max-memory`, when given, sets its budget.
    fn request(&self) -> Result<LearnRequest> {
        let mut request = match &self.request {
            Some(path) => {
                let (source, text) = read_input(Some(path))?;
                LearnRequest::from_json(&text).with_context(|| source.clone())?
            }
            None => {
                let noise = match self.noise.as_deref() {
                    None => None,
                    Some(&[position, orientation]) => Some((position, orientation)),
                    Some(values) => bail!(
                        "--noise: {} entries; give POS_M,ROT_RAD, e.g. 0.001,0.001",
                        values.len()
                    ),
                };
                let mut r = LearnRequest::default();
                r.learner = match &self.learner {
                    Some(name) => name.clone(),
                    // Free observations default to a free fit, all else to the paper's PSOM.
                    None if self.source.observations.is_some() && self.ranges.is_none() => {
                        DEFAULT_FREE_LEARNER.to_owned()
                    }
                    None => r.learner,
                };
                r.nodes = self.nodes.clone();
                r.blocks = self.blocks.clone();
                r.chains = self.chains;
                r.reference = self.reference.clone();
                r.prefix = self.prefix.clone();
                r.ranges = self.ranges.clone();
                r.projection = self.projection.into();
                r.per_sample_prefix = self.per_sample_prefix;
                r.alternative = self.alternative;
                r.gmm_samples = self.gmm_samples;
                r.samples = self.samples;
                r.window = self.window;
                r.reference_observations = self.reference_observations;
                r.refine = self.refine;
                r.refine_weight = self.refine_weight;
                r.noise = noise;
                r.seed = self.seed;
                let f = &self.free;
                r.positions_only = f.positions_only;
                r.order = f.order.map(usize::from);
                r.ridge = f.ridge;
                r.rotation_weight = f.rotation_weight;
                r.use_sigmas = f.use_sigmas;
                r.restarts = f.restarts.map(usize::from);
                r.duplicate_tolerance = f.duplicate_tolerance;
                r.holdout = f.holdout;
                r.folds = f.folds;
                r.curve_sizes = f.curve_sizes.clone();
                r
            }
        };
        if let Some(bytes) = self.memory.bytes() {
            request.max_memory = Some(bytes);
        }
        Ok(request)
    }
}

/// The nominal chain of a robot kinedec simulates (what `calib` corrects).
fn nominal_chain(model: &Model) -> Result<SerialChain> {
    Ok(match model {
        Model::Dh(r) => r.to_chain()?,
        Model::Chain(c) => c.clone(),
    })
}

/// `request` checked for a robot whose joints rotate where `rotary` is true, with its
/// nominal chain when kinedec knows one.
fn validate(
    request: &LearnRequest,
    rotary: &[bool],
    nominal: Option<&SerialChain>,
) -> Result<LearningRun> {
    let facts = RobotFacts {
        rotary,
        nominal: nominal.map(|c| c as &(dyn std::any::Any + Send + Sync)),
    };
    Ok(request.validate(&facts, Spelling::Cli)?)
}

/// The joint limits of the request's ranges for `dof` joints (unbounded without them:
/// learning then asks for `--ranges`).
fn ranges_or_unbounded(request: &LearnRequest, dof: usize) -> Result<Vec<(f64, f64)>> {
    match &request.ranges {
        Some(r) if r.len() != dof => bail!(
            "--ranges: {} entries for a robot with {dof} joints",
            r.len()
        ),
        Some(r) => Ok(r.clone()),
        None => Ok(vec![(f64::NEG_INFINITY, f64::INFINITY); dof]),
    }
}

/// The movements learning `run` makes on a robot with `limits`, in order: learning on a
/// robot that only writes requests down.
fn plan_movements(run: &LearningRun, limits: Vec<(f64, f64)>) -> Result<Vec<Vec<f64>>> {
    let mut planner = PlanRecorder::new(limits)?;
    learn(
        &mut planner,
        &run.specs,
        &run.options,
        &mut seeded_rng(run.seed),
    )?;
    Ok(planner.into_plan())
}

/// Runs `kinedec plan`: the movements `kinedec learn` with the same options would make,
/// one `{"id": k, "move": [...]}` line each, on stdout or in `--out`.
pub fn plan(args: LearnArgs) -> Result<()> {
    let request = args.request()?;
    if request.noise.is_some() {
        bail!("--noise is for learning on a simulated robot; a plan has no observations");
    }
    if let Some(name) = args.free.first_given() {
        bail!("{name} is for learning from free observations; a plan has none");
    }
    let model = args.source.model.load()?;
    let (limits, rotary) = match (&model, args.source.dof) {
        (Some(model), _) => (model.limits(), model.rotary()),
        (None, Some(dof)) => {
            if dof == 0 {
                bail!("--dof must be at least 1");
            }
            (ranges_or_unbounded(&request, dof)?, vec![true; dof])
        }
        (None, None) => bail!(
            "give a robot with --robot FILE, --preset NAME or --urdf FILE, or its joint count \
             with --dof N --ranges LO:HI,..."
        ),
    };
    if args.source.driver.is_some() || args.source.observations.is_some() {
        bail!("plan needs --robot, --preset, --urdf or --dof, not a driver or observations");
    }
    if let Some(out) = &args.out {
        args.source.check_files(&[("--out", out)], &[])?;
    }
    let nominal = model.as_ref().map(nominal_chain).transpose()?;
    let run = validate(&request, &rotary, nominal.as_ref())?;
    let text = plan_lines(&plan_movements(&run, limits)?);
    match &args.out {
        Some(path) => kinedec_core::atomic::write_atomic(path, text.as_bytes())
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
    // The request written beside the model is an output too, and a replayed --request an
    // input: neither may be the same file as another input or output.
    let request_out = LearnRequest::path_beside(&out);
    let replayed: Vec<(&str, &std::path::Path)> = args
        .request
        .iter()
        .map(|p| ("--request", p.as_path()))
        .collect();
    args.source.check_files(
        &[("--out", &out), ("the request beside --out", &request_out)],
        &replayed,
    )?;
    let request = args.request()?;
    if let Some(path) = &args.source.observations
        && is_free_fit(&request)
    {
        if request.noise.is_some() {
            bail!("--noise is for simulated robots; recorded observations carry their own");
        }
        return crate::free::learn(
            &args.free,
            &request,
            FreeLearn {
                path,
                nominal: args.source.model.load()?,
                out: &out,
                request_out: &request_out,
            },
        );
    }
    if let Some(name) = args.free.first_given() {
        bail!("{name} is for free observations (--observations FILE without a plan's --ranges)");
    }
    if let Some(field) = request.first_free_field() {
        bail!(
            "{} is for free observations (--observations FILE without a plan's --ranges)",
            Spelling::Cli.name(field)
        );
    }
    args.source.model_beside_observations()?;
    let noise = request
        .checked_noise(Spelling::Cli)?
        .map(|(position_sigma, orientation_sigma)| ObservationNoise {
            position_sigma,
            orientation_sigma,
        });
    // The noise stream must not replay the training-input stream: derive its seed.
    let noise_seed = ObservationNoise::stream_seed(request.seed);
    let mut repeats = None;
    let (model, blocks) = match &args.source.observations {
        Some(path) => {
            if noise.is_some() {
                bail!("--noise is for simulated robots; recorded observations carry their own");
            }
            let observations = crate::bag::load_observations(&args.source, path, || {
                load_observations(path, &args.memory.budget(), 1)
            })?;
            repeats = Some(repeats_json(&observations));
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
            let limits = ranges_or_unbounded(&request, n)?;
            let run = validate(&request, &rotary, None)?;
            let plan = plan_movements(&run, limits.clone())?;
            let observations = crate::bag::fit_plan(&args.source, observations, &plan)?;
            observations.check_plan(&plan)?;
            let mut robot = ObservationRobot::new(observations, Some(limits))?;
            let model = learn(
                &mut robot,
                &run.specs,
                &run.options,
                &mut seeded_rng(run.seed),
            )?;
            (model, run.blocks)
        }
        None => {
            let mut opened = args.source.open(noise, noise_seed)?;
            let (rotary, nominal) = match &opened.model {
                Some(m) => (m.rotary(), Some(nominal_chain(m)?)),
                None => (vec![true; opened.live.dof()], None),
            };
            let run = validate(&request, &rotary, nominal.as_ref())?;
            if std::io::stderr().is_terminal() {
                // Only for people watching: a script sees one line, the result or the error.
                eprintln!(
                    "kinedec: learning {} ({} joints) with {} in blocks {:?}",
                    opened.name,
                    rotary.len(),
                    request.learner,
                    run.blocks.sizes()
                );
            }
            let model = learn(
                &mut opened.live,
                &run.specs,
                &run.options,
                &mut seeded_rng(run.seed),
            )?;
            opened.live.finish()?;
            (model, run.blocks)
        }
    };
    let request_path = LearnRequest::path_beside(&out);
    let mut result = json!({
        "samples": model.samples(),
        "blocks": blocks.sizes(),
        "learner": request.learner,
        "reference": model.reference(),
        "fit": if request.samples.is_some() { "least-squares" } else { "one-per-node" },
        "out": out.display().to_string(),
        "request": request_path.display().to_string(),
    });
    if let Some(n) = request.samples {
        result["samples_per_block"] = json!(n);
    }
    if let Some(r) = repeats {
        result["repeats"] = r;
    }
    if let Some(sweeps) = request.refine {
        result["refine"] = json!({
            "sweeps": sweeps,
            "rotation_weight_m_per_rad": request.refine_weight.unwrap_or(1.0),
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
    kinedec_core::atomic::write_atomic(&request_path, request.to_json()?.as_bytes())
        .with_context(|| format!("cannot write the request to {}", request_path.display()))?;
    print_json(&result)
}

#[cfg(test)]
mod tests {
    use clap::{Args, Command};
    use kinedec_learners::LearnRequest;

    use super::LearnArgs;

    /// The options of `kinedec learn` that are not request fields: where the robot comes
    /// from (and how a table of free observations is read, `--mapping`), where the model and
    /// the learning curve go, and the request file itself.
    const NOT_FIELDS: &[&str] = &[
        "help",
        "robot",
        "preset",
        "urdf",
        "base",
        "tip",
        "driver",
        "observations",
        "dof",
        "record",
        "resume",
        "move-timeout",
        "request",
        "out",
        "mapping",
        "learning-curve",
    ];

    #[test]
    fn every_learning_option_is_a_request_field_and_every_field_an_option() {
        let mut command = LearnArgs::augment_args(Command::new("learn"));
        // How a ROS 2 bag given as --observations is read, and --record-mcap (an output like
        // --record): source options, not learning ones.
        let bag = crate::bag::RecordMcapArgs::augment_args(crate::bag::BagArgs::augment_args(
            Command::new("bag"),
        ));
        let bag_options: Vec<&str> = bag.get_arguments().filter_map(|a| a.get_long()).collect();
        let mut options: Vec<String> = command
            .get_arguments()
            .filter_map(|a| a.get_long())
            .filter(|long| !NOT_FIELDS.contains(long) && !bag_options.contains(long))
            .map(|long| long.replace('-', "_"))
            .collect();
        options.sort();
        let mut fields: Vec<String> = LearnRequest::FIELDS.iter().map(|f| f.to_string()).collect();
        fields.sort();
        assert_eq!(options, fields);
        // Every learning option belongs to the group `--request` excludes, --max-memory aside
        // (a budget, shared with other commands, that may replace the request's). Arguments
        // join their groups when the command is built.
        command.build();
        let group: Vec<String> = command
            .get_groups()
            .find(|g| g.get_id() == "learning")
            .unwrap()
            .get_args()
            .map(|a| a.to_string())
            .collect();
        assert_eq!(group.len(), LearnRequest::FIELDS.len() - 1);
    }

    #[test]
    fn the_joint_value_bound_is_the_robot_descriptions_one() {
        assert_eq!(
            kinedec_learners::MAX_JOINT_VALUE,
            kinedec_dh::DhRobot::MAX_MAGNITUDE
        );
        assert_eq!(
            kinedec_learners::MAX_JOINT_VALUE,
            kinedec_chain::SerialChain::MAX_MAGNITUDE
        );
    }
}
