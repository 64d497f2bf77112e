//! Where a subcommand's robot comes from: a model kinedec simulates (a DH robot file, a
//! preset, the serial chain of a URDF file) or a robot it only talks to (a driver process or
//! TCP peer, docs/DRIVER.md), with `--record`, `--resume` and `--move-timeout` applied to
//! every live robot. `--observations` (recorded files) is read by `learn` and `adapt`
//! themselves, since learning from a file first needs the plan.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use kinedec_chain::{ObservationNoise, SerialChain, Simulated};
use kinedec_dh::{DhRobot, presets};
use kinedec_driver::{
    DriverOptions, DriverRobot, Ending, RecordFile, Recorder, Replay, SyncPolicy, read_record,
    resume_from,
};
use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError};

use crate::bag::{McapRecorded, model_joint_names};
use crate::io::{MAX_ROBOT_FILE_BYTES, load_robot_file, read_capped, refuse_same_file, same_file};

/// The true kinematics of a robot kinedec simulates.
#[derive(Debug, Clone)]
pub enum Model {
    /// A DH robot (`--robot FILE` or `--preset NAME`).
    Dh(DhRobot),
    /// The serial chain of a URDF file (`--urdf FILE [--base LINK] [--tip LINK]`).
    Chain(SerialChain),
}

impl Model {
    /// The robot's name.
    pub fn name(&self) -> &str {
        match self {
            Model::Dh(r) => r.name(),
            Model::Chain(c) => c.name(),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            Model::Dh(r) => r.dof(),
            Model::Chain(c) => c.dof(),
        }
    }

    /// Joint limits, `(−∞, ∞)` where unbounded.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        match self {
            Model::Dh(r) => r.limits(),
            Model::Chain(c) => c.limits(),
        }
    }

    /// Whether each joint rotates (revolute or continuous) rather than slides.
    pub fn rotary(&self) -> Vec<bool> {
        match self {
            Model::Dh(r) => r.joints().iter().map(|j| j.is_revolute()).collect(),
            Model::Chain(c) => c.joints().iter().map(|j| j.kind.is_rotary()).collect(),
        }
    }

    /// The end-effector pose at `q` (length and finiteness checked, limits not).
    pub fn fk(&self, q: &[f64]) -> Result<Se3, RobotError> {
        match self {
            Model::Dh(r) => r.fk(q).map_err(RobotError::from),
            Model::Chain(c) => c.fk(q).map_err(RobotError::from),
        }
    }

    /// Poses of the joint vectors held row-major in `qs`.
    pub fn fk_many(&self, qs: &[f64]) -> Result<Vec<Se3>> {
        Ok(match self {
            Model::Dh(r) => r.fk_many(qs)?,
            Model::Chain(c) => c.fk_many(qs)?,
        })
    }

    /// A simulated robot moving by this model, with `noise` drawn from `seed`.
    fn simulate(&self, noise: Option<ObservationNoise>, seed: u64) -> Result<Box<dyn Robot>> {
        let noise = noise.unwrap_or(ObservationNoise::NONE);
        Ok(match self {
            Model::Dh(r) => Box::new(Simulated::with_noise(r.clone(), noise, seed)?),
            Model::Chain(c) => Box::new(Simulated::with_noise(c.clone(), noise, seed)?),
        })
    }
}

/// Loads the chain of a URDF file from `base` to `tip`; errors name the file.
pub fn load_urdf(path: &Path, base: Option<&str>, tip: Option<&str>) -> Result<SerialChain> {
    let text = read_capped(path, MAX_ROBOT_FILE_BYTES, "URDF file", b'<')?;
    SerialChain::from_urdf_str(&text, base, tip).with_context(|| path.display().to_string())
}

/// A robot model for `fk` and `ik`: a robot file, a preset or a URDF chain (at most one).
#[derive(Debug, Clone, Args)]
#[group(skip)]
#[command(group(clap::ArgGroup::new("model-source").multiple(false)))]
pub struct ModelArgs {
    /// Robot description (JSON, docs/THEORY.md §10: standard/modified DH, SI units).
    #[arg(long, value_name = "FILE", group = "model-source")]
    pub robot: Option<PathBuf>,

    /// A built-in robot instead of a file: paper-arm-N, paper-gmm-arm-N, puma560,
    /// puma560-akb, ur5, ur10, stanford, panda, kr5, irb140.
    #[arg(long, value_name = "NAME", group = "model-source")]
    pub preset: Option<String>,

    /// A URDF file: the serial chain from --base to --tip (joints in order along the chain).
    #[arg(long, value_name = "FILE", group = "model-source")]
    pub urdf: Option<PathBuf>,

    /// URDF only: the base link (default: the root link).
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,

    /// URDF only: the tip link (default: the only leaf below the base).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
}

impl ModelArgs {
    /// The model given, if any.
    pub fn load(&self) -> Result<Option<Model>> {
        if self.urdf.is_none()
            && let Some(link) = self.base.as_ref().or(self.tip.as_ref())
        {
            bail!("--base and --tip choose the chain of a URDF file; {link:?} needs --urdf FILE");
        }
        Ok(match (&self.robot, &self.preset, &self.urdf) {
            (Some(path), _, _) => Some(Model::Dh(load_robot_file(path)?)),
            (None, Some(name), _) => Some(Model::Dh(presets::by_name(name)?)),
            (None, None, Some(path)) => Some(Model::Chain(load_urdf(
                path,
                self.base.as_deref(),
                self.tip.as_deref(),
            )?)),
            (None, None, None) => None,
        })
    }

    /// The model given; an error naming the options when there is none.
    pub fn require(&self) -> Result<Model> {
        self.load()?
            .ok_or_else(|| anyhow!("give a robot with --robot FILE, --preset NAME or --urdf FILE"))
    }
}

/// The robot of `learn`, `eval`, `adapt` and `plan`: exactly one of a simulated model, a
/// driver, recorded observations (learn, adapt) or a bare joint count (plan); `learn` on free
/// observations takes a model beside them as the nominal robot (the others refuse it,
/// [`SourceArgs::model_beside_observations`]).
#[derive(Debug, Clone, Args)]
#[group(skip)]
#[command(group(clap::ArgGroup::new("robot-source")
    .multiple(false)
    .args(["robot", "preset", "urdf", "driver"])))]
pub struct SourceArgs {
    /// The simulated model (`--robot`, `--preset`, `--urdf` with `--base`/`--tip`).
    #[command(flatten)]
    pub model: ModelArgs,

    /// A robot driver (docs/DRIVER.md): a command line, split like a shell would and run
    /// without a shell, or tcp://HOST:PORT.
    #[arg(long, value_name = "CMD|tcp://HOST:PORT")]
    pub driver: Option<String>,

    /// learn, adapt and eval: recorded observations (the --record format, or CSV with a header
    /// q1..qn then x,y,z,qw,qx,qy,qz or r11..r33,x,y,z). Rows of one movement are averaged when
    /// their poses agree within 1 mm and 0.01 rad, an error naming both lines otherwise.
    /// A ROS 2 bag (a .mcap file or a rosbag2 directory) gives its settled samples; a robot
    /// beside it (--urdf) names the joints.
    #[arg(long, value_name = "FILE|BAG", conflicts_with = "driver")]
    pub observations: Option<PathBuf>,

    /// Reading ROS 2 bags.
    #[command(flatten)]
    pub bag: crate::bag::BagArgs,

    /// `--record-mcap FILE`.
    #[command(flatten)]
    pub mcap: crate::bag::RecordMcapArgs,

    /// Number of joints of a robot given by --observations (a check) or, for plan, of a
    /// robot kinedec does not see (with --ranges).
    #[arg(long, value_name = "N", conflicts_with_all = ["robot", "preset", "urdf", "driver"])]
    pub dof: Option<usize>,

    /// Append every movement and its observation to FILE as it arrives (one JSON line each,
    /// flushed per line).
    #[arg(long, value_name = "FILE", conflicts_with = "observations")]
    pub record: Option<PathBuf>,

    /// Read a --record file first and move the robot only for the movements it lacks; new
    /// movements are appended to it (or to --record FILE when given).
    #[arg(long, value_name = "FILE", conflicts_with = "observations")]
    pub resume: Option<PathBuf>,

    /// Driver only: seconds to wait for each answer (and for the hello line).
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0, value_parser = parse_timeout)]
    pub move_timeout: f64,
}

impl SourceArgs {
    /// Refuses a robot model given beside `--observations` (only `learn` on free
    /// observations uses one, as the nominal robot).
    pub fn model_beside_observations(&self) -> Result<()> {
        let m = &self.model;
        // Beside a ROS 2 bag a robot names the bag's joints (crate::bag).
        let bag = self
            .observations
            .as_deref()
            .is_some_and(kinedec_bag::is_bag);
        if self.observations.is_some()
            && !bag
            && (m.robot.is_some() || m.preset.is_some() || m.urdf.is_some())
        {
            bail!(
                "--observations is the robot here: drop --robot, --preset or --urdf (a nominal \
                 robot goes beside free observations in `kinedec learn` only)"
            );
        }
        Ok(())
    }
}

/// Longest `--move-timeout`: 10⁹ s (about 32 years; beyond it a deadline overflows the
/// clock on some systems).
const MAX_MOVE_TIMEOUT_S: f64 = 1e9;

/// Parses `--move-timeout SECONDS`: positive, at most [`MAX_MOVE_TIMEOUT_S`].
fn parse_timeout(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(s) if s > 0.0 && s <= MAX_MOVE_TIMEOUT_S => Ok(s),
        Ok(s) if s > MAX_MOVE_TIMEOUT_S => Err(format!(
            "{:?} s is longer than the longest timeout, {MAX_MOVE_TIMEOUT_S:e} s (about 32 years)",
            text.trim()
        )),
        _ => Err(format!(
            "{:?} is not a positive number of seconds",
            text.trim()
        )),
    }
}

/// A robot that moves: simulated or behind a driver.
pub enum Base {
    /// A simulated model.
    Sim(Box<dyn Robot>),
    /// A driver process or TCP peer.
    Driver(Box<DriverRobot>),
}

impl Robot for Base {
    fn dof(&self) -> usize {
        match self {
            Base::Sim(r) => r.dof(),
            Base::Driver(r) => r.dof(),
        }
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        match self {
            Base::Sim(r) => r.limits(),
            Base::Driver(r) => r.limits(),
        }
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        match self {
            Base::Sim(r) => r.move_and_observe(q),
            Base::Driver(r) => r.move_and_observe(q),
        }
    }

    fn movements(&self) -> usize {
        match self {
            Base::Sim(r) => r.movements(),
            Base::Driver(r) => r.movements(),
        }
    }
}

impl Base {
    /// Ends the session: closes a driver and reports a bad exit. A driver that had answered
    /// everything but did not exit when its stdin was closed is killed with a warning: the run's
    /// results stand (docs/DRIVER.md).
    fn finish(self) -> Result<()> {
        match self {
            Base::Sim(_) => Ok(()),
            Base::Driver(d) => {
                let name = d.driver().to_owned();
                if let Ending::Killed { grace_seconds } = (*d).finish()? {
                    eprintln!(
                        "kinedec: warning: driver {name} did not exit within {grace_seconds} s of \
                         its stdin being closed and was killed; every movement had been \
                         answered, so the results stand"
                    );
                }
                Ok(())
            }
        }
    }
}

/// A live robot with `--record` / `--resume` applied.
pub enum Live {
    /// Neither.
    Plain(Base),
    /// `--record FILE`.
    Recorded(Recorder<Base>),
    /// `--resume FILE` (appending to it or to `--record FILE`).
    Resumed(Replay<Recorder<Base>>),
    /// Any of the above, also written to `--record-mcap FILE`.
    Mcap(Box<McapRecorded<Live>>),
}

impl Robot for Live {
    fn dof(&self) -> usize {
        match self {
            Live::Plain(r) => r.dof(),
            Live::Recorded(r) => r.dof(),
            Live::Resumed(r) => r.dof(),
            Live::Mcap(r) => r.dof(),
        }
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        match self {
            Live::Plain(r) => r.limits(),
            Live::Recorded(r) => r.limits(),
            Live::Resumed(r) => r.limits(),
            Live::Mcap(r) => r.limits(),
        }
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        match self {
            Live::Plain(r) => r.move_and_observe(q),
            Live::Recorded(r) => r.move_and_observe(q),
            Live::Resumed(r) => r.move_and_observe(q),
            Live::Mcap(r) => r.move_and_observe(q),
        }
    }

    fn movements(&self) -> usize {
        match self {
            Live::Plain(r) => r.movements(),
            Live::Recorded(r) => r.movements(),
            Live::Resumed(r) => r.movements(),
            Live::Mcap(r) => r.movements(),
        }
    }
}

impl Live {
    /// Ends the session: flushes the record file, closes a driver and reports a bad exit.
    /// On a resumed run, says on stderr how many movements were replayed and how many made.
    pub fn finish(self) -> Result<()> {
        match self {
            Live::Plain(b) => b.finish(),
            Live::Recorded(r) => r.into_inner()?.finish(),
            Live::Resumed(r) => {
                eprintln!(
                    "kinedec: resumed: {} movements replayed from the record, {} made",
                    r.replayed(),
                    r.inner().recorded()
                );
                r.into_inner().into_inner()?.finish()
            }
            Live::Mcap(r) => r.finish()?.finish(),
        }
    }
}

/// An opened robot source.
pub struct Opened {
    /// The true kinematics, when kinedec simulates the robot.
    pub model: Option<Model>,
    /// The robot to move.
    pub live: Live,
    /// A name for messages.
    pub name: String,
}

impl SourceArgs {
    /// Refuses a run that would write over a file it reads or writes besides (compared as
    /// files, not spellings: [`crate::io::same_file`]): each of `written` (e.g. `--out`) against
    /// the robot files, `--observations`, `--resume`, `--record`, `read` (e.g. `--model`) and
    /// the others written; `--record` against all of those but `--resume` (appending to the
    /// file being resumed is what `--resume` alone does).
    pub fn check_files(&self, written: &[(&str, &Path)], read: &[(&str, &Path)]) -> Result<()> {
        let mut inputs: Vec<(&str, &Path)> = [
            ("--robot", &self.model.robot),
            ("--urdf", &self.model.urdf),
            ("--observations", &self.observations),
        ]
        .into_iter()
        .filter_map(|(name, p)| p.as_deref().map(|p| (name, p)))
        .chain(read.iter().copied())
        .collect();
        if let Some(record) = &self.record {
            refuse_same_file(("--record", record), &inputs)?;
        }
        if let Some(resume) = &self.resume {
            inputs.push(("--resume", resume));
        }
        if let Some(record) = &self.record {
            inputs.push(("--record", record));
        }
        for &out in written {
            refuse_same_file(out, &inputs)?;
            inputs.push(out);
        }
        Ok(())
    }

    /// Opens the robot to move: the simulated model (with `noise` seeded by `noise_seed`) or
    /// the driver, wrapped by `--record` / `--resume`. `--observations` is not a live robot.
    pub fn open(&self, noise: Option<ObservationNoise>, noise_seed: u64) -> Result<Opened> {
        let (model, base, name) = match (self.model.load()?, &self.driver) {
            (Some(model), _) => {
                let sim = model.simulate(noise, noise_seed)?;
                let name = model.name().to_owned();
                (Some(model), Base::Sim(sim), name)
            }
            (None, Some(spec)) => {
                if noise.is_some() {
                    bail!("--noise is for simulated robots; a driver's observations are its own");
                }
                let options = DriverOptions::default()
                    .move_timeout(Duration::from_secs_f64(self.move_timeout));
                let driver = DriverRobot::connect(spec, &options)?;
                let name = driver.hello().name.clone().unwrap_or_else(|| spec.clone());
                (None, Base::Driver(Box::new(driver)), name)
            }
            (None, None) if self.observations.is_some() => {
                bail!("--observations is read by learn, adapt and eval; give a robot or a driver")
            }
            (None, None) => {
                bail!(
                    "give a robot with --robot FILE, --preset NAME, --urdf FILE or --driver CMD|tcp://HOST:PORT"
                )
            }
        };
        // `--record` naming the file being resumed is `--resume` alone.
        let record = self
            .record
            .as_ref()
            .filter(|r| !self.resume.as_ref().is_some_and(|from| same_file(r, from)));
        let live = match (&self.resume, record) {
            (None, None) => Live::Plain(base),
            (None, Some(record)) => {
                Live::Recorded(Recorder::append(record, base, SyncPolicy::EveryLine)?)
            }
            (Some(from), None) => {
                // Read and told first: a cut last line is dropped from the file only after the
                // user has been told, and a file that is not a record is left unchanged.
                let recorded = read_record(from)?;
                report_resume(from, &recorded);
                let (robot, _) = resume_from(from, recorded, base, SyncPolicy::EveryLine)?;
                Live::Resumed(robot)
            }
            (Some(from), Some(record)) => {
                let recorded = read_record(from)?;
                report_resume(from, &recorded);
                let recorder = Recorder::append(record, base, SyncPolicy::EveryLine)?;
                Live::Resumed(Replay::new(recorded.observations, recorder)?)
            }
        };
        let live = match &self.mcap.record_mcap {
            Some(path) => Live::Mcap(Box::new(McapRecorded::new(
                live,
                path,
                model_joint_names(model.as_ref()),
            )?)),
            None => live,
        };
        Ok(Opened { model, live, name })
    }
}

/// One stderr line on what a record file to resume from holds: the movements, the repeated
/// ones (agreeing, kept), and a cut last line about to be dropped.
fn report_resume(path: &Path, record: &RecordFile) {
    let mut line = format!(
        "kinedec: resuming from {}: {} recorded movements",
        path.display(),
        record.observations.len()
    );
    if !record.repeats.is_empty() {
        let rows: usize = record.repeats.iter().map(Vec::len).sum();
        line += &format!(
            "; {} movements recorded more than once ({rows} lines, agreeing; each replayed once)",
            record.repeats.len()
        );
    }
    if let Some(cut) = &record.cut {
        line += &format!(
            "; dropping a cut last line from the file (line {}, {} bytes: {:?})",
            cut.line, cut.bytes, cut.excerpt
        );
    }
    eprintln!("{line}");
}
