//! Fuzz target: the driver protocol's line parsers (`kinedec_driver::protocol`): the hello
//! line, requests (also as plan files, `kinedec_driver::parse_plan`) and answers. The first byte
//! picks the joint count and the expected id; any line gives a message or an error, never a
//! panic.
#![no_main]

use kinedec_driver::parse_plan;
use kinedec_driver::protocol::{parse_answer, parse_hello, parse_request};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let dof = usize::from(first % 16);
    let id = u64::from(first / 16);
    let _ = parse_hello(text);
    let _ = parse_request(text, dof);
    let _ = parse_answer(text, id);
    if let Ok(plan) = parse_plan("fuzz.plan", text, dof) {
        assert!(
            plan.iter().all(|q| q.len() == dof),
            "a plan row of the wrong length"
        );
    }
});
