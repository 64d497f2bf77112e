//! Fuzz target: robot descriptions as JSON (`kinedec_dh::DhRobot::from_json_str`, what
//! `--robot FILE` reads; `kinedec_chain::SerialChain::from_json_str`) and preset names
//! (`--preset NAME`, e.g. `paper-arm-N` with any N). Any input gives a robot or an error, never
//! a panic; a robot that loads moves (FK at the middle of its limits gives a pose or an error)
//! and survives a save and reload unchanged.
#![no_main]

use kinedec_chain::SerialChain;
use kinedec_dh::{DhRobot, presets};
use libfuzzer_sys::fuzz_target;

/// The middle of each joint's range, 0 for a joint without finite limits.
fn middle(limits: &[(f64, f64)]) -> Vec<f64> {
    limits
        .iter()
        .map(|&(lo, hi)| {
            let m = 0.5 * lo + 0.5 * hi;
            if m.is_finite() { m } else { 0.0 }
        })
        .collect()
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(robot) = DhRobot::from_json_str(text) {
        let _ = robot.fk(&middle(&robot.limits()));
        let saved = robot.to_json_string();
        let reloaded = DhRobot::from_json_str(&saved).expect("a saved robot loads again");
        assert_eq!(
            reloaded.to_json_string(),
            saved,
            "save, load, save changed the robot"
        );
    }
    if let Ok(chain) = SerialChain::from_json_str(text) {
        let _ = chain.fk(&middle(&chain.limits()));
        let saved = chain.to_json_string();
        let reloaded = SerialChain::from_json_str(&saved).expect("a saved chain loads again");
        assert_eq!(
            reloaded.to_json_string(),
            saved,
            "save, load, save changed the chain"
        );
    }
    if text.len() <= 64 {
        if let Ok(robot) = presets::by_name(text) {
            let _ = robot.fk(&middle(&robot.limits()));
        }
    }
});
