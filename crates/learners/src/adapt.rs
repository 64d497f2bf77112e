//! [`AdaptRequest`]: online adaptation (Algorithm 3) as people ask for it, with the one
//! [`AdaptRequest::validate`] that both front ends (`kinedec adapt`, Python's `Model.adapt`)
//! call, on top of the core's own checks of the rates.

use kinedec_core::{MemoryBudget, OnlineOptions};
use serde::{Deserialize, Serialize};

use crate::{LearnerError, Spelling};

/// One adaptation run: the movements, the per-block rates, the blocks to update, the outlier
/// threshold, the seed and the memory budget. Field names are Python's keywords; the command
/// line's options are the same with dashes.
///
/// ```
/// use kinedec_learners::{AdaptRequest, Spelling};
/// let mut request = AdaptRequest::default();
/// request.only = Some(vec![2, 2]);
/// let e = request.validate(2, Spelling::Cli).unwrap_err();
/// assert_eq!(e.to_string(), "--only: block 2 is given twice");
/// request.only = Some(vec![2]);
/// assert_eq!(request.validate(2, Spelling::Cli)?.active, Some(vec![1]));
/// # Ok::<(), kinedec_learners::LearnerError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct AdaptRequest {
    /// Online samples (robot movements).
    pub samples: usize,
    /// Rates, one per block or one per block of `only` (default `1/d`).
    pub rates: Option<Vec<f64>>,
    /// The blocks to update, numbered from 1 (default all).
    pub only: Option<Vec<usize>>,
    /// Skip observations farther than (metres, radians) from the prediction.
    pub outlier_threshold: Option<(f64, f64)>,
    /// Seed of the online samples.
    pub seed: u64,
    /// The most memory the run may need, in bytes (default: the memory available).
    pub max_memory: Option<u64>,
}

impl Default for AdaptRequest {
    fn default() -> Self {
        AdaptRequest {
            samples: 500,
            rates: None,
            only: None,
            outlier_threshold: None,
            seed: 0,
            max_memory: None,
        }
    }
}

impl AdaptRequest {
    /// The core's options for a model of `blocks` blocks; messages name the fields as
    /// `spelling` writes them.
    pub fn validate(
        &self,
        blocks: usize,
        spelling: Spelling,
    ) -> Result<OnlineOptions, LearnerError> {
        let bad = |field: &str, message: String| LearnerError::BadValue {
            option: spelling.name(field),
            message,
        };
        let budget = match self.max_memory {
            Some(0) => return Err(bad("max_memory", "must be at least 1 byte".into())),
            Some(b) => MemoryBudget::new(b),
            None => MemoryBudget::available(),
        };
        let mut options = OnlineOptions::new().max_memory(budget);
        if let Some((metres, radians)) = self.outlier_threshold {
            if !(metres > 0.0 && radians > 0.0 && metres.is_finite() && radians.is_finite()) {
                return Err(bad(
                    "outlier_threshold",
                    "both limits must be positive and finite".into(),
                ));
            }
            options = options.with_outlier_threshold(metres, radians);
        }
        if let Some(r) = &self.rates {
            options = options.rates(r.clone());
        }
        if let Some(only) = &self.only {
            if let Some(b) = only
                .iter()
                .enumerate()
                .find_map(|(k, b)| only[..k].contains(b).then_some(b))
            {
                return Err(bad("only", format!("block {b} is given twice")));
            }
            let zero_based = only
                .iter()
                .map(|&b| {
                    if b == 0 || b > blocks {
                        Err(bad(
                            "only",
                            format!("block {b} does not exist (blocks are numbered 1 to {blocks})"),
                        ))
                    } else {
                        Ok(b - 1)
                    }
                })
                .collect::<Result<Vec<_>, _>>()?;
            options = options.only(zero_based);
        }
        Ok(options)
    }
}
