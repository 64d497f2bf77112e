//! `kinedec plan`: the movements `kinedec learn` would make, listed so they can be recorded
//! elsewhere (a real robot, a tracker) and learned from later with `learn --observations`.

use anyhow::Result;
use clap::Args;

use crate::learn::{self, LearnArgs};

/// One-line help of `kinedec plan`.
pub const ABOUT: &str = "List the movements learning needs, to record them elsewhere";

/// Full help of `kinedec plan`.
pub const LONG_ABOUT: &str = "Prints the movements `kinedec learn` with the same robot, \
learner, split, nodes, ranges, reference and seed options would make, in order, one \
{\"id\": k, \"move\": [q1, ..., qn]} line each (the requests of docs/DRIVER.md), on stdout \
or in --out FILE. For a robot kinedec does not know, give --dof N --ranges LO:HI,... instead \
of --robot/--preset/--urdf (psom-trig then treats every joint as revolute).\n\n\
Record the pose observed after each movement (the --record format {\"move\": [...], \
\"pose\": [[...]]}, or CSV with a header q1..qn,x,y,z,qw,qx,qy,qz) and learn with \
`kinedec learn --observations FILE` and the same options: the rows may come in any order.";

/// Examples of `kinedec plan`.
pub const AFTER_HELP: &str = "Examples:\n  \
kinedec plan --dof 2 --ranges -1:1,-1:1 --learner psom-trig --chains 2 > plan.jsonl\n  \
kinedec plan --urdf robots/ur5e.urdf --base base_link --tip tool0 --learner psom-trig \
--chains 3 --out plan.jsonl";

/// Arguments of `kinedec plan`: those of `kinedec learn` (`--out` optional).
#[derive(Debug, Args)]
pub struct PlanArgs {
    #[command(flatten)]
    learn: LearnArgs,
}

/// Runs `kinedec plan`.
pub fn run(args: PlanArgs) -> Result<()> {
    learn::plan(args.learn)
}
