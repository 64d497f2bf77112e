//! Fuzz target: model files (`kinedec_core::Decomposed<kinedec_learners::AnyModel>::from_json`,
//! what `--model FILE` reads through the CLI's `load_model`). Any input gives a model or an
//! error, never a panic; a model that loads predicts (a pose or an error) at the middle of its
//! joint ranges, and survives a save and reload unchanged.
#![no_main]

use kinedec_core::Decomposed;
use kinedec_learners::AnyModel;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(model) = Decomposed::<AnyModel>::from_json(text) else {
        return;
    };
    let q: Vec<f64> = model
        .ranges()
        .iter()
        .map(|&(lo, hi)| {
            let m = 0.5 * lo + 0.5 * hi;
            if m.is_finite() { m } else { 0.0 }
        })
        .collect();
    let _ = model.predict(&q);
    let _ = model.jacobian(&q);
    // A model whose weights overflow JSON's numbers cannot be saved; that is an error, not a
    // panic. One that saves must load again as the same file.
    if let Ok(saved) = model.to_json() {
        let reloaded = Decomposed::<AnyModel>::from_json(&saved).expect("a saved model loads");
        assert_eq!(
            reloaded.to_json().ok(),
            Some(saved),
            "save, load, save changed the model"
        );
    }
});
