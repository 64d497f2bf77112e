//! The learners the studies plug into the core, from `kinedec-learners`: grid learners (PSOM,
//! C-PSOM, trigonometric basis) and Gaussian mixtures, built from a study's configuration.

use kinedec_learners::{AxisKind, GmmComponents, GmmInputs, GmmSpec, PsomSamples, PsomSpec};

use crate::config::{EmSettings, GridBasis};
use crate::grid::Grid;

/// The PSOM spec of one block: a grid learner with `basis` and the node counts of `grid`.
pub fn grid_spec(basis: GridBasis, grid: &Grid) -> PsomSpec {
    let kind = match basis {
        GridBasis::Equidistant => AxisKind::Equidistant,
        GridBasis::Chebyshev => AxisKind::Chebyshev,
        GridBasis::Trigonometric => AxisKind::Trigonometric,
    };
    PsomSpec::per_joint(grid.nodes().to_vec(), vec![kind])
}

/// `spec` trained by least squares from `samples` uniformly random movements instead of one
/// movement per node (docs/THEORY.md §8).
pub fn least_squares_spec(spec: PsomSpec, samples: usize) -> PsomSpec {
    spec.least_squares(PsomSamples::Random(samples))
}

/// Where one block's GMM takes its training inputs.
#[derive(Debug, Clone, PartialEq)]
pub enum Inputs {
    /// On a grid with these node counts.
    Grid(Grid),
    /// This many uniform random inputs.
    Random(usize),
}

impl Inputs {
    /// Training samples of the block.
    pub fn samples(&self) -> usize {
        match self {
            Inputs::Grid(g) => g.size(),
            Inputs::Random(n) => *n,
        }
    }
}

/// A GMM with `components` full-covariance components fitted on `inputs` with `em`.
pub fn gmm_spec(inputs: &Inputs, components: usize, em: &EmSettings) -> GmmSpec {
    let mut spec = match inputs {
        Inputs::Grid(g) => {
            GmmSpec::random(components, 0).with_inputs(GmmInputs::Grid(g.nodes().to_vec()))
        }
        Inputs::Random(n) => GmmSpec::random(components, *n),
    };
    spec.components = GmmComponents::Fixed(components);
    spec.n_init = em.n_init;
    spec.reg_covar = em.reg_covar;
    spec
}
