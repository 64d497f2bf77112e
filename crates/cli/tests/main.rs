//! The integration tests of `kinedec-cli` as one test binary: each file of this directory is a
//! module here, so a cold `cargo test` compiles and links them once, not once per file
//! (`autotests = false` and one `[[test]]` in Cargo.toml). `.ci/check-test-modules` fails when a
//! file here is not declared below. Run one file's tests with
//! `cargo test -p kinedec-cli --test integration <file>::`.

mod bag_cli;
mod bounds_cli;
mod common;
mod core_cli;
mod data_loss;
mod driver_cli;
mod fk;
mod free_cli;
mod hardening_cli;
mod limits_cli;
mod noise_cli;
mod noise_floor_cli;
mod observations_cli;
mod request_cli;
mod robustness;
mod sim_driver;
mod urdf_cli;
