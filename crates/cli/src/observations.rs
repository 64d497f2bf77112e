//! `kinedec observations`: a measurement campaign as the lab wrote it (any separator, decimal
//! commas, mm and degrees, named columns, any rotation convention, positions only), read
//! through a column mapping and written in kinedec's own form, SI units.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use kinedec_driver::campaign::{
    Campaign, InvalidRows, Mapping, Measurement, ReadOptions, plain_csv_header, plain_csv_row,
};
use serde_json::json;

use crate::common::print_json;

/// One-line help of `kinedec observations`.
pub const ABOUT: &str = "Read a measurement table through a column mapping; write it in SI units";

/// Full help of `kinedec observations`.
pub const LONG_ABOUT: &str = "Reads a measurement campaign (joint configurations and what a \
tracker measured there) as the lab wrote it, through a column mapping (--mapping, a JSON file: \
separator, decimal comma, header, joint columns in chain order, position columns (one or several \
reflectors), rotation columns and convention (quaternion wxyz or xyzw, rotation vector, Euler \
angles with sequence and intrinsic/extrinsic frame, 3x3 matrix, or none), units, \
standard-deviation columns, ignored columns; see examples/campaigns/README.md). Without \
--mapping the table must be in the plain CSV form: header q1..qn,x,y,z, optionally \
qw,qx,qy,qz or r11..r33, metres and radians.\n\n\
Writes --out in kinedec's own form, SI units: FILE.jsonl as record lines \
{\"move\": [...], \"pose\": [[...]]} (poses only; the standard deviations are not kept), \
FILE.csv in the plain CSV form (q1..qn,x,y,z[,qw,qx,qy,qz][,std_...]; positions-only rows as \
x,y,z columns, several points as x1,y1,z1,x2,...). The file is written atomically, never over \
the input. Rows with missing, empty or unparseable fields are an error listing them by file \
line, unless --skip-invalid-rows leaves them out (they are then listed in the output).\n\n\
Prints JSON: the row counts, the skipped rows, and how the table was read (separator, decimal \
mark, joint, position and rotation columns, units, rotation convention, ignored columns).";

/// Examples of `kinedec observations`.
pub const AFTER_HELP: &str = "Example:\n  \
kinedec observations data/ipa-robot-accuracy/Series_C/measurements_random_poses.csv \
--mapping examples/campaigns/ipa-ur10.json --out series_c.jsonl";

/// Arguments of `kinedec observations`.
#[derive(Debug, Args)]
pub struct ObservationsArgs {
    /// The measurement table.
    #[arg(value_name = "FILE")]
    input: PathBuf,

    /// The column mapping (JSON); the plain CSV form when absent.
    #[arg(long, value_name = "FILE")]
    mapping: Option<PathBuf>,

    /// Where to write the campaign: FILE.jsonl (record lines, poses) or FILE.csv (plain CSV).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,

    /// Leave out the rows that cannot be read (and list them) instead of failing.
    #[arg(long)]
    skip_invalid_rows: bool,
}

/// The output forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Form {
    Jsonl,
    Csv,
}

impl Form {
    fn of(path: &Path) -> Result<Form> {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("jsonl") => Ok(Form::Jsonl),
            Some(e) if e.eq_ignore_ascii_case("csv") => Ok(Form::Csv),
            _ => bail!(
                "--out {}: the file name must end in .jsonl (record lines) or .csv (plain CSV)",
                path.display()
            ),
        }
    }
}

/// Whether `a` and `b` name the same file (`b` may not exist yet).
fn same_file(a: &Path, b: &Path) -> bool {
    let canonical = |p: &Path| -> Option<PathBuf> {
        if let Ok(c) = p.canonicalize() {
            return Some(c);
        }
        let parent = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.canonicalize().ok()?,
            _ => std::env::current_dir().ok()?,
        };
        Some(parent.join(p.file_name()?))
    };
    matches!((canonical(a), canonical(b)), (Some(x), Some(y)) if x == y)
}

/// Runs `kinedec observations`.
pub fn run(args: ObservationsArgs) -> Result<()> {
    let form = Form::of(&args.out)?;
    for (what, input) in [
        ("the table", Some(&args.input)),
        ("the mapping", args.mapping.as_ref()),
    ] {
        if let Some(input) = input
            && same_file(input, &args.out)
        {
            bail!(
                "--out {} is {what} being read; write somewhere else",
                args.out.display()
            );
        }
    }
    let mapping = match &args.mapping {
        Some(path) => Mapping::load(path)?,
        None => Mapping::plain(),
    };
    let options = ReadOptions {
        invalid_rows: if args.skip_invalid_rows {
            InvalidRows::Skip
        } else {
            InvalidRows::Error
        },
    };
    let campaign = Campaign::load(&args.input, &mapping, options)?;
    let text = match form {
        Form::Jsonl => jsonl(&campaign)?,
        Form::Csv => {
            let header = plain_csv_header(&campaign.rows)
                .context("the rows of the table differ in shape")?;
            let mut text = header;
            text.push('\n');
            for row in &campaign.rows {
                text += &plain_csv_row(row);
                text.push('\n');
            }
            text
        }
    };
    kinedec_core::atomic::write_atomic(&args.out, text.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let sigmas = campaign.rows.iter().any(|r| r.sigmas.is_some());
    let report = json!({
        "input": args.input.display().to_string(),
        "mapping": match &args.mapping {
            Some(p) => p.display().to_string(),
            None => "plain CSV form".into(),
        },
        "out": args.out.display().to_string(),
        "form": match form { Form::Jsonl => "jsonl", Form::Csv => "csv" },
        "rows": campaign.rows.len(),
        "skipped_rows": campaign.skipped.len(),
        "skipped": campaign.skipped,
        "dof": campaign.dof(),
        "positions_only": campaign.is_positions_only(),
        "points": campaign.points(),
        "standard_deviations": sigmas,
        "standard_deviations_written": sigmas && form == Form::Csv,
        "read": campaign.format,
        "units_written": {"joints": "rad or m", "position": "m", "angles": "rad"},
    });
    print_json(&report)
}

/// The campaign as record lines (`kinedec_driver::record_line`).
fn jsonl(campaign: &Campaign) -> Result<String> {
    let mut text = String::new();
    for row in &campaign.rows {
        let Measurement::Pose(pose) = &row.measurement else {
            bail!(
                "{}: positions only, and record lines carry poses: write --out FILE.csv",
                campaign.path.display()
            );
        };
        text += &kinedec_driver::record_line(&row.joints, pose);
        text.push('\n');
    }
    Ok(text)
}
