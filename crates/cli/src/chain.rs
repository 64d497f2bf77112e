//! `kinedec chain`: the serial chain kinedec extracts from a URDF file, as JSON, to check it
//! before learning.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::Value;

use crate::common::print_json;
use crate::source::load_urdf;

/// One-line help of `kinedec chain`.
pub const ABOUT: &str = "Print the serial chain extracted from a URDF file as JSON";

/// Full help of `kinedec chain`.
pub const LONG_ABOUT: &str = "Reads a URDF file, extracts the serial chain from --base \
(default: the root link) to --tip (default: the only leaf below the base), folds fixed \
joints into the neighbouring transforms, and prints it as JSON: the name, the base and tip \
links, the base transform, then per joint in order from base to tip its name, type \
(revolute, continuous, prismatic), origin (row-major 4×4 transform from the previous joint \
frame, fixed joints folded in), unit axis, offset and limits (null when unbounded), and the \
tip and tool transforms. Everything else in the file (visuals, collisions, inertials, \
transmissions, branches off the chain) is ignored. A bad file exits with status 2 and one \
line naming the joint or link.";

/// Examples of `kinedec chain`.
pub const AFTER_HELP: &str = "Example:\n  \
kinedec chain --urdf robots/ur5e.urdf --base base_link --tip tool0";

/// Arguments of `kinedec chain`.
#[derive(Debug, Args)]
pub struct ChainArgs {
    /// The URDF file.
    #[arg(long, value_name = "FILE")]
    urdf: PathBuf,

    /// The base link (default: the root link).
    #[arg(long, value_name = "LINK")]
    base: Option<String>,

    /// The tip link (default: the only leaf below the base).
    #[arg(long, value_name = "LINK")]
    tip: Option<String>,
}

/// Runs `kinedec chain`.
pub fn run(args: ChainArgs) -> Result<()> {
    let chain = load_urdf(&args.urdf, args.base.as_deref(), args.tip.as_deref())?;
    let value: Value =
        serde_json::from_str(&chain.to_json_string()).context("cannot serialise the chain")?;
    print_json(&value)
}
