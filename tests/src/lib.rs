//! Shared helpers for the cross-crate integration tests of kinedec, and the home of the
//! README's Rust example, which `cargo test -p kinedec-tests --doc` compiles and runs.

/// The README's `rust` code blocks, run as doctests of this crate so that the library example
/// a newcomer copies is known to compile and to print what the README says.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
mod readme {}
