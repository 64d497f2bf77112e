//! The integration tests of `kinedec-learners` as one test binary: each file of this directory is a
//! module here, so a cold `cargo test` compiles and links them once, not once per file
//! (`autotests = false` and one `[[test]]` in Cargo.toml). `.ci/check-test-modules` fails when a
//! file here is not declared below. Run one file's tests with
//! `cargo test -p kinedec-learners --test integration <file>::`.

mod adapters;
mod kernel;
// The counting global allocator of `kinedec-gmm`'s tests (one allocator, two test binaries).
#[path = "../../gmm/tests/alloc_count.rs"]
mod alloc_count;
mod fourier;
mod least_squares;
mod no_alloc;
mod reference;
mod request;
