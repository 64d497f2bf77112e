//! [`LearnerChoice`] and [`block_specs`]: a learner named as people name it (`psom`,
//! `psom-chebyshev`, `psom-trig`, `gmm`, `gmm:K`) and the per-block specs it means for a robot
//! split into blocks, with per-joint node counts and the least-squares and random-sample
//! variants. One owner for the command line's `--learner/--nodes/--samples/--gmm-samples` and
//! the Python package's `learner=/nodes=/samples=/gmm_samples=`; messages name the options by
//! the caller's spelling ([`OptionNames`]).

use std::fmt;
use std::str::FromStr;

use kinedec_core::Blocks;

use crate::{AnySpec, AxisKind, GmmInputs, GmmSpec, LearnerError, PsomSamples, PsomSpec};

/// The learner families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum LearnerKind {
    /// PSOM on equidistant nodes (the paper's).
    Psom,
    /// PSOM on Chebyshev nodes (C-PSOM).
    PsomChebyshev,
    /// PSOM with the trigonometric basis on revolute joints (2 linear nodes on prismatic ones).
    PsomTrig,
    /// Gaussian mixture regression.
    Gmm,
}

impl LearnerKind {
    /// Every kind, in the order of the help texts.
    pub const ALL: [LearnerKind; 4] = [
        LearnerKind::Psom,
        LearnerKind::PsomChebyshev,
        LearnerKind::PsomTrig,
        LearnerKind::Gmm,
    ];

    /// The name people write: `psom`, `psom-chebyshev`, `psom-trig`, `gmm`.
    pub fn name(self) -> &'static str {
        match self {
            LearnerKind::Psom => "psom",
            LearnerKind::PsomChebyshev => "psom-chebyshev",
            LearnerKind::PsomTrig => "psom-trig",
            LearnerKind::Gmm => "gmm",
        }
    }
}

/// The hint of every message about a learner name.
pub const LEARNER_HINT: &str = "use psom, psom-chebyshev, psom-trig, gmm or gmm:K";

/// A learner as named: the family and, for `gmm:K`, the number of mixture components.
///
/// ```
/// use kinedec_learners::{LearnerChoice, LearnerKind};
/// let gmm: LearnerChoice = "gmm:40".parse()?;
/// assert_eq!((gmm.kind, gmm.components), (LearnerKind::Gmm, Some(40)));
/// assert_eq!(gmm.to_string(), "gmm:40");
/// assert!("psom:3".parse::<LearnerChoice>().is_err());
/// # Ok::<(), kinedec_learners::LearnerError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LearnerChoice {
    /// The family.
    pub kind: LearnerKind,
    /// `gmm:K`: the component count (default: a tenth of the block's samples, at least 1).
    pub components: Option<usize>,
}

impl LearnerChoice {
    /// Nodes per joint when none are given: 3 for `psom-trig` (exact on revolute joints), 5
    /// otherwise.
    pub fn default_nodes(&self) -> usize {
        if self.kind == LearnerKind::PsomTrig {
            3
        } else {
            5
        }
    }
}

impl fmt::Display for LearnerChoice {
    /// The spelling people give, e.g. `psom-trig` or `gmm:40`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.kind.name())?;
        match self.components {
            Some(k) => write!(f, ":{k}"),
            None => Ok(()),
        }
    }
}

impl FromStr for LearnerChoice {
    type Err = LearnerError;

    /// Parses a family name, with `:K` after `gmm`.
    fn from_str(text: &str) -> Result<Self, LearnerError> {
        let (name, components) = match text.split_once(':') {
            Some((name, k)) => (name, Some(k)),
            None => (text, None),
        };
        let kind = LearnerKind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| LearnerError::UnknownLearner {
                name: text.to_owned(),
            })?;
        let components = match components {
            None => None,
            Some(k) if kind == LearnerKind::Gmm => Some(
                k.parse::<usize>()
                    .ok()
                    .filter(|&k| k > 0)
                    .ok_or_else(|| LearnerError::BadComponentCount { text: k.to_owned() })?,
            ),
            Some(_) => return Err(LearnerError::ComponentsNotGmm),
        };
        Ok(Self { kind, components })
    }
}

/// How a caller spells the options in messages: `--nodes` on the command line, `nodes` in
/// Python.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OptionNames {
    /// Nodes per joint.
    pub nodes: &'static str,
    /// Least-squares PSOM samples per block.
    pub samples: &'static str,
    /// Random GMM samples per block.
    pub gmm_samples: &'static str,
}

/// The learner options besides the family: all optional, as on the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SpecOptions<'a> {
    /// Nodes per joint: one count for every joint or one per joint (default
    /// [`LearnerChoice::default_nodes`]).
    pub nodes: Option<&'a [usize]>,
    /// PSOM only: fit each block by least squares from this many random movements (at least
    /// the block's node count) instead of one movement per node.
    pub samples: Option<usize>,
    /// GMM only: this many random samples per block instead of grid data.
    pub gmm_samples: Option<usize>,
}

/// The per-block learner specs of `learner` with `options` on a robot whose joints rotate
/// where `rotary` is true (prismatic joints get 2 linear nodes under `psom-trig`), split by
/// `blocks`. Errors name the options as `names` spells them.
///
/// ```
/// use kinedec_core::Blocks;
/// use kinedec_learners::{AnySpec, OptionNames, SpecOptions, block_specs};
/// const NAMES: OptionNames =
///     OptionNames { nodes: "--nodes", samples: "--samples", gmm_samples: "--gmm-samples" };
/// let blocks = Blocks::from_sizes(&[2, 1])?;
/// let specs = block_specs(&"psom-trig".parse()?, &SpecOptions::default(), &[true, true, false],
///     &blocks, &NAMES)?;
/// let AnySpec::Psom(last) = &specs[1] else { unreachable!() };
/// assert_eq!(last.nodes, vec![2]); // a prismatic joint: 2 linear nodes
/// let e = block_specs(&"psom".parse()?, &SpecOptions { nodes: Some(&[5, 1, 5]), ..Default::default() },
///     &[true; 3], &blocks, &NAMES).unwrap_err();
/// assert!(e.to_string().starts_with("--nodes: joint 2 has 1 node(s)"), "{e}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn block_specs(
    learner: &LearnerChoice,
    options: &SpecOptions<'_>,
    rotary: &[bool],
    blocks: &Blocks,
    names: &OptionNames,
) -> Result<Vec<AnySpec>, LearnerError> {
    let n = rotary.len();
    let nodes = match options.nodes {
        None => vec![learner.default_nodes(); n],
        Some(&[q]) => vec![q; n],
        Some(q) if q.len() == n => q.to_vec(),
        Some(q) => {
            return Err(LearnerError::NodeCount {
                option: names.nodes,
                given: q.len(),
                dof: n,
            });
        }
    };
    if let Some(j) = nodes.iter().position(|&q| q < 2) {
        return Err(LearnerError::TooFewNodes {
            option: names.nodes,
            joint: j + 1,
            nodes: nodes[j],
        });
    }
    if blocks.dof() != n {
        return Err(LearnerError::InvalidSpec(format!(
            "blocks {:?} cover {} joints, the robot has {n}",
            blocks.sizes(),
            blocks.dof()
        )));
    }
    if options.gmm_samples.is_some() && learner.kind != LearnerKind::Gmm {
        return Err(LearnerError::GmmSamplesNotGmm {
            option: names.gmm_samples,
            instead: names.samples,
            learner: learner.to_string(),
        });
    }
    let specs = blocks
        .ranges()
        .into_iter()
        .map(|r| {
            let q = nodes[r.clone()].to_vec();
            Ok(match learner.kind {
                LearnerKind::Psom => PsomSpec::per_joint(q, vec![AxisKind::Equidistant]).into(),
                LearnerKind::PsomChebyshev => {
                    PsomSpec::per_joint(q, vec![AxisKind::Chebyshev]).into()
                }
                LearnerKind::PsomTrig => {
                    let (q, kinds): (Vec<usize>, Vec<AxisKind>) = q
                        .iter()
                        .zip(&rotary[r.clone()])
                        .map(|(&q, &rotates)| {
                            if rotates {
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
                        return Err(LearnerError::EvenTrigonometricNodes {
                            option: names.nodes,
                            joint: r.start + bad + 1,
                            nodes: q[bad],
                        });
                    }
                    PsomSpec::per_joint(q, kinds).into()
                }
                LearnerKind::Gmm => {
                    let count = options.gmm_samples.unwrap_or_else(|| q.iter().product());
                    let k = learner.components.unwrap_or((count / 10).max(1));
                    match options.gmm_samples {
                        Some(c) => GmmSpec::random(k, c),
                        None => {
                            let mut spec = GmmSpec::grid(k, 1);
                            spec.inputs = GmmInputs::Grid(q);
                            spec
                        }
                    }
                    .into()
                }
            })
        })
        .collect::<Result<Vec<AnySpec>, LearnerError>>()?;
    match options.samples {
        Some(samples) => least_squares(specs, samples, names),
        None => Ok(specs),
    }
}

/// Switches every PSOM spec to least squares from `samples` random movements per block;
/// errors for non-PSOM learners or a block with more nodes than `samples`.
fn least_squares(
    specs: Vec<AnySpec>,
    samples: usize,
    names: &OptionNames,
) -> Result<Vec<AnySpec>, LearnerError> {
    specs
        .into_iter()
        .enumerate()
        .map(|(j, spec)| match spec {
            AnySpec::Psom(p) => {
                let nodes: usize = p.nodes.iter().product();
                if nodes > samples {
                    return Err(LearnerError::TooFewSamples {
                        option: names.samples,
                        samples,
                        block: j + 1,
                        nodes,
                    });
                }
                Ok(AnySpec::Psom(p.least_squares(PsomSamples::Random(samples))))
            }
            _ => Err(LearnerError::SamplesNotPsom {
                option: names.samples,
                instead: names.gmm_samples,
            }),
        })
        .collect()
}
