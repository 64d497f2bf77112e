//! Per-joint node counts of a grid (`5^5*4^3`), parsed, printed and labelled for reports.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

use crate::Error;

/// Node counts per joint, base to tip, e.g. `5^5*4^3` = five joints with 5 nodes then three
/// with 4 (200 000 nodes). Serialised as that string; extra nodes go to the joints nearest the
/// base, where they help most (docs/THEORY.md §9).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Grid(Vec<usize>);

impl Grid {
    /// A grid from explicit per-joint counts (each ≥ 1, at least one joint).
    pub fn new(nodes: Vec<usize>) -> Result<Self, Error> {
        if nodes.is_empty() || nodes.contains(&0) {
            return Err(Error::BadGrid {
                grid: format!("{nodes:?}"),
                reason: "needs at least one joint and at least one node per joint".to_owned(),
            });
        }
        Ok(Self(nodes))
    }

    /// `q` nodes on each of `n` joints.
    pub fn uniform(q: usize, n: usize) -> Result<Self, Error> {
        Self::new(vec![q; n])
    }

    /// `q + 1` nodes on the first `k` joints and `q` on the remaining `n − k`.
    pub fn mixed(q: usize, k: usize, n: usize) -> Result<Self, Error> {
        Self::new((0..n).map(|j| if j < k { q + 1 } else { q }).collect())
    }

    /// Node counts per joint.
    pub fn nodes(&self) -> &[usize] {
        &self.0
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.0.len()
    }

    /// Total number of nodes (saturating, so absurd configs cannot overflow).
    pub fn size(&self) -> usize {
        self.0.iter().fold(1usize, |acc, &q| acc.saturating_mul(q))
    }

    /// Runs of equal counts, `(count, repetitions)`.
    fn runs(&self) -> Vec<(usize, usize)> {
        let mut runs: Vec<(usize, usize)> = Vec::new();
        for &q in &self.0 {
            match runs.last_mut() {
                Some((c, r)) if *c == q => *r += 1,
                _ => runs.push((q, 1)),
            }
        }
        runs
    }

    /// A label with superscripts for reports: `5⁵·4³`.
    ///
    /// ```
    /// use kinedec_experiments::grid::Grid;
    /// let g: Grid = "5^5*4^3".parse().unwrap();
    /// assert_eq!(g.size(), 200_000);
    /// assert_eq!(g.label(), "5⁵·4³");
    /// assert_eq!(g.to_string(), "5^5*4^3");
    /// ```
    pub fn label(&self) -> String {
        const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
        self.runs()
            .iter()
            .map(|&(q, r)| {
                if r == 1 {
                    q.to_string()
                } else {
                    let sup: String = r
                        .to_string()
                        .chars()
                        .map(|c| c.to_digit(10).map_or(c, |d| SUP[d as usize]))
                        .collect();
                    format!("{q}{sup}")
                }
            })
            .collect::<Vec<_>>()
            .join("·")
    }
}

impl fmt::Display for Grid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self
            .runs()
            .iter()
            .map(|&(q, r)| {
                if r == 1 {
                    q.to_string()
                } else {
                    format!("{q}^{r}")
                }
            })
            .collect();
        f.write_str(&parts.join("*"))
    }
}

impl FromStr for Grid {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = |reason: &str| Error::BadGrid {
            grid: s.to_owned(),
            reason: reason.to_owned(),
        };
        let mut nodes = Vec::new();
        for part in s.split('*') {
            let part = part.trim();
            let (q, r) = match part.split_once('^') {
                Some((q, r)) => (q.trim(), r.trim()),
                None => (part, "1"),
            };
            let q: usize = q
                .parse()
                .map_err(|_| bad("node counts must be positive integers, as in 5^5*4^3"))?;
            let r: usize = r
                .parse()
                .map_err(|_| bad("exponents must be positive integers, as in 5^5*4^3"))?;
            if r == 0 || r > 64 {
                return Err(bad("exponents must lie in 1..=64"));
            }
            nodes.extend(std::iter::repeat_n(q, r));
        }
        Self::new(nodes).map_err(|_| bad("every joint needs at least one node"))
    }
}

impl TryFrom<String> for Grid {
    type Error = Error;
    fn try_from(s: String) -> Result<Self, Error> {
        s.parse()
    }
}

impl From<Grid> for String {
    fn from(g: Grid) -> String {
        g.to_string()
    }
}

/// Label of a decomposition's block grids: `4⁴+4⁴`; more than four identical blocks are
/// written as a count, `12 × 5²` (twelve blocks of 5² nodes).
pub fn blocks_label(grids: &[Grid]) -> String {
    match grids {
        [first, ..] if grids.len() > 4 && grids.iter().all(|g| g == first) => {
            format!("{} × {}", grids.len(), first.label())
        }
        _ => grids.iter().map(Grid::label).collect::<Vec<_>>().join("+"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_print_round_trip() {
        for s in ["1^8", "2^4*1^4", "4*3^7", "5^5*4^3", "6^8", "3"] {
            let g: Grid = s.parse().expect(s);
            assert_eq!(g.to_string(), s);
            let json = serde_json::to_string(&g).expect("serialise");
            let back: Grid = serde_json::from_str(&json).expect("deserialise");
            assert_eq!(back, g);
        }
        let g: Grid = "4*3^7".parse().expect("valid");
        assert_eq!(g.size(), 8748);
        assert_eq!(g.dof(), 8);
        assert_eq!(g.label(), "4·3⁷");
        assert_eq!(Grid::mixed(4, 2, 8).expect("valid").label(), "5²·4⁶");
        assert_eq!(
            blocks_label(&vec![Grid::uniform(4, 4).expect("valid"); 2]),
            "4⁴+4⁴"
        );
        let g = Grid::uniform(5, 2).expect("valid");
        assert_eq!(blocks_label(&vec![g.clone(); 12]), "12 × 5²");
        let h = Grid::uniform(4, 2).expect("valid");
        assert_eq!(
            blocks_label(&[g.clone(), g.clone(), g.clone(), g.clone(), h]),
            "5²+5²+5²+5²+4²"
        );
    }

    #[test]
    fn bad_grids_are_errors_naming_the_input() {
        for s in ["", "0^3", "5^0", "a^2", "5^", "5^100"] {
            let e = s.parse::<Grid>().expect_err(s);
            assert!(e.to_string().contains(&format!("'{s}'")), "{e}");
        }
        assert!(serde_json::from_str::<Grid>("\"3^x\"").is_err());
    }
}
