//! The integration tests of `kinedec-chain` as one test binary: each file of this directory is a
//! module here, so a cold `cargo test` compiles and links them once, not once per file
//! (`autotests = false` and one `[[test]]` in Cargo.toml). `.ci/check-test-modules` fails when a
//! file here is not declared below. Run one file's tests with
//! `cargo test -p kinedec-chain --test integration <file>::`.

mod common;
mod dh;
mod kinematics;
mod nonrigid;
mod pinocchio;
mod robots;
mod urdf_errors;
mod urdf_size;
