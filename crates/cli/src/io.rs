//! Shared edges of the command line: loading robots, reading JSON inputs (files or stdin),
//! writing poses, and turning every failure into one `kinedec: error: …` line with status 2.

use std::io::{BufWriter, IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow, bail};
use kinedec_dh::DhRobot;
use kinedec_lie::Se3;
use serde_json::Value;

use crate::source::Model;

/// Exit status for bad input of any kind (usage, files, values).
pub const EXIT_BAD_INPUT: u8 = 2;

/// Largest robot (DH JSON) or URDF file kinedec reads: 16 MiB (a URDF of 10 000 joints is
/// about 3 MiB; meshes are referenced, not inlined).
pub const MAX_ROBOT_FILE_BYTES: u64 = 16 << 20;

/// Largest model file kinedec reads: 1 GiB (a PSOM of 10⁶ nodes is about 250 MB of JSON).
pub const MAX_MODEL_FILE_BYTES: u64 = 1 << 30;

/// Loads a robot file; errors say which file and which field.
pub fn load_robot_file(path: &Path) -> Result<DhRobot> {
    if path == Path::new("-") {
        let (source, text) = read_input(Some(path))?;
        return DhRobot::from_json_str(&text).with_context(|| source.clone());
    }
    let text = read_capped(path, MAX_ROBOT_FILE_BYTES, "robot file", b'{')?;
    DhRobot::from_json_str(&text).with_context(|| path.display().to_string())
}

/// Reads a whole file of at most `cap` bytes whose first non-blank byte must be `first` (`{`
/// for JSON, `<` for XML): a regular file is measured before it is read, anything else (a
/// device, a pipe) is read up to the cap; the first bytes are checked before the rest is read,
/// so `/dev/zero` or a binary file is refused at once. Errors name the file, the `what` and the
/// cap.
pub fn read_capped(path: &Path, cap: u64, what: &str, first: u8) -> Result<String> {
    let name = path.display();
    let file = std::fs::File::open(path).map_err(|e| anyhow!("cannot read {name}: {e}"))?;
    let mib = cap >> 20;
    if let Ok(meta) = file.metadata()
        && meta.is_file()
        && meta.len() > cap
    {
        bail!(
            "{name}: {} bytes, more than a {what} may have ({cap} bytes, {mib} MiB)",
            meta.len()
        );
    }
    let mut reader = std::io::BufReader::new(file.take(cap + 1));
    let head =
        std::io::BufRead::fill_buf(&mut reader).map_err(|e| anyhow!("cannot read {name}: {e}"))?;
    if let Some(&b) = head.iter().find(|b| !b.is_ascii_whitespace())
        && b != first
    {
        bail!(
            "{name}: not a {what} (it starts with byte 0x{b:02x}, expected {:?})",
            first as char
        );
    }
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|e| anyhow!("cannot read {name}: {e}"))?;
    if bytes.len() as u64 > cap {
        bail!("{name}: more than a {what} may have ({cap} bytes, {mib} MiB)");
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{name}: not a {what} (not UTF-8 at byte {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// The name used for a source in messages: the path, or `<stdin>`.
fn source_name(path: Option<&Path>) -> String {
    match path {
        Some(p) if p != Path::new("-") => p.display().to_string(),
        _ => "<stdin>".to_owned(),
    }
}

/// Reads a whole input: the file at `path`, or stdin when `path` is `None` or `-`.
/// Returns `(name for messages, text)`.
pub fn read_input(path: Option<&Path>) -> Result<(String, String)> {
    let source = source_name(path);
    let mut text = String::new();
    match path {
        Some(p) if p != Path::new("-") => {
            text = std::fs::read_to_string(p).map_err(|e| anyhow!("cannot read {source}: {e}"))?;
        }
        _ => {
            let stdin = std::io::stdin();
            if stdin.is_terminal() {
                eprintln!("kinedec: reading JSON from stdin (end with Ctrl-D)");
            }
            stdin
                .lock()
                .read_to_string(&mut text)
                .map_err(|e| anyhow!("cannot read {source}: {e}"))?;
        }
    }
    Ok((source, text))
}

/// Parses JSON text; a syntax error names the source, line and column.
pub fn parse_json(text: &str, source: &str) -> Result<Value> {
    serde_json::from_str(text).map_err(|e| {
        let mut message = e.to_string();
        if let Some(at) = message.rfind(" at line ") {
            message.truncate(at);
        }
        anyhow!(
            "{source}: invalid JSON at line {}, column {}: {message}",
            e.line(),
            e.column()
        )
    })
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Whether joint limits are enforced on input joint vectors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limits {
    /// Values outside a joint's limits are an error.
    Enforce,
    /// Any finite value is accepted.
    Ignore,
}

/// Reads joint vectors (a JSON array of arrays of numbers) for `robot` from `path` or stdin,
/// checking each vector's length, finiteness and (with [`Limits::Enforce`]) limits. Errors
/// name the vector and the joint: `joints[3][5] = 1.2 is outside its limits [-0.78, 0.78]`.
pub fn read_joint_vectors(
    path: Option<&Path>,
    robot: &Model,
    limits: Limits,
) -> Result<Vec<Vec<f64>>> {
    let (source, text) = read_input(path)?;
    let value = parse_json(&text, &source)?;
    joint_vectors_from_json(&value, robot, limits).with_context(|| source.clone())
}

/// The checks of [`read_joint_vectors`] on a parsed value.
pub fn joint_vectors_from_json(
    value: &Value,
    robot: &Model,
    limits: Limits,
) -> Result<Vec<Vec<f64>>> {
    let dof = robot.dof();
    let bounds = robot.limits();
    let Value::Array(vectors) = value else {
        bail!(
            "expected an array of joint vectors such as [[{}]], got {}",
            vec!["0.0"; dof].join(", "),
            kind_of(value)
        );
    };
    let mut out = Vec::with_capacity(vectors.len());
    for (k, v) in vectors.iter().enumerate() {
        let Value::Array(entries) = v else {
            if let Value::Number(_) = v {
                bail!(
                    "joints[{k}]: expected a joint vector (an array of {dof} numbers), got a \
                     number; wrap a single vector in brackets: [[...]]"
                );
            }
            bail!(
                "joints[{k}]: expected a joint vector (an array of {dof} numbers), got {}",
                kind_of(v)
            );
        };
        if entries.len() != dof {
            bail!(
                "joints[{k}] has {} entries, the robot `{}` has {dof} joints",
                entries.len(),
                robot.name()
            );
        }
        let mut q = Vec::with_capacity(dof);
        for (j, e) in entries.iter().enumerate() {
            let x = match e {
                Value::Number(n) => n
                    .as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| anyhow!("joints[{k}][{j}] = {n} is not a finite number"))?,
                Value::Null => bail!(
                    "joints[{k}][{j}] is null; joint values must be finite numbers (NaN is \
                     written as null in JSON)"
                ),
                other => bail!(
                    "joints[{k}][{j}]: expected a number, got {}",
                    kind_of(other)
                ),
            };
            let (lo, hi) = bounds[j];
            if limits == Limits::Enforce && !(lo..=hi).contains(&x) {
                bail!(
                    "joints[{k}][{j}] = {x} is outside its limits [{lo}, {hi}] (use --no-limits to \
                     evaluate anyway)"
                );
            }
            q.push(x);
        }
        out.push(q);
    }
    Ok(out)
}

/// Writes poses to stdout as a JSON array of row-major 4×4 nested arrays, one pose per line.
/// A pose that is not finite (the robot's numbers overflowed at that joint vector) is an
/// error naming the vector, and nothing is written.
pub fn write_poses(poses: &[Se3]) -> Result<()> {
    if let Some(k) = poses
        .iter()
        .position(|p| p.to_rows().iter().flatten().any(|x| !x.is_finite()))
    {
        bail!(
            "joints[{k}]: the pose is not finite (it overflowed: the joint values or the robot's \
             parameters are too large to compute with)"
        );
    }
    let stdout = std::io::stdout();
    let mut w = BufWriter::new(stdout.lock());
    write_poses_to(&mut w, poses)
        .and_then(|()| w.flush())
        .map_err(|e| anyhow::Error::new(e).context("cannot write to stdout"))
}

fn write_poses_to(w: &mut impl Write, poses: &[Se3]) -> std::io::Result<()> {
    if poses.is_empty() {
        return writeln!(w, "[]");
    }
    writeln!(w, "[")?;
    for (k, pose) in poses.iter().enumerate() {
        let rows: Vec<String> = pose
            .to_rows()
            .iter()
            .map(|r| {
                let entries: Vec<String> = r.iter().map(|&x| Value::from(x).to_string()).collect();
                format!("[{}]", entries.join(", "))
            })
            .collect();
        let sep = if k + 1 < poses.len() { "," } else { "" };
        writeln!(w, "  [{}]{sep}", rows.join(", "))?;
    }
    writeln!(w, "]")
}

/// One line, whatever the error: the context chain joined by `: `, newlines flattened.
/// A driver's stderr lines that follow a message (`…; its last stderr lines:` and the lines)
/// are left out: kinedec passed them through to its stderr already.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut text = format!("{e:#}");
    if let Some(at) = text.find("; its last stderr lines:\n") {
        text.truncate(at);
        text += " (its stderr is above)";
    }
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Ends the program: success, or one `kinedec: error: …` line on stderr and status 2.
/// A closed stdout (`kinedec fk … | head`) ends quietly with success.
pub fn finish(result: Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("kinedec: error: {}", one_line(&e));
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}

/// Help and version go to stdout as clap prints them; usage errors become one line with
/// status 2, like every other bad input. `help_hint` names the help to point at, e.g.
/// `kinedec fk --help`.
pub fn clap_exit(e: clap::Error, help_hint: &str) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // Printing help can only fail on a closed stdout; nothing useful to say then.
            let _ = e.print();
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                ExitCode::from(EXIT_BAD_INPUT)
            } else {
                ExitCode::SUCCESS
            }
        }
        _ => {
            let rendered = e.to_string();
            let parts: Vec<&str> = rendered
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
                .collect();
            let message = parts.join(" ");
            let message = message.strip_prefix("error: ").unwrap_or(&message);
            eprintln!(
                "kinedec: error: {} (see `{help_hint}`)",
                message.split_whitespace().collect::<Vec<_>>().join(" ")
            );
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}

/// Panics are bugs; report one line instead of a backtrace.
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        eprintln!(
            "kinedec: internal error (a bug, please report it): {}",
            one_line(&anyhow!("{info}"))
        );
    }));
}

/// What a path names, to tell whether two paths are one file: the device and inode of an
/// existing file (after following links), or, for a file not yet written, its canonical
/// directory and its name (links to it followed as far as they go).
#[derive(Debug, PartialEq, Eq)]
enum FileIdentity {
    Inode(u64, u64),
    Planned(PathBuf),
}

/// How many links [`identity`] follows from a path that does not exist yet.
const MAX_LINKS: usize = 40;

fn identity(path: &Path) -> Option<FileIdentity> {
    use std::os::unix::fs::MetadataExt;
    if let Ok(meta) = std::fs::metadata(path) {
        return Some(FileIdentity::Inode(meta.dev(), meta.ino()));
    }
    // Not there (or a dangling link): resolve the links by hand, then the directory.
    let mut at = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::read_link(&at) {
            Ok(target) => {
                at = match at.parent() {
                    Some(dir) => dir.join(target),
                    None => target,
                }
            }
            Err(_) => break,
        }
    }
    let name = at.file_name()?.to_owned();
    let dir = match at.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let dir = std::fs::canonicalize(dir).ok()?;
    Some(FileIdentity::Planned(dir.join(name)))
}

/// Whether `a` and `b` name the same file, whatever the spelling (links, `./`, relative or
/// absolute paths, hard links); a path naming nothing that can be written is the same as no
/// other.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (identity(a), identity(b)) {
        (Some(x), Some(y)) => x == y,
        _ => false,
    }
}

/// Refuses a file kinedec writes (`written`: the option and the path) that is the same file as
/// one it reads or writes besides (`others`): writing a model over the record of a campaign, or
/// appending movements to a model file, would destroy it.
pub fn refuse_same_file(written: (&str, &Path), others: &[(&str, &Path)]) -> Result<()> {
    let (option, path) = written;
    if path == Path::new("-") {
        return Ok(());
    }
    if let Some((other, other_path)) = others.iter().find(|(_, p)| same_file(path, p)) {
        bail!(
            "{option} {} is the same file as {other} {}: kinedec would overwrite it; give \
             another file",
            path.display(),
            other_path.display()
        );
    }
    Ok(())
}
