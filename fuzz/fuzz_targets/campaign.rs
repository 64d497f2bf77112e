//! Fuzz target: measurement tables through a column mapping (`kinedec_driver::campaign`, what
//! `kinedec observations FILE --mapping M` reads). The input is a mapping's JSON, a NUL byte,
//! then the table; without a NUL byte, the whole input is a table in the plain CSV form. Any
//! input gives a campaign or an error, never a panic; a campaign's rows are finite, of one
//! joint count, with rigid poses, and survive a write in the plain CSV form and a re-read.
#![no_main]

use kinedec_driver::MAX_LINE_BYTES;
use kinedec_driver::campaign::{
    Campaign, InvalidRows, Mapping, Measurement, ReadOptions, plain_csv_header, plain_csv_row,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (mapping, table) = match data.iter().position(|&b| b == 0) {
        Some(at) => {
            let Ok(json) = std::str::from_utf8(&data[..at]) else {
                return;
            };
            let Ok(mapping) = Mapping::from_json("fuzz.json", json) else {
                return;
            };
            (mapping, &data[at + 1..])
        }
        None => (Mapping::plain(), data),
    };
    for invalid_rows in [InvalidRows::Error, InvalidRows::Skip] {
        let options = ReadOptions { invalid_rows };
        let Ok(c) = Campaign::from_reader("fuzz.csv", table, &mapping, options) else {
            continue;
        };
        let dof = c.dof();
        for row in &c.rows {
            assert_eq!(row.joints.len(), dof);
            assert!(row.joints.iter().all(|v| v.is_finite()));
            match &row.measurement {
                Measurement::Pose(p) => {
                    assert!(p.is_finite());
                    let d = p.rotation().transpose() * p.rotation();
                    let unit = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
                    assert!((0..9).all(|k| (d[(k / 3, k % 3)] - unit(k / 3, k % 3)).abs() < 1e-9));
                }
                Measurement::Points(points) => {
                    assert_eq!(points.len(), c.points());
                    assert!(points.iter().all(|p| p.iter().all(|v| v.is_finite())));
                }
            }
        }
        let header = plain_csv_header(&c.rows).expect("the rows of one table are alike");
        let mut text = header;
        text.push('\n');
        for row in &c.rows {
            let line = plain_csv_row(row);
            // Units and notation can lengthen a line past the reader's cap (a table of 1 MiB
            // lines of `1` in millimetres); such a table has no plain form to check.
            if line.len() > MAX_LINE_BYTES {
                return;
            }
            text += &line;
            text.push('\n');
        }
        let again = Campaign::from_reader(
            "again.csv",
            text.as_bytes(),
            &Mapping::plain(),
            ReadOptions::default(),
        )
        .expect("the plain CSV form reads back");
        assert_eq!(again.rows.len(), c.rows.len());
        for (a, b) in again.rows.iter().zip(&c.rows) {
            assert_eq!(a.joints, b.joints);
        }
    }
});
