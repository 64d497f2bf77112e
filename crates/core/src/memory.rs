//! [`MemoryBudget`]: how many bytes a request may allocate, checked *before* allocating.
//!
//! A PSOM over `k` joints with `q` nodes each holds `q^k · 12` weights, so a typo in a node
//! count or a long default block can ask for exabytes. Allocating that aborts the process (or
//! wakes the OOM killer after minutes of swapping); the core instead computes what a request
//! needs with saturating 128-bit arithmetic (so the count itself cannot overflow), compares it
//! with the budget and returns [`CoreError::TooLarge`] naming the size and the limit.
//!
//! The default budget is what the machine has free now (`MemAvailable` of `/proc/meminfo` on
//! Linux, 4 GiB elsewhere or when it cannot be read); callers override it with
//! [`MemoryBudget::new`] (the command line's `--max-memory`). The check only decides whether a
//! request runs, never what it computes, so results do not depend on the machine.

use crate::{CoreError, Result};

/// The fallback budget when the available memory cannot be read: 4 GiB.
pub const FALLBACK_BYTES: u64 = 4 << 30;

/// Bytes a request may allocate (see the module notes).
///
/// ```
/// use kinedec_core::MemoryBudget;
/// let budget = MemoryBudget::new(1 << 20); // 1 MiB
/// assert!(budget.check("a test set", 1000 * 64).is_ok());
/// let e = budget.check("a test set", 10u128.pow(11) * 64).unwrap_err();
/// assert!(e.to_string().contains("6.4e12 bytes"), "{e}");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MemoryBudget {
    bytes: u64,
}

impl MemoryBudget {
    /// A budget of `bytes` (e.g. from `--max-memory`).
    pub fn new(bytes: u64) -> Self {
        Self { bytes }
    }

    /// What the machine has available now: `MemAvailable` on Linux, else [`FALLBACK_BYTES`].
    pub fn available() -> Self {
        Self::new(available_bytes().unwrap_or(FALLBACK_BYTES))
    }

    /// No limit (for callers that size their requests themselves).
    pub fn unlimited() -> Self {
        Self::new(u64::MAX)
    }

    /// The limit in bytes.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// `Ok` when `needed` bytes fit; otherwise [`CoreError::TooLarge`] naming `what`, the size
    /// and the limit. Compute `needed` with saturating arithmetic: `u128::MAX` stands for "more
    /// than can be counted" and never fits.
    pub fn check(&self, what: &str, needed: u128) -> Result<()> {
        if needed <= u128::from(self.bytes) {
            Ok(())
        } else {
            Err(CoreError::TooLarge {
                what: what.to_string(),
                needed,
                limit: self.bytes,
            })
        }
    }
}

impl Default for MemoryBudget {
    /// [`MemoryBudget::available`].
    fn default() -> Self {
        Self::available()
    }
}

/// `MemAvailable` from `/proc/meminfo`, in bytes.
fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_meminfo(&text)
}

fn parse_meminfo(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut words = line["MemAvailable:".len()..].split_whitespace();
    let value: u64 = words.next()?.parse().ok()?;
    match words.next() {
        Some("kB") => value.checked_mul(1024),
        None => Some(value),
        Some(_) => None,
    }
}

/// A byte count for people: `6.4e12 bytes (5.8 TiB)`, or "more than 3.4e38 bytes" for a count
/// that saturated.
pub(crate) fn describe_bytes(bytes: u128) -> String {
    if bytes == u128::MAX {
        return "more than 3.4e38 bytes (the count overflows)".into();
    }
    let units = [
        ("KiB", 10),
        ("MiB", 20),
        ("GiB", 30),
        ("TiB", 40),
        ("PiB", 50),
        ("EiB", 60),
    ];
    let exact = if bytes < 1_000_000 {
        format!("{bytes} bytes")
    } else {
        format!("{:.1e} bytes", bytes as f64)
    };
    match units.iter().rev().find(|(_, shift)| bytes >> shift > 0) {
        Some((unit, shift)) => {
            format!(
                "{exact} ({:.1} {unit})",
                bytes as f64 / (1u128 << shift) as f64
            )
        }
        None => exact,
    }
}

/// A count for people: exact below a million, else `1.0e11`.
pub(crate) fn describe_count(count: u128) -> String {
    if count == u128::MAX {
        "more than 3.4e38".into()
    } else if count < 1_000_000 {
        count.to_string()
    } else {
        format!("{:.1e}", count as f64)
    }
}

/// Bytes held by `count` vectors of `len` `f64`s each (header and data), saturating.
pub(crate) fn vecs_bytes(count: u128, len: u128) -> u128 {
    count.saturating_mul(len.saturating_mul(8).saturating_add(24))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meminfo_is_parsed_in_kib() {
        let text = "MemTotal:       16318412 kB\nMemFree:  1 kB\nMemAvailable:   12345 kB\n";
        assert_eq!(parse_meminfo(text), Some(12345 * 1024));
        assert_eq!(parse_meminfo("MemTotal: 5 kB\n"), None);
        assert_eq!(parse_meminfo("MemAvailable: x kB\n"), None);
    }

    #[test]
    fn the_available_budget_is_positive() {
        assert!(MemoryBudget::available().bytes() > 0);
    }

    #[test]
    fn sizes_are_described_for_people() {
        assert_eq!(describe_bytes(512), "512 bytes");
        assert_eq!(describe_bytes(3 << 30), "3.2e9 bytes (3.0 GiB)");
        assert!(describe_bytes(u128::MAX).contains("overflows"));
        let e = MemoryBudget::new(1 << 30)
            .check("PSOM weights", 7 << 60)
            .unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("PSOM weights") && text.contains("8.1e18 bytes"),
            "{text}"
        );
        assert!(text.contains("1.1e9 bytes (1.0 GiB)"), "{text}");
    }
}
