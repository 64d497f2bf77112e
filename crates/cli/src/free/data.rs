//! Free observations as the command line reads them: a measurement table through a column
//! mapping (`--mapping`, or the plain CSV form without one) or a record file, into the core's
//! [`FreeObservations`] with each sample's file line kept for messages, and the checks made
//! before any fit: conflicting duplicate rows.

use std::collections::HashMap;
use std::path::Path;

use anyhow::{Context, Result, bail};
use kinedec_core::FreeObservations;
use kinedec_driver::Observations;
use kinedec_driver::campaign::{Campaign, Mapping, Measurement, ReadOptions};
use kinedec_lie::{Se3, Vector3};

/// Joint values closer than this (rad or m) are the same configuration for the duplicate
/// check: far below any encoder's resolution, far above rounding in a CSV.
const SAME_JOINTS: f64 = 1e-9;

/// What each sample measured, in file order, before it becomes [`FreeObservations`].
#[derive(Debug, Clone)]
pub enum Measured {
    /// Full poses (tracker frame).
    Poses(Vec<Se3>),
    /// One or more reflector positions per sample (tracker frame, metres).
    Points(Vec<Vec<Vector3<f64>>>),
}

/// Free observations read from a file, with what messages and weights need.
#[derive(Debug, Clone)]
pub struct FreeData {
    /// The file, for messages.
    pub source: String,
    /// Joint vectors, file order.
    pub joints: Vec<Vec<f64>>,
    /// What was measured.
    pub measured: Measured,
    /// Each sample's line in the file (from 1).
    pub lines: Vec<usize>,
    /// Per sample, per point and axis: the stated standard deviations of the positions (m),
    /// when the table has them.
    pub position_sigmas: Option<Vec<Vec<Vector3<f64>>>>,
    /// How the table was read (the campaign reader's resolved format), for the JSON output.
    pub format: Option<serde_json::Value>,
}

/// How far [`is_record_file`] looks for the first non-blank byte.
const HEAD_BYTES: u64 = 64 * 1024;

/// Whether `path` is a record file (JSON lines: its first non-blank byte is `{`) rather than
/// a table; only the file's first [`HEAD_BYTES`] are read.
pub fn is_record_file(path: &Path) -> Result<bool> {
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(HEAD_BYTES).read_to_end(&mut head))
        .with_context(|| format!("cannot read {}", path.display()))?;
    Ok(head.iter().find(|c| !c.is_ascii_whitespace()) == Some(&b'{'))
}

/// Whether the table `path` (the plain CSV form) names a rotation in its header (`qw` or
/// `r11`): a table of poses that the record loader reads too. Only the file's first
/// [`HEAD_BYTES`] are read.
pub fn table_has_rotation(path: &Path) -> Result<bool> {
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(HEAD_BYTES).read_to_end(&mut head))
        .with_context(|| format!("cannot read {}", path.display()))?;
    let text = String::from_utf8_lossy(&head);
    let header = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    Ok(header
        .split([',', ';', '\t'])
        .map(|c| c.trim().trim_start_matches('\u{feff}'))
        .any(|c| c == "qw" || c == "r11"))
}

impl FreeData {
    /// Reads `path`: a record file (JSON lines, first character `{`) or a table through
    /// `mapping` (the plain CSV form when `None`). With `positions_only`, measured poses are
    /// reduced to their positions.
    pub fn read(path: &Path, mapping: Option<&Path>, positions_only: bool) -> Result<Self> {
        let source = path.display().to_string();
        let mut data = if is_record_file(path)? {
            if mapping.is_some() {
                bail!("--mapping is for tables; {source} is a record file (JSON lines)");
            }
            let obs = Observations::load(path)?;
            let lines = (0..obs.len())
                .map(|i| obs.line_of(i).unwrap_or(i + 1))
                .collect();
            FreeData {
                source,
                joints: obs.rows().iter().map(|o| o.joints.clone()).collect(),
                measured: Measured::Poses(obs.rows().iter().map(|o| o.pose).collect()),
                lines,
                position_sigmas: None,
                format: None,
            }
        } else {
            let mapping = match mapping {
                Some(m) => Mapping::load(m)?,
                None => Mapping::plain(),
            };
            let campaign = Campaign::load(path, &mapping, ReadOptions::default())?;
            Self::from_campaign(campaign)?
        };
        if positions_only && let Measured::Poses(poses) = &data.measured {
            data.measured = Measured::Points(
                poses
                    .iter()
                    .map(|p| vec![*p.translation()])
                    .collect::<Vec<_>>(),
            );
        }
        Ok(data)
    }

    fn from_campaign(c: Campaign) -> Result<Self> {
        let source = c.path.display().to_string();
        let format = serde_json::to_value(&c.format).ok();
        let mut joints = Vec::with_capacity(c.rows.len());
        let mut lines = Vec::with_capacity(c.rows.len());
        let mut poses = Vec::new();
        let mut points = Vec::new();
        let mut sigmas = Vec::new();
        for row in c.rows {
            joints.push(row.joints);
            lines.push(row.line);
            match row.measurement {
                Measurement::Pose(p) => poses.push(p),
                Measurement::Points(p) => points.push(p),
            }
            if let Some(s) = row.sigmas
                && !s.position.is_empty()
            {
                sigmas.push(s.position);
            }
        }
        let measured = if poses.is_empty() {
            Measured::Points(points)
        } else if points.is_empty() {
            Measured::Poses(poses)
        } else {
            bail!("{source}: some rows are poses and some positions only");
        };
        let position_sigmas = (sigmas.len() == joints.len()).then_some(sigmas);
        Ok(FreeData {
            source,
            joints,
            measured,
            lines,
            position_sigmas,
            format,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Joints per sample.
    pub fn dof(&self) -> usize {
        self.joints.first().map_or(0, Vec::len)
    }

    /// Whether the samples are positions only.
    pub fn positions_only(&self) -> bool {
        matches!(self.measured, Measured::Points(_))
    }

    /// Reflectors per sample (1 for poses).
    pub fn reflectors(&self) -> usize {
        match &self.measured {
            Measured::Poses(_) => 1,
            Measured::Points(p) => p.first().map_or(1, Vec::len),
        }
    }

    /// The measured positions per sample (a pose's translation for pose data).
    pub fn points(&self) -> Vec<Vec<Vector3<f64>>> {
        match &self.measured {
            Measured::Poses(p) => p.iter().map(|t| vec![*t.translation()]).collect(),
            Measured::Points(p) => p.clone(),
        }
    }

    /// One standard deviation per sample (m): the root mean square of its stated position
    /// standard deviations over points and axes.
    pub fn sample_sigmas(&self) -> Option<Vec<f64>> {
        self.position_sigmas.as_ref().map(|s| {
            s.iter()
                .map(|p| {
                    let sq: f64 = p.iter().map(Vector3::norm_squared).sum();
                    (sq / (3 * p.len().max(1)) as f64).sqrt()
                })
                .collect()
        })
    }

    /// The samples at `indices` as the core's free observations, weighted by their stated
    /// standard deviations when `weighted`.
    pub fn observations(&self, indices: &[usize], weighted: bool) -> Result<FreeObservations> {
        let joints: Vec<Vec<f64>> = indices.iter().map(|&i| self.joints[i].clone()).collect();
        let obs = match &self.measured {
            Measured::Poses(p) => {
                FreeObservations::poses(joints, indices.iter().map(|&i| p[i]).collect())
            }
            Measured::Points(p) => {
                FreeObservations::positions(joints, indices.iter().map(|&i| p[i].clone()).collect())
            }
        }
        .with_context(|| self.source.clone())?;
        if !weighted {
            return Ok(obs);
        }
        let Some(s) = self.sample_sigmas() else {
            bail!(
                "--use-sigmas: {} has no standard-deviation columns (std_x, std_y, std_z, or \
                 the mapping's \"std\")",
                self.source
            );
        };
        Ok(obs.with_sigmas(indices.iter().map(|&i| s[i]).collect())?)
    }

    /// Refuses rows that are the same configuration (joints within 1e-9) but disagree in the
    /// measured position by more than `tolerance` metres (or, for poses, in the orientation by
    /// more than `angle` radians): a measurement mixed up, not noise. With stated standard
    /// deviations the position tolerance is at least five times the pair's combined one.
    pub fn check_duplicates(&self, tolerance: f64, angle: f64) -> Result<()> {
        let key = |q: &[f64]| -> Vec<i64> {
            q.iter().map(|x| (x / SAME_JOINTS).round() as i64).collect()
        };
        let mut first: HashMap<Vec<i64>, usize> = HashMap::with_capacity(self.len());
        let points = self.points();
        let sigmas = self.sample_sigmas();
        for i in 0..self.len() {
            let Some(&j) = first.get(&key(&self.joints[i])) else {
                first.insert(key(&self.joints[i]), i);
                continue;
            };
            let stated = sigmas.as_ref().map_or(0.0, |s| {
                5.0 * (s[i] * s[i] + s[j] * s[j]).sqrt() * 3f64.sqrt()
            });
            let allowed = tolerance.max(stated);
            let apart = points[i]
                .iter()
                .zip(&points[j])
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            let turned = match &self.measured {
                Measured::Poses(p) => p[i].rotation_angle(&p[j]),
                Measured::Points(_) => 0.0,
            };
            if apart > allowed || turned > angle {
                bail!(
                    "{}: lines {} and {} have the same joints but measured poses {:.3} mm and \
                     {:.3}° apart (more than the {:.3} mm / {:.3}° a repeated measurement may \
                     differ by; see --duplicate-tolerance)",
                    self.source,
                    self.lines[j],
                    self.lines[i],
                    apart * 1e3,
                    turned.to_degrees(),
                    allowed * 1e3,
                    angle.to_degrees()
                );
            }
        }
        Ok(())
    }
}
