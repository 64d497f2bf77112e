//! Fuzz target: observation files (`kinedec_driver::Observations::parse`, JSON lines or CSV,
//! what `--observations FILE` reads). Any input gives observations or an error, never a panic;
//! loaded observations answer a plan check of their own joint vectors.
#![no_main]

use kinedec_driver::Observations;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(obs) = Observations::parse("fuzz.jsonl", text) else {
        return;
    };
    let plan: Vec<Vec<f64>> = obs.rows().iter().map(|o| o.joints.clone()).collect();
    if let Some(q) = plan.first() {
        let _ = obs.find(q);
    }
    obs.check_plan(&plan)
        .expect("observations cover a plan of their own joints");
    let _ = obs.extra(&plan);
});
