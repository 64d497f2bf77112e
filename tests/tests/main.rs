//! The integration tests of `kinedec-tests` as one test binary: each file of this directory is a
//! module here, so a cold `cargo test` compiles and links them once, not once per file
//! (`autotests = false` and one `[[test]]` in Cargo.toml). `.ci/check-test-modules` fails when a
//! file here is not declared below. Run one file's tests with
//! `cargo test -p kinedec-tests --test integration <file>::`.

mod core_appendix;
mod core_common;
mod core_decomposition;
mod core_gauge;
mod core_memory;
mod core_model_file;
mod core_online_faults;
mod core_psom;
mod decomposition_oracle;
mod free_fit;
mod gmm_paper_arm;
mod noise_decomposition;
mod noise_refine;
mod psom_oracle;
mod psom_trig_exact;
