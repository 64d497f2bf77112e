//! The built-in registrations: how a [`crate::LearnRequest`] becomes per-block specs for the
//! PSOM family (`psom`, `psom-chebyshev`, `psom-trig`), `gmm` / `gmm:K`, `local-psom`,
//! `fourier` (also named `hybrid`, which front ends fit on free observations), and the
//! `gauged` wrapper files hold after a change of reference. One function per learner; the
//! options a learner does not use are refused by it, naming them as the caller spells them.

use kinedec_core::Gauged;

use crate::{
    AnyModel, AnySpec, AxisKind, FourierJoint, FourierModel, FourierSpec, GmmInputs, GmmModel,
    GmmSpec, LearnedModel, LearnerError, LocalPsomModel, LocalPsomSpec, MAX_ORDER, PsomModel,
    PsomSamples, PsomSpec, Registration, SpecRequest,
};

impl LearnedModel for PsomModel {
    const KIND: &'static str = "psom";
}

impl LearnedModel for GmmModel {
    const KIND: &'static str = "gmm";
}

impl LearnedModel for LocalPsomModel {
    const KIND: &'static str = "local-psom";
}

impl LearnedModel for FourierModel {
    const KIND: &'static str = "fourier";
}

impl LearnedModel for Gauged<AnyModel> {
    const KIND: &'static str = "gauged";
}

/// The registrations every process starts with.
pub(crate) fn builtin() -> Vec<Registration> {
    vec![
        Registration::learner::<PsomSpec>(&["psom", "psom-chebyshev", "psom-trig"], psom_specs)
            .linear(),
        Registration::learner::<GmmSpec>(&["gmm"], gmm_specs).argument("a component count"),
        Registration::learner::<LocalPsomSpec>(&["local-psom"], local_psom_specs),
        Registration::model::<Gauged<AnyModel>>(),
        Registration::learner::<FourierSpec>(&["fourier", "hybrid"], fourier_specs).linear(),
    ]
}

/// Fourier blocks (`fourier`): harmonics up to `order` (default 1) on revolute joints, a
/// polynomial of that degree on prismatic ones, learned from their interpolation grid.
/// `hybrid` (a Fourier model started from a calibration of the nominal robot) exists for free
/// observations only, where the front end fits it.
fn fourier_specs(r: &SpecRequest<'_>) -> Result<Vec<AnySpec>, LearnerError> {
    if r.name == "hybrid" {
        return Err(LearnerError::BadRequest(format!(
            "{} hybrid fits free observations (a table of measured joints and poses or \
             positions) from a calibration of the nominal robot; for planned learning use \
             fourier",
            r.option("learner")
        )));
    }
    let grids = "psom, psom-chebyshev, psom-trig, local-psom or gmm";
    r.refuse("nodes", r.request.nodes.is_some(), grids)?;
    r.refuse("samples", r.request.samples.is_some(), grids)?;
    r.refuse("gmm_samples", r.request.gmm_samples.is_some(), "gmm")?;
    r.refuse("window", r.request.window.is_some(), "local-psom")?;
    let order = r.request.order.unwrap_or(1);
    if !(1..=MAX_ORDER).contains(&order) {
        return Err(LearnerError::BadRequest(format!(
            "{} {order}: give 1 to {MAX_ORDER}",
            r.option("order")
        )));
    }
    Ok(r.blocks
        .ranges()
        .into_iter()
        .map(|range| {
            let joints = r.robot.rotary[range]
                .iter()
                .map(|&rotates| {
                    if rotates {
                        FourierJoint::Revolute
                    } else {
                        FourierJoint::Prismatic
                    }
                })
                .collect();
            FourierSpec::new(order)
                .with_degree(order)
                .with_joints(joints)
                .into()
        })
        .collect())
}

/// The PSOM grid of every block: equidistant (`psom`), Chebyshev (`psom-chebyshev`) or
/// trigonometric on revolute joints with 2 linear nodes on prismatic ones (`psom-trig`).
fn psom_grids(r: &SpecRequest<'_>) -> Result<Vec<PsomSpec>, LearnerError> {
    r.refuse("window", r.request.window.is_some(), "local-psom")?;
    if r.request.gmm_samples.is_some() {
        return Err(LearnerError::GmmSamplesNotGmm {
            option: r.option("gmm_samples"),
            instead: r.option("samples"),
            learner: r.request.learner.clone(),
        });
    }
    let trig = r.name == "psom-trig";
    let nodes = r.nodes(if trig { 3 } else { 5 })?;
    let grids = r
        .blocks
        .ranges()
        .into_iter()
        .map(|range| {
            let q = nodes[range.clone()].to_vec();
            Ok(match r.name {
                "psom-chebyshev" => PsomSpec::per_joint(q, vec![AxisKind::Chebyshev]),
                "psom-trig" => {
                    let (q, kinds): (Vec<usize>, Vec<AxisKind>) = q
                        .iter()
                        .zip(&r.robot.rotary[range.clone()])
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
                            option: r.option("nodes"),
                            joint: range.start + bad + 1,
                            nodes: q[bad],
                        });
                    }
                    PsomSpec::per_joint(q, kinds)
                }
                _ => PsomSpec::per_joint(q, vec![AxisKind::Equidistant]),
            })
        })
        .collect::<Result<Vec<_>, LearnerError>>()?;
    match r.request.samples {
        None => Ok(grids),
        Some(samples) => grids
            .into_iter()
            .enumerate()
            .map(|(j, spec)| least_squares(r, spec, samples, j))
            .collect(),
    }
}

/// `spec` (of 0-based `block`) trained by least squares from `samples` random movements (at
/// least one per node).
fn least_squares(
    r: &SpecRequest<'_>,
    spec: PsomSpec,
    samples: usize,
    block: usize,
) -> Result<PsomSpec, LearnerError> {
    let nodes: usize = spec.nodes.iter().product();
    if nodes > samples {
        return Err(LearnerError::TooFewSamples {
            option: r.option("samples"),
            samples,
            block: block + 1,
            nodes,
        });
    }
    Ok(spec.least_squares(PsomSamples::Random(samples)))
}

fn psom_specs(r: &SpecRequest<'_>) -> Result<Vec<AnySpec>, LearnerError> {
    Ok(psom_grids(r)?.into_iter().map(AnySpec::from).collect())
}

fn local_psom_specs(r: &SpecRequest<'_>) -> Result<Vec<AnySpec>, LearnerError> {
    let window = r.request.window.unwrap_or(4);
    let grids = psom_grids(&SpecRequest {
        request: &crate::LearnRequest {
            window: None,
            ..r.request.clone()
        },
        ..*r
    })?;
    grids
        .into_iter()
        .map(|grid| {
            LocalPsomSpec::new(grid, window)
                .map(AnySpec::from)
                .map_err(|_| LearnerError::BadValue {
                    option: r.option("window"),
                    message: format!(
                        "{window} nodes per axis; give at least 1 (even keeps the map continuous)"
                    ),
                })
        })
        .collect()
}

fn gmm_specs(r: &SpecRequest<'_>) -> Result<Vec<AnySpec>, LearnerError> {
    r.refuse("window", r.request.window.is_some(), "local-psom")?;
    let components = r
        .argument
        .map(|k| {
            k.parse::<usize>()
                .ok()
                .filter(|&k| k > 0)
                .ok_or_else(|| LearnerError::BadValue {
                    option: r.option("learner"),
                    message: format!("the component count {k:?} is not a positive number"),
                })
        })
        .transpose()?;
    if r.request.samples.is_some() {
        return Err(LearnerError::SamplesNotPsom {
            option: r.option("samples"),
            instead: r.option("gmm_samples"),
        });
    }
    let nodes = r.nodes(5)?;
    Ok(r.blocks
        .ranges()
        .into_iter()
        .map(|range| {
            let q = nodes[range].to_vec();
            let count = r.request.gmm_samples.unwrap_or_else(|| q.iter().product());
            let k = components.unwrap_or((count / 10).max(1));
            match r.request.gmm_samples {
                Some(c) => GmmSpec::random(k, c),
                None => {
                    let mut spec = GmmSpec::grid(k, 1);
                    spec.inputs = GmmInputs::Grid(q);
                    spec
                }
            }
            .into()
        })
        .collect())
}
