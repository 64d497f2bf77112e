//! The learners the harness plugs into the core, from `kinedec-learners`: grid learners (PSOM,
//! C-PSOM, trigonometric basis) and Gaussian mixtures.

use kinedec_learners::{GmmComponents, GmmInputs, GmmSpec, PsomSamples, PsomSpec};
use kinedec_psom::AxisKind;

use crate::Error;
use crate::config::{EmSettings, GridBasis};
use crate::gmm_study::{GmmMaker, Inputs};
use crate::grid::Grid;
use crate::offline::SpecMaker;

/// Makes PSOM learner specs (one grid per block) for the harness.
#[derive(Debug, Clone, Copy, Default)]
pub struct GridSpecs;

impl SpecMaker for GridSpecs {
    type Spec = PsomSpec;
    fn grid(&self, _id: &str, basis: GridBasis, grid: &Grid) -> Result<PsomSpec, Error> {
        let kind = match basis {
            GridBasis::Equidistant => AxisKind::Equidistant,
            GridBasis::Chebyshev => AxisKind::Chebyshev,
            GridBasis::Trigonometric => AxisKind::Trigonometric,
        };
        Ok(PsomSpec::per_joint(grid.nodes().to_vec(), vec![kind]))
    }
    fn least_squares(&self, _id: &str, spec: PsomSpec, samples: usize) -> Result<PsomSpec, Error> {
        Ok(spec.least_squares(PsomSamples::Random(samples)))
    }
}

/// Makes Gaussian-mixture learner specs for the harness.
#[derive(Debug, Clone, Copy, Default)]
pub struct GmmSpecs;

impl GmmMaker for GmmSpecs {
    type Spec = GmmSpec;
    fn gmm(
        &self,
        _id: &str,
        inputs: &Inputs,
        components: usize,
        em: &EmSettings,
    ) -> Result<GmmSpec, Error> {
        let mut spec = match inputs {
            Inputs::Grid(g) => {
                GmmSpec::random(components, 0).with_inputs(GmmInputs::Grid(g.nodes().to_vec()))
            }
            Inputs::Random(n) => GmmSpec::random(components, *n),
        };
        spec.components = GmmComponents::Fixed(components);
        spec.n_init = em.n_init;
        spec.reg_covar = em.reg_covar;
        Ok(spec)
    }
}
