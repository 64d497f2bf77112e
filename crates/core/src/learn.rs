//! Offline learning: Algorithms 1 and 2 generalised to `d` blocks (docs/THEORY.md §2, §4), the
//! per-sample-prefix variant for constrained workspaces, and the alternative decomposition.

use fnv::FnvHashMap;

use kinedec_lie::{Se3, Vec12};
use kinedec_robot::Robot;
use rand::{Rng, RngExt};

use crate::blocks::{check_inside, check_ranges, middle};
use crate::decomposed::{DecomposedParts, DecompositionKind};
use crate::memory::vecs_bytes;
use crate::model::{LearnerSpec, PoseModel};
use crate::project::{OutputProjection, to_pose};
use crate::refine::{RefineOptions, refine};
use crate::{Blocks, CoreError, Decomposed, MemoryBudget, Result};

/// Moves a robot and remembers what it saw during one learning run.
///
/// Joint vectors that are bit-for-bit equal to an earlier one reuse its observation instead of
/// moving again (e.g. Algorithm 2's reference movement `(ζ̂, µ̃)` is one of Algorithm 1's samples
/// when `ζ̂` is a grid node), so [`Observer::movements`] — the robot's own movement counter
/// delta — is the number of real samples spent.
pub struct Observer<'a, R: Robot + ?Sized> {
    robot: &'a mut R,
    /// Joint-vector bits → index into `seen`. FNV, not std's SipHash: the keys are our own
    /// joint vectors (no untrusted input to defend against), and SipHash took about 3 % of the
    /// CPU of the larger studies of a full reproduce (perf).
    cache: FnvHashMap<Vec<u64>, usize>,
    /// Every movement and its observation, in the order they were made (repeats included).
    seen: Vec<(Vec<f64>, Se3)>,
    /// Joint-vector bits → every observation made there (for [`Observer::observe_mean`]).
    repeats: FnvHashMap<Vec<u64>, Vec<Se3>>,
    start: usize,
}

impl<'a, R: Robot + ?Sized> Observer<'a, R> {
    /// Starts observing `robot` (the movement count starts at zero here).
    pub fn new(robot: &'a mut R) -> Self {
        let start = robot.movements();
        Self {
            robot,
            cache: FnvHashMap::default(),
            seen: Vec::new(),
            repeats: FnvHashMap::default(),
            start,
        }
    }

    /// The end-effector pose at `q`: moves the robot unless `q` was visited before.
    pub fn observe(&mut self, q: &[f64]) -> Result<Se3> {
        let key: Vec<u64> = q.iter().map(|v| v.to_bits()).collect();
        if let Some(&i) = self.cache.get(&key) {
            return Ok(self.seen[i].1);
        }
        let pose = self.robot.move_and_observe(q)?;
        self.cache.insert(key, self.seen.len());
        self.seen.push((q.to_vec(), pose));
        Ok(pose)
    }

    /// The mean on SE(3) ([`Se3::mean`]) of `count` observations at `q`: the first is
    /// [`Observer::observe`]'s, the robot moves to `q` again for the others unless earlier calls
    /// made them. Averaging `count` noisy observations divides their noise by `√count`.
    pub fn observe_mean(&mut self, q: &[f64], count: usize) -> Result<Se3> {
        let first = self.observe(q)?;
        if count <= 1 {
            return Ok(first);
        }
        let key: Vec<u64> = q.iter().map(|v| v.to_bits()).collect();
        let mut have = self.repeats.get(&key).map_or(0, Vec::len);
        while 1 + have < count {
            let pose = self.robot.move_and_observe(q)?;
            self.seen.push((q.to_vec(), pose));
            self.repeats.entry(key.clone()).or_default().push(pose);
            have += 1;
        }
        let mut poses = vec![first];
        poses.extend_from_slice(&self.repeats[&key][..count - 1]);
        Ok(Se3::mean(&poses)?)
    }

    /// Every joint vector visited and the pose observed there, in movement order, repeated
    /// observations included (the data of [`crate::refine`]).
    pub fn observations(&self) -> &[(Vec<f64>, Se3)] {
        &self.seen
    }

    /// Real movements made since [`Observer::new`].
    pub fn movements(&self) -> usize {
        self.robot.movements().saturating_sub(self.start)
    }

    /// The robot's joint count.
    pub fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// The robot's joint limits.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        self.robot.limits()
    }
}

/// Where the joints before a block stand while that block is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum PrefixMode {
    /// The fixed prefix `θ̂` (Algorithm 2): one reference movement per block, target
    /// `K(θ̂_<j, θ̃_Bj, θ̃_>j)⁻¹ · K(θ̂_<j, θ_Bj, θ̃_>j)`.
    #[default]
    Fixed,
    /// A different, uniformly random prefix per sample (constrained workspaces): target
    /// `(N1·…·N_{j−1})(ζ_i)⁻¹ · K(ζ_i, θ_Bj, θ̃_>j)` from the blocks already learned; one
    /// movement per sample, no reference movement. For the alternative decomposition the
    /// random part is the suffix.
    PerSample,
}

/// Options of [`learn`]. Build with [`LearnOptions::new`] and the builder methods.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct LearnOptions {
    /// The split of the joints.
    pub blocks: Blocks,
    /// Joint ranges to learn on (default: the robot's limits, which must then be finite).
    pub ranges: Option<Vec<(f64, f64)>>,
    /// Reference `θ̃` (default: the middle of the ranges).
    pub reference: Option<Vec<f64>>,
    /// Prefix `θ̂` (default: the reference). For the alternative decomposition: the fixed
    /// suffix `µ̂`.
    pub prefix: Option<Vec<f64>>,
    /// Projection of block outputs in the learned model (learning itself uses exact poses).
    pub projection: OutputProjection,
    /// Which decomposition to learn.
    pub decomposition: DecompositionKind,
    /// Fixed or per-sample prefix.
    pub prefix_mode: PrefixMode,
    /// The memory a run may allocate (default: what the machine has available); checked
    /// against every block's [`LearnerSpec::training_size`] before the robot moves.
    pub memory: MemoryBudget,
    /// After the block-wise fit, refine all blocks jointly over every movement
    /// ([`crate::refine`], docs/THEORY.md §11); `None` (the default): no refinement.
    pub refine: Option<RefineOptions>,
    /// With [`PrefixMode::Fixed`]: observations averaged on SE(3) for each reference movement
    /// (default 1, Algorithm 2's single one; docs/THEORY.md §11).
    pub reference_observations: usize,
}

impl LearnOptions {
    /// Defaults for the given split: robot limits, references at the middle, Gram–Schmidt,
    /// forward decomposition, fixed prefix.
    pub fn new(blocks: Blocks) -> Self {
        Self {
            blocks,
            ranges: None,
            reference: None,
            prefix: None,
            projection: OutputProjection::GramSchmidt,
            decomposition: DecompositionKind::Forward,
            prefix_mode: PrefixMode::Fixed,
            memory: MemoryBudget::available(),
            refine: None,
            reference_observations: 1,
        }
    }
    /// Averages `count` observations for each reference movement of the fixed prefix.
    pub fn reference_observations(mut self, count: usize) -> Self {
        self.reference_observations = count;
        self
    }
    /// Refines the learned blocks jointly over all movements ([`crate::refine`]).
    pub fn refine(mut self, refine: RefineOptions) -> Self {
        self.refine = Some(refine);
        self
    }
    /// Sets the memory budget (e.g. `MemoryBudget::new(bytes)` from `--max-memory`).
    pub fn max_memory(mut self, memory: MemoryBudget) -> Self {
        self.memory = memory;
        self
    }
    /// Sets explicit joint ranges.
    pub fn ranges(mut self, ranges: Vec<(f64, f64)>) -> Self {
        self.ranges = Some(ranges);
        self
    }
    /// Sets the reference `θ̃`.
    pub fn reference(mut self, reference: Vec<f64>) -> Self {
        self.reference = Some(reference);
        self
    }
    /// Sets the prefix `θ̂`.
    pub fn prefix(mut self, prefix: Vec<f64>) -> Self {
        self.prefix = Some(prefix);
        self
    }
    /// Sets the projection of block outputs.
    pub fn projection(mut self, projection: OutputProjection) -> Self {
        self.projection = projection;
        self
    }
    /// Sets the decomposition.
    pub fn decomposition(mut self, decomposition: DecompositionKind) -> Self {
        self.decomposition = decomposition;
        self
    }
    /// Sets the prefix mode.
    pub fn prefix_mode(mut self, prefix_mode: PrefixMode) -> Self {
        self.prefix_mode = prefix_mode;
        self
    }
}

/// The validated ranges, reference and prefix of a learning run.
struct Setup {
    ranges: Vec<(f64, f64)>,
    reference: Vec<f64>,
    prefix: Vec<f64>,
}

fn setup(robot_dof: usize, limits: Vec<(f64, f64)>, o: &LearnOptions) -> Result<Setup> {
    o.blocks.check_dof(robot_dof)?;
    let ranges = o.ranges.clone().unwrap_or(limits);
    if ranges.len() != robot_dof {
        return Err(CoreError::WrongLength {
            what: "ranges".into(),
            got: ranges.len(),
            expected: robot_dof,
        });
    }
    check_ranges(&ranges)?;
    let reference = o.reference.clone().unwrap_or_else(|| middle(&ranges));
    check_inside("reference", &reference, &ranges)?;
    let prefix = o.prefix.clone().unwrap_or_else(|| reference.clone());
    check_inside("prefix", &prefix, &ranges)?;
    Ok(Setup {
        ranges,
        reference,
        prefix,
    })
}

/// Uniform random values inside `ranges`.
pub fn uniform_in(ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Vec<f64> {
    ranges
        .iter()
        .map(|&(a, b)| if b > a { rng.random_range(a..=b) } else { a })
        .collect()
}

/// The product of the projected outputs of `models` (blocks `first..`) at the joint values `q`
/// (the concatenation of those blocks' joints).
fn compose_models<M: PoseModel>(
    models: &[&M],
    sizes: &[usize],
    q: &[f64],
    projection: OutputProjection,
    first: usize,
) -> Result<Se3> {
    let mut acc = Se3::identity();
    let mut at = 0;
    for (i, (m, &k)) in models.iter().zip(sizes).enumerate() {
        let v = m
            .predict_raw(&q[at..at + k])
            .map_err(|e| e.in_block(first + i))?;
        acc = acc * to_pose(&v, projection.pose_projection()).map_err(|e| e.in_block(first + i))?;
        at += k;
    }
    Ok(acc)
}

/// Refuses a run whose blocks together need more than `budget` (before anything is allocated
/// or moved): per training sample its input and target and the observer's cached observation,
/// plus what each learner reports for its fit and model. Learners that do not know their size
/// ([`LearnerSpec::training_size`] = `None`) count nothing.
fn check_memory<S: LearnerSpec>(
    specs: &[S],
    ranges: &[(f64, f64)],
    blocks: &Blocks,
    budget: &MemoryBudget,
) -> Result<()> {
    let n = ranges.len() as u128;
    let mut total: u128 = 0;
    let mut largest: Option<(u128, usize, String)> = None;
    for (j, r) in blocks.ranges().into_iter().enumerate() {
        let spec = if specs.len() == 1 {
            &specs[0]
        } else {
            &specs[j]
        };
        let Some(size) = spec
            .training_size(&ranges[r.clone()])
            .map_err(|e| e.in_block(j))?
        else {
            continue;
        };
        let per_sample = vecs_bytes(1, r.len() as u128) // the input
            + 96 // the target
            + vecs_bytes(1, n) // the observer's key
            + std::mem::size_of::<Se3>() as u128
            + 16; // hash table slot
        let block = size
            .samples
            .saturating_mul(per_sample)
            .saturating_add(size.learner_bytes);
        total = total.saturating_add(block);
        if largest.as_ref().is_none_or(|(b, _, _)| block > *b) {
            largest = Some((block, j, size.what));
        }
    }
    match largest {
        Some((_, j, what)) => budget.check(
            &format!(
                "learning {} blocks (the largest, block {}: {what})",
                blocks.len(),
                j + 1
            ),
            total,
        ),
        None => Ok(()),
    }
}

/// Learns a decomposed model of `robot` (Algorithms 1 and 2 for `d` blocks, docs/THEORY.md §2).
///
/// `specs` holds one learner per block, or a single one used for every block. Per block the
/// learner chooses its training inputs; the robot is moved to
/// - block 1: `(θ_B1, θ̃_rest)`, target `K` itself (Algorithm 1);
/// - block `j ≥ 2`: one reference movement `(θ̂_<j, θ̃_≥j)` and then `(θ̂_<j, θ_Bj, θ̃_>j)`,
///   target `K(θ̂_<j, θ̃_≥j)⁻¹·K(θ̂_<j, θ_Bj, θ̃_>j)` (Algorithm 2), or with
///   [`PrefixMode::PerSample`] a random prefix per sample and the learned earlier blocks.
///
/// With [`DecompositionKind::Alternative`] the roles are mirrored (`K = L2(ζ)·L1(µ)`, docs/THEORY.md §2):
/// the last block is learned at `(θ̃_<d, θ_Bd)`; block `j < d` at `(θ̃_<j, θ_Bj, θ̂_>j)` times the
/// inverse of the reference movement `(θ̃_≤j, θ̂_>j)`.
///
/// Only end-effector poses are observed. Repeated joint vectors reuse their observation
/// ([`Observer`]), and the model's [`Decomposed::samples`] is the number of real movements.
pub fn learn<S: LearnerSpec, R: Robot + ?Sized>(
    robot: &mut R,
    specs: &[S],
    options: &LearnOptions,
    rng: &mut dyn Rng,
) -> Result<Decomposed<S::Model>> {
    let mut obs = Observer::new(robot);
    learn_with(&mut obs, specs, options, rng)
}

/// [`learn`] through an existing [`Observer`] (observations are shared with earlier runs on
/// the same observer; the sample count is the observer's movements when this call ends).
pub fn learn_with<S: LearnerSpec, R: Robot + ?Sized>(
    obs: &mut Observer<'_, R>,
    specs: &[S],
    options: &LearnOptions,
    rng: &mut dyn Rng,
) -> Result<Decomposed<S::Model>> {
    let n = obs.dof();
    let s = setup(n, obs.limits(), options)?;
    let blocks = &options.blocks;
    let d = blocks.len();
    if specs.len() != 1 && specs.len() != d {
        return Err(CoreError::InvalidParameter(format!(
            "{} learner specs for {d} blocks (give one per block, or one for all)",
            specs.len()
        )));
    }
    let order: Vec<usize> = match options.decomposition {
        DecompositionKind::Forward => (0..d).collect(),
        DecompositionKind::Alternative => (0..d).rev().collect(),
    };
    if options.reference_observations == 0 {
        return Err(CoreError::InvalidParameter(
            "reference observations: give at least 1 per reference movement".into(),
        ));
    }
    check_memory(specs, &s.ranges, blocks, &options.memory)?;
    let mut models: Vec<Option<S::Model>> = (0..d).map(|_| None).collect();
    for (step, &j) in order.iter().enumerate() {
        let spec = if specs.len() == 1 {
            &specs[0]
        } else {
            &specs[j]
        };
        let r = blocks.range(j);
        let block_ranges = &s.ranges[r.clone()];
        let inputs = spec
            .training_inputs(block_ranges, rng)
            .map_err(|e| e.in_block(j))?;
        if inputs.is_empty() {
            return Err(CoreError::InvalidParameter(format!(
                "the learner of block {} asked for no training inputs",
                j + 1
            )));
        }
        for (i, x) in inputs.iter().enumerate() {
            check_inside(
                &format!(
                    "training input {i} of block {} (joint index within the block)",
                    j + 1
                ),
                x,
                block_ranges,
            )?;
        }
        let first = step == 0;
        let mut targets: Vec<Vec12> = Vec::with_capacity(inputs.len());
        match (options.decomposition, first, options.prefix_mode) {
            (_, true, _) => {
                let mut q = s.reference.clone();
                for (i, x) in inputs.iter().enumerate() {
                    q[r.clone()].copy_from_slice(x);
                    let t = obs.observe(&q).map_err(|e| e.at_sample(i).in_block(j))?;
                    targets.push(t.to_vec12());
                }
            }
            (DecompositionKind::Forward, false, PrefixMode::Fixed) => {
                let mut base = s.reference.clone();
                base[..r.start].copy_from_slice(&s.prefix[..r.start]);
                let a = obs
                    .observe_mean(&base, options.reference_observations)
                    .map_err(|e| e.in_block(j))?
                    .inverse();
                let mut q = base.clone();
                for (i, x) in inputs.iter().enumerate() {
                    q[r.clone()].copy_from_slice(x);
                    let t = obs.observe(&q).map_err(|e| e.at_sample(i).in_block(j))?;
                    targets.push((a * t).to_vec12());
                }
            }
            (DecompositionKind::Alternative, false, PrefixMode::Fixed) => {
                let mut base = s.reference.clone();
                base[r.end..].copy_from_slice(&s.prefix[r.end..]);
                let a = obs
                    .observe_mean(&base, options.reference_observations)
                    .map_err(|e| e.in_block(j))?
                    .inverse();
                let mut q = base.clone();
                for (i, x) in inputs.iter().enumerate() {
                    q[r.clone()].copy_from_slice(x);
                    let t = obs.observe(&q).map_err(|e| e.at_sample(i).in_block(j))?;
                    targets.push((t * a).to_vec12());
                }
            }
            (DecompositionKind::Forward, false, _) => {
                let earlier: Vec<&S::Model> = models[..j].iter().flatten().collect();
                let mut q = s.reference.clone();
                for (i, x) in inputs.iter().enumerate() {
                    let zeta = uniform_in(&s.ranges[..r.start], rng);
                    q[..r.start].copy_from_slice(&zeta);
                    q[r.clone()].copy_from_slice(x);
                    let t = obs.observe(&q).map_err(|e| e.at_sample(i).in_block(j))?;
                    let np = compose_models(
                        &earlier,
                        &blocks.sizes()[..j],
                        &zeta,
                        options.projection,
                        0,
                    )
                    .map_err(|e| e.at_sample(i))?;
                    targets.push((np.inverse() * t).to_vec12());
                }
            }
            (DecompositionKind::Alternative, false, _) => {
                let later: Vec<&S::Model> = models[j + 1..].iter().flatten().collect();
                let mut q = s.reference.clone();
                for (i, x) in inputs.iter().enumerate() {
                    let mu = uniform_in(&s.ranges[r.end..], rng);
                    q[r.end..].copy_from_slice(&mu);
                    q[r.clone()].copy_from_slice(x);
                    let t = obs.observe(&q).map_err(|e| e.at_sample(i).in_block(j))?;
                    let ns = compose_models(
                        &later,
                        &blocks.sizes()[j + 1..],
                        &mu,
                        options.projection,
                        j + 1,
                    )
                    .map_err(|e| e.at_sample(i))?;
                    targets.push((t * ns.inverse()).to_vec12());
                }
            }
        }
        let model = spec
            .fit(block_ranges, &inputs, &targets, rng)
            .map_err(|e| e.in_block(j))?;
        if model.dof() != r.len() {
            return Err(CoreError::InvalidModel(format!(
                "the learner of block {} returned a model with {} inputs, the block has {}",
                j + 1,
                model.dof(),
                r.len()
            )));
        }
        models[j] = Some(model);
    }
    let models: Vec<S::Model> = models.into_iter().flatten().collect();
    let mut model = Decomposed::from_parts(DecomposedParts {
        blocks: blocks.clone(),
        ranges: s.ranges,
        reference: s.reference,
        prefix: s.prefix,
        projection: options.projection,
        decomposition: options.decomposition,
        models,
        samples: obs.movements(),
    })?;
    if let Some(r) = &options.refine {
        refine(&mut model, obs.observations(), r)?;
    }
    Ok(model)
}
