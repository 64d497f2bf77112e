//! [`Blocks`]: the split of a chain into sub-chains of adjacent joints, and checks of joint
//! ranges and reference configurations.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::{CoreError, Result};

/// A split of `n` joints into `d` blocks of adjacent joints `B1..Bd` (in joint order).
///
/// ```
/// use kinedec_core::Blocks;
/// assert_eq!(Blocks::paper_rule(12, 3).unwrap().sizes(), &[4, 4, 4]);
/// assert_eq!(Blocks::paper_rule(5, 2).unwrap().sizes(), &[3, 2]);
/// assert_eq!(Blocks::paper_rule(8, 1).unwrap().sizes(), &[8]);
/// let b = Blocks::from_sizes(&[4, 4]).unwrap();
/// assert_eq!(b.range(1), 4..8);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "Vec<usize>", into = "Vec<usize>")]
pub struct Blocks {
    sizes: Vec<usize>,
}

impl TryFrom<Vec<usize>> for Blocks {
    type Error = CoreError;
    fn try_from(sizes: Vec<usize>) -> Result<Self> {
        Self::from_sizes(&sizes)
    }
}

impl From<Blocks> for Vec<usize> {
    fn from(b: Blocks) -> Self {
        b.sizes
    }
}

impl Blocks {
    /// Blocks of the given sizes (each ≥ 1, at least one block).
    pub fn from_sizes(sizes: &[usize]) -> Result<Self> {
        if sizes.is_empty() {
            return Err(CoreError::InvalidBlocks(
                "at least one block is needed".into(),
            ));
        }
        if let Some(j) = sizes.iter().position(|&s| s == 0) {
            return Err(CoreError::InvalidBlocks(format!(
                "block {} has no joints (sizes {sizes:?}; blocks numbered from 1)",
                j + 1
            )));
        }
        Ok(Self {
            sizes: sizes.to_vec(),
        })
    }

    /// One block holding all `n` joints: the single, undecomposed model.
    pub fn single(n: usize) -> Result<Self> {
        Self::from_sizes(&[n])
    }

    /// The paper's recursive rule for `d` blocks of `n` joints: the first block gets `⌈n/d⌉`
    /// joints and the rest is split the same way into `d − 1` blocks (`1 ≤ d ≤ n`).
    pub fn paper_rule(n: usize, d: usize) -> Result<Self> {
        if d == 0 || d > n {
            return Err(CoreError::InvalidBlocks(format!(
                "cannot split {n} joints into {d} blocks (need 1 ≤ d ≤ n)"
            )));
        }
        let mut sizes = Vec::with_capacity(d);
        let (mut rest, mut left) = (n, d);
        while left > 1 {
            let first = rest.div_ceil(left);
            sizes.push(first);
            rest -= first;
            left -= 1;
        }
        sizes.push(rest);
        Self::from_sizes(&sizes)
    }

    /// The split a user asks for on `n` joints: the given block `sizes`, else the paper's rule
    /// for `chains` blocks, else two blocks (one for a single joint); checked to cover the `n`
    /// joints. The one default of the command line's `--blocks`/`--chains` and of the Python
    /// package's `blocks=`/`chains=`.
    ///
    /// ```
    /// use kinedec_core::Blocks;
    /// assert_eq!(Blocks::requested(None, None, 5).unwrap().sizes(), &[3, 2]);
    /// assert_eq!(Blocks::requested(None, Some(3), 6).unwrap().sizes(), &[2, 2, 2]);
    /// assert_eq!(Blocks::requested(Some(&[1, 4]), None, 5).unwrap().sizes(), &[1, 4]);
    /// assert!(Blocks::requested(Some(&[1, 3]), None, 5).is_err());
    /// ```
    pub fn requested(sizes: Option<&[usize]>, chains: Option<usize>, n: usize) -> Result<Self> {
        let blocks = match (sizes, chains) {
            (Some(sizes), _) => Self::from_sizes(sizes)?,
            (None, Some(d)) => Self::paper_rule(n, d)?,
            (None, None) => Self::paper_rule(n, 2.min(n))?,
        };
        blocks.check_dof(n)?;
        Ok(blocks)
    }

    /// Block sizes in joint order.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Number of blocks `d`.
    pub fn len(&self) -> usize {
        self.sizes.len()
    }

    /// Always `false` (a split has at least one block); for clippy's `len_without_is_empty`.
    pub fn is_empty(&self) -> bool {
        self.sizes.is_empty()
    }

    /// Total number of joints `n`.
    pub fn dof(&self) -> usize {
        self.sizes.iter().sum()
    }

    /// Joint indices of block `j`.
    pub fn range(&self, j: usize) -> Range<usize> {
        let start: usize = self.sizes[..j].iter().sum();
        start..start + self.sizes[j]
    }

    /// Joint index ranges of all blocks.
    pub fn ranges(&self) -> Vec<Range<usize>> {
        self.ranges_iter().collect()
    }

    /// [`Blocks::ranges`] without collecting them (for query paths that allocate nothing).
    pub fn ranges_iter(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        self.sizes.iter().scan(0, |start, &k| {
            let r = *start..*start + k;
            *start += k;
            Some(r)
        })
    }

    /// Checks that the blocks cover exactly `n` joints.
    pub fn check_dof(&self, n: usize) -> Result<()> {
        if self.dof() != n {
            return Err(CoreError::InvalidBlocks(format!(
                "blocks {:?} cover {} joints, the robot has {n}",
                self.sizes,
                self.dof()
            )));
        }
        Ok(())
    }
}

/// Checks that joint ranges are finite with `min ≤ max`; infinite ones ask for explicit ranges.
pub fn check_ranges(ranges: &[(f64, f64)]) -> Result<()> {
    for (joint, &(min, max)) in ranges.iter().enumerate() {
        if min.is_nan() || max.is_nan() || min.is_infinite() || max.is_infinite() {
            return Err(CoreError::UnboundedJoint { joint, min, max });
        }
        if min > max {
            return Err(CoreError::InvalidParameter(format!(
                "joint {}: range [{min}, {max}] is empty",
                joint + 1
            )));
        }
    }
    Ok(())
}

/// Checks that `q` has one finite entry per range and lies inside the ranges; `what` names the
/// vector in the error ("reference", ...).
pub fn check_inside(what: &str, q: &[f64], ranges: &[(f64, f64)]) -> Result<()> {
    if q.len() != ranges.len() {
        return Err(CoreError::WrongLength {
            what: what.into(),
            got: q.len(),
            expected: ranges.len(),
        });
    }
    for (joint, (&value, &(min, max))) in q.iter().zip(ranges).enumerate() {
        if !value.is_finite() {
            return Err(CoreError::NonFinite {
                what: format!("joint {} of the {what}", joint + 1),
                value,
            });
        }
        if value < min || value > max {
            return Err(CoreError::OutOfRange {
                what: what.into(),
                joint,
                value,
                min,
                max,
            });
        }
    }
    Ok(())
}

/// The middle of each range.
pub fn middle(ranges: &[(f64, f64)]) -> Vec<f64> {
    ranges.iter().map(|&(a, b)| 0.5 * (a + b)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_rule_gives_d_blocks_for_every_d() {
        for n in 1..=24 {
            for d in 1..=n {
                let b = Blocks::paper_rule(n, d).unwrap();
                assert_eq!(b.len(), d, "n={n} d={d}");
                assert_eq!(b.dof(), n);
                assert_eq!(b.sizes()[0], n.div_ceil(d));
                assert!(
                    b.sizes().windows(2).all(|w| w[0] >= w[1]),
                    "{:?}",
                    b.sizes()
                );
            }
            assert!(Blocks::paper_rule(n, 0).is_err());
            assert!(Blocks::paper_rule(n, n + 1).is_err());
        }
        assert_eq!(Blocks::paper_rule(12, 3).unwrap().sizes(), &[4, 4, 4]);
        assert_eq!(Blocks::paper_rule(5, 2).unwrap().sizes(), &[3, 2]);
        assert_eq!(Blocks::paper_rule(8, 2).unwrap().sizes(), &[4, 4]);
    }

    #[test]
    fn bad_splits_and_ranges_are_errors() {
        assert!(Blocks::from_sizes(&[]).is_err());
        assert!(Blocks::from_sizes(&[3, 0]).is_err());
        assert!(Blocks::from_sizes(&[3, 2]).unwrap().check_dof(6).is_err());
        let e = check_ranges(&[(0.0, 1.0), (f64::NEG_INFINITY, 1.0)]).unwrap_err();
        assert!(e.to_string().contains("joint 2"), "{e}");
        let e = check_inside("reference", &[0.0, 2.0], &[(0.0, 1.0), (0.0, 1.0)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "reference: joint 2 = 2 is outside its range [0, 1]"
        );
    }

    #[test]
    fn blocks_serialise_as_a_list_and_are_validated() {
        let b = Blocks::from_sizes(&[3, 2]).unwrap();
        let s = serde_json::to_string(&b).unwrap();
        assert_eq!(s, "[3,2]");
        assert_eq!(serde_json::from_str::<Blocks>(&s).unwrap(), b);
        assert!(serde_json::from_str::<Blocks>("[3,0]").is_err());
    }
}
