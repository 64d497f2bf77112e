//! The integration tests of `kinedec-gmm` as one test binary: each file of this directory is a
//! module here, so a cold `cargo test` compiles and links them once, not once per file
//! (`autotests = false` and one `[[test]]` in Cargo.toml). `.ci/check-test-modules` fails when a
//! file here is not declared below. Run one file's tests with
//! `cargo test -p kinedec-gmm --test integration <file>::`.

mod alloc_count;
mod density;
mod em;
mod errors;
mod gmr;
mod no_alloc;
