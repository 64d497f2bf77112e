//! The `kinedec` command line.
fn main() {}
