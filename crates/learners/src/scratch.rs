//! Per-thread scratch of the single-point query paths (PSOM and GMR), so that a control loop's
//! queries allocate nothing once the scratch has grown.

use std::cell::RefCell;
use std::thread::LocalKey;

/// Runs `f` with this thread's scratch in `key`; on re-entrant use (not expected) with a fresh
/// one.
pub(crate) fn with_scratch<W: Default, T>(
    key: &'static LocalKey<RefCell<W>>,
    f: impl FnOnce(&mut W) -> T,
) -> T {
    key.with(|ws| match ws.try_borrow_mut() {
        Ok(mut ws) => f(&mut ws),
        Err(_) => f(&mut W::default()),
    })
}
