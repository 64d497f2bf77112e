//! Fuzz target: URDF text (`kinedec_chain::SerialChain::from_urdf_str`, what `--urdf FILE`
//! reads), with the default base and tip. Any input gives a chain or an error, never a panic; a
//! chain that loads moves (FK at the middle of its limits gives a pose or an error) and its
//! JSON form loads again.
#![no_main]

use kinedec_chain::SerialChain;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(chain) = SerialChain::from_urdf_str(text, None, None) else {
        return;
    };
    let q: Vec<f64> = chain
        .limits()
        .iter()
        .map(|&(lo, hi)| {
            let m = 0.5 * lo + 0.5 * hi;
            if m.is_finite() { m } else { 0.0 }
        })
        .collect();
    let _ = chain.fk(&q);
    let saved = chain.to_json_string();
    SerialChain::from_json_str(&saved).expect("the JSON form of a loaded URDF chain loads");
});
