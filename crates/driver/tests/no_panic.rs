//! No input makes a parser panic: random text, and valid lines with bytes changed, dropped or
//! cut, go through every line parser and the observation loaders, which answer `Ok` or `Err`.

use kinedec_driver::protocol::{parse_answer, parse_hello, parse_request};
use kinedec_driver::{Observations, parse_plan, parse_record_line};
use proptest::prelude::*;

const VALID: &[&str] = &[
    r#"{"kinedec_driver": 1, "name": "arm", "dof": 2, "limits": [[-1, 1], [0, 0.5]]}"#,
    r#"{"id": 3, "pose": [[1,0,0,0.5],[0,1,0,0],[0,0,1,0.2],[0,0,0,1]]}"#,
    r#"{"id": 3, "error": "no marker"}"#,
    r#"{"id":0,"move":[0.1,-0.2]}"#,
    r#"{"move":[0.1,-0.2],"pose":[[1,0,0,0.5],[0,1,0,0],[0,0,1,0.2],[0,0,0,1]]}"#,
    "q1,q2,x,y,z,qw,qx,qy,qz\n0.5,-0.25,0.1,0.2,0,1,0,0,0\n",
    "q1,r11,r12,r13,r21,r22,r23,r31,r32,r33,x,y,z\n0,1,0,0,0,1,0,0,0,1,0,0,0\n",
];

fn all_parsers(text: &str) {
    let _ = parse_hello(text);
    let _ = parse_answer(text, 3);
    let _ = parse_request(text, 2);
    let _ = parse_record_line(text);
    let _ = parse_plan("plan", text, 2);
    let _ = Observations::parse("obs", text);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_text_never_panics(text in "\\PC{0,200}") {
        all_parsers(&text);
    }

    #[test]
    fn damaged_valid_lines_never_panic(
        which in 0..VALID.len(),
        at in 0usize..200,
        byte in prop::sample::select(b"{}[],:\"0-1.eE+nNaIfy \n\\x".to_vec()),
        how in 0u8..3,
    ) {
        let mut bytes = VALID[which].as_bytes().to_vec();
        let at = at % bytes.len();
        match how {
            0 => bytes[at] = byte,
            1 => { bytes.remove(at); }
            _ => bytes.truncate(at),
        }
        all_parsers(&String::from_utf8_lossy(&bytes));
    }
}
