//! The integration tests of `kinedec-driver` as one test binary: each file of this directory is a
//! module here, so a cold `cargo test` compiles and links them once, not once per file
//! (`autotests = false` and one `[[test]]` in Cargo.toml). `.ci/check-test-modules` fails when a
//! file here is not declared below. Run one file's tests with
//! `cargo test -p kinedec-driver --test integration <file>::`.

mod campaign;
mod common;
mod example_driver;
mod faults;
mod no_panic;
mod plan;
mod resume;
mod workflow;
