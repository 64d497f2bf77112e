//! `kinedec fk`: joint vectors in (JSON array of arrays), end-effector poses out (JSON array
//! of row-major 4×4 matrices).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::io::{self, Limits};
use crate::source::ModelArgs;

/// One-line help of `kinedec fk`.
pub const ABOUT: &str =
    "Forward kinematics: joint vectors in, end-effector poses (4×4 matrices) out";

/// Full help of `kinedec fk`.
pub const LONG_ABOUT: &str = "Forward kinematics of a robot: reads joint vectors and prints \
the end-effector pose base · A1(q1) ⋯ An(qn) · tool of each (for --urdf: the pose of the \
--tip link's frame in the --base link's frame, joints in order along the chain from base to \
tip).\n\n\
Input: a JSON array of joint vectors, e.g. [[0.1, 0.2, 0.3], [0, 0, 0]], in radians \
(revolute) and metres (prismatic), from --joints FILE or stdin.\n\
Output (stdout): a JSON array with one row-major 4×4 homogeneous matrix per joint vector, \
in the same order, translations in metres.\n\n\
Joint values outside a joint's limits are an error unless --no-limits is given. Any bad \
input (unreadable file, malformed JSON, wrong joint count, null/NaN, value outside the \
limits) prints one line 'kinedec: error: ...' naming the vector and joint, and exits with \
status 2.";

/// Examples shown after the help of `kinedec fk`.
pub const AFTER_HELP: &str = "Examples:\n  \
kinedec fk --robot arm.json --joints q.json > poses.json\n  \
echo '[[0.1, 0.2, 0.3, 0.4, 0.5]]' | kinedec fk --preset paper-arm-5\n  \
kinedec fk --preset ur5 --no-limits --joints - < q.json\n  \
echo '[[0, 0, 0, 0, 0, 0]]' | kinedec fk --urdf robots/ur5e.urdf --base base_link --tip tool0";

/// Arguments of `kinedec fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    #[command(flatten)]
    robot: ModelArgs,

    /// Joint vectors (JSON array of arrays); `-` or omitted: read stdin.
    #[arg(long, value_name = "FILE")]
    joints: Option<PathBuf>,

    /// Accept joint values outside the robot's limits (they must still be finite).
    #[arg(long)]
    no_limits: bool,
}

/// Runs `kinedec fk`.
pub fn run(args: FkArgs) -> Result<()> {
    let robot = args.robot.require()?;
    let limits = if args.no_limits {
        Limits::Ignore
    } else {
        Limits::Enforce
    };
    let qs = io::read_joint_vectors(args.joints.as_deref(), &robot, limits)?;
    let poses = robot.fk_many(&qs.concat())?;
    io::write_poses(&poses)
}
