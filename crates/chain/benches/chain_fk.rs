//! Criterion benchmarks of chain FK (filled in below).
fn main() {}
