//! Unit tests of the campaign reader: every mapping option, every rotation convention (round
//! trips against kinedec-lie), units, bad rows by line, hostile input.

use std::f64::consts::PI;

use kinedec_lie::{Matrix3, Se3, Vector3, so3};
use nalgebra::{Rotation3, UnitQuaternion};

use super::*;

fn read(mapping: &str, table: &str) -> Result<Campaign, DriverError> {
    read_with(mapping, table, ReadOptions::default())
}

fn read_with(mapping: &str, table: &str, options: ReadOptions) -> Result<Campaign, DriverError> {
    let mapping = Mapping::from_json("map.json", mapping)?;
    Campaign::from_reader("t.csv", table.as_bytes(), &mapping, options)
}

fn pose(c: &Campaign, k: usize) -> Se3 {
    match &c.rows[k].measurement {
        Measurement::Pose(p) => *p,
        m => panic!("not a pose: {m:?}"),
    }
}

fn err(mapping: &str, table: &str) -> String {
    read(mapping, table).unwrap_err().to_string()
}

/// A rotation away from every axis and symmetry.
fn some_rotation() -> Matrix3<f64> {
    so3::exp(&Vector3::new(0.7, -0.4, 1.1))
}

#[test]
fn plain_form_poses_positions_and_several_points() {
    let r = some_rotation();
    let q = UnitQuaternion::from_matrix(&r);
    let c = read(
        "{}",
        &format!(
            "q1,q2,x,y,z,qw,qx,qy,qz\n0.5,-0.25,0.1,0.2,0.3,{},{},{},{}\n",
            q.w, q.i, q.j, q.k
        ),
    )
    .unwrap();
    assert_eq!(c.rows[0].joints, [0.5, -0.25]);
    assert_eq!(c.rows[0].line, 2);
    assert!((pose(&c, 0).rotation() - r).norm() < 1e-12);
    assert_eq!(c.format.separator, ",");
    // Positions only, semicolons detected, blank lines skipped but counted.
    let c = read("{}", "q1;x;y;z\n\n1;2;3;4\n").unwrap();
    assert!(c.is_positions_only());
    assert_eq!(c.format.separator, ";");
    assert_eq!(c.rows[0].line, 3);
    assert_eq!(
        c.rows[0].measurement,
        Measurement::Points(vec![Vector3::new(2.0, 3.0, 4.0)])
    );
    // Two reflectors with per-point standard deviations, tab-separated.
    let c = read(
        "{}",
        "q1\tx1\ty1\tz1\tx2\ty2\tz2\tstd_x1\tstd_y1\tstd_z1\tstd_x2\tstd_y2\tstd_z2\n\
         0\t1\t2\t3\t4\t5\t6\t0.1\t0.2\t0.3\t0.4\t0.5\t0.6\n",
    )
    .unwrap();
    assert_eq!(c.points(), 2);
    let Measurement::Points(p) = &c.rows[0].measurement else {
        panic!()
    };
    assert_eq!(p[1], Vector3::new(4.0, 5.0, 6.0));
    let s = c.rows[0].sigmas.as_ref().unwrap();
    assert_eq!(s.position[1], Vector3::new(0.4, 0.5, 0.6));
    assert_eq!(s.rotation, None);
}

#[test]
fn every_rotation_convention_round_trips() {
    let r = some_rotation();
    let deg = 180.0 / PI;
    // Quaternions in both orders.
    let q = UnitQuaternion::from_matrix(&r);
    for (order, cols) in [
        ("wxyz", [q.w, q.i, q.j, q.k]),
        ("xyzw", [q.i, q.j, q.k, q.w]),
    ] {
        let m = format!(
            r#"{{"joints":["a"],"position":["x","y","z"],
                "rotation":{{"kind":"quaternion","columns":["c1","c2","c3","c4"],"order":"{order}"}}}}"#
        );
        let t = format!(
            "a,x,y,z,c1,c2,c3,c4\n0,0,0,0,{},{},{},{}\n",
            cols[0], cols[1], cols[2], cols[3]
        );
        assert!(
            (pose(&read(&m, &t).unwrap(), 0).rotation() - r).norm() < 1e-12,
            "{order}"
        );
    }
    // Rotation vector, in degrees.
    let v = so3::log(&r) * deg;
    let m = r#"{"joints":["a"],"position":["x","y","z"],"units":{"angles":"deg"},
               "rotation":{"kind":"rotation_vector","columns":["u","v","w"]}}"#;
    let t = format!("a,x,y,z,u,v,w\n0,0,0,0,{},{},{}\n", v.x, v.y, v.z);
    assert!((pose(&read(m, &t).unwrap(), 0).rotation() - r).norm() < 1e-12);
    // The matrix, row by row.
    let m = r#"{"joints":["a"],"position":["x","y","z"],
               "rotation":{"kind":"matrix","columns":[5,6,7,8,9,10,11,12,13]}}"#;
    let entries: Vec<String> = (0..9).map(|k| r[(k / 3, k % 3)].to_string()).collect();
    let names: Vec<String> = (1..=9).map(|k| format!("m{k}")).collect();
    let t = format!(
        "a,x,y,z,{}\n0,0,0,0,{}\n",
        names.join(","),
        entries.join(",")
    );
    assert!((pose(&read(m, &t).unwrap(), 0).rotation() - r).norm() < 1e-12);
    // Euler: nalgebra's roll-pitch-yaw is extrinsic XYZ = intrinsic ZYX; every sequence is
    // checked against the product of axis rotations it names.
    let (roll, pitch, yaw) = Rotation3::from_matrix(&r).euler_angles();
    let extrinsic_xyz = r#"{"joints":["a"],"position":["x","y","z"],"units":{"angles":"deg"},
            "rotation":{"kind":"euler","columns":["e1","e2","e3"],"sequence":"xyz","frame":"extrinsic"}}"#.to_owned();
    let t = format!(
        "a,x,y,z,e1,e2,e3\n0,0,0,0,{},{},{}\n",
        roll * deg,
        pitch * deg,
        yaw * deg
    );
    assert!((pose(&read(&extrinsic_xyz, &t).unwrap(), 0).rotation() - r).norm() < 1e-12);
    let intrinsic_zyx = extrinsic_xyz
        .replace("xyz", "ZYX")
        .replace("extrinsic", "intrinsic");
    let t = format!(
        "a,x,y,z,e1,e2,e3\n0,0,0,0,{},{},{}\n",
        yaw * deg,
        pitch * deg,
        roll * deg
    );
    assert!((pose(&read(&intrinsic_zyx, &t).unwrap(), 0).rotation() - r).norm() < 1e-12);
    let (a, b, c) = (0.3, -1.2, 2.5);
    let rot = |axis: usize, angle: f64| {
        let mut w = Vector3::zeros();
        w[axis] = angle;
        so3::exp(&w)
    };
    for seq in ["XYZ", "ZYX", "ZYZ", "XZX", "YXZ"] {
        let axes = mapping::euler_axes(seq).unwrap();
        for (frame, expect) in [
            (
                "intrinsic",
                rot(axes[0], a) * rot(axes[1], b) * rot(axes[2], c),
            ),
            (
                "extrinsic",
                rot(axes[2], c) * rot(axes[1], b) * rot(axes[0], a),
            ),
        ] {
            let m = format!(
                r#"{{"joints":["a"],"position":["x","y","z"],
                    "rotation":{{"kind":"euler","columns":["e1","e2","e3"],"sequence":"{seq}","frame":"{frame}"}}}}"#
            );
            let t = format!("a,x,y,z,e1,e2,e3\n0,0,0,0,{a},{b},{c}\n");
            let got = *pose(&read(&m, &t).unwrap(), 0).rotation();
            assert!((got - expect).norm() < 1e-12, "{seq} {frame}");
        }
    }
}

#[test]
fn units_decimal_commas_ignored_columns_and_the_format() {
    let m = r#"{"separator":";","decimal":",","joints":["j1","j2"],
        "position":["px","py","pz"],
        "rotation":{"kind":"euler","columns":["rx","ry","rz"],"sequence":"XYZ","frame":"intrinsic"},
        "units":{"joints":["deg","mm"],"position":"mm","angles":"deg"},
        "std":{"position":["s"],"rotation":["sr"]},
        "ignore":["Stamp","not in this table"]}"#;
    let t = "Stamp;j1;j2;px;py;pz;rx;ry;rz;s;sr\n2,02011E+13;90;12,5;1000;-20;0,5;0;0;90;0,01;0,001\n\
             garbage;-45;0;1;2;3;90;0;0;0,02;0,002\n";
    let c = read(m, t).unwrap();
    let row = &c.rows[0];
    assert!((row.joints[0] - PI / 2.0).abs() < 1e-15);
    assert!((row.joints[1] - 0.0125).abs() < 1e-15);
    let p = pose(&c, 0);
    assert!((p.translation() - Vector3::new(1.0, -0.02, 0.0005)).norm() < 1e-15);
    assert!((p.rotation() - so3::exp(&Vector3::new(0.0, 0.0, PI / 2.0))).norm() < 1e-15);
    let s = row.sigmas.as_ref().unwrap();
    assert!((s.position[0] - Vector3::repeat(1e-5)).norm() < 1e-18);
    assert!((s.rotation.unwrap() - Vector3::repeat(1e-3 * PI / 180.0)).norm() < 1e-18);
    assert_eq!(c.format.ignored, ["stamp"]);
    assert_eq!(c.format.decimal, ",");
    let json = serde_json::to_value(&c.format).unwrap();
    assert_eq!(json["rotation"]["axes"], "XYZ");
    assert_eq!(json["rotation"]["frame"], "intrinsic");
    assert_eq!(json["units"]["position"], "mm");
    // No header: columns by position.
    let m = r#"{"header":false,"joints":[1],"position":[2,3,4],"rotation":{"kind":"none"}}"#;
    let c = read(m, "0.1,1,2,3,anything\n0.2,4,5,6,else\n").unwrap();
    assert_eq!(c.rows.len(), 2);
    assert_eq!(c.rows[1].line, 2);
    assert_eq!(c.rows[1].joints, [0.2]);
}

#[test]
fn optional_standard_deviations_may_be_absent_but_not_partial() {
    let m = r#"{"joints":["a"],"position":["x","y","z"],"rotation":{"kind":"none"},
               "std":{"position":["sx","sy","sz"],"required":false}}"#;
    let c = read(m, "a,x,y,z\n0,1,2,3\n").unwrap();
    assert_eq!(c.rows[0].sigmas, None);
    let c = read(m, "a,x,y,z,sx,sy,sz\n0,1,2,3,1,2,3\n").unwrap();
    assert!(c.rows[0].sigmas.is_some());
    assert!(err(m, "a,x,y,z,sx\n0,1,2,3,1\n").contains("no column \"sy\""));
    let required = m.replace(r#","required":false"#, "");
    assert!(err(&required, "a,x,y,z\n0,1,2,3\n").contains("no column \"sx\""));
    let zero = err(m, "a,x,y,z,sx,sy,sz\n0,1,2,3,1,0,3\n");
    assert!(
        zero.contains("t.csv:2: column sy = 0 is not a positive standard deviation"),
        "{zero}"
    );
}

#[test]
fn bad_rows_are_listed_by_line_or_skipped_on_request() {
    let m = r#"{"joints":["a"],"position":["x","y","z"],"ignore":["note"]}"#;
    let t = "a,x,y,z,note\n0,1,2,3,\n0,,2,3,ok\n\n0,1,2\n1,nan,2,abc,\n2,3,4,5,\n";
    let e = read(m, t).unwrap_err();
    let DriverError::Rows { count, rows, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(*count, 3);
    assert_eq!(rows.iter().map(|r| r.line).collect::<Vec<_>>(), [3, 5, 6]);
    assert_eq!(rows[0].reason, "column x is empty");
    assert_eq!(rows[1].reason, "3 columns, the header has 5");
    assert_eq!(
        rows[2].reason,
        "column x = nan is not finite; column z = \"abc\" is not a number"
    );
    assert!(
        e.to_string().starts_with("3 rows of t.csv cannot be read"),
        "{e}"
    );
    assert!(e.to_string().contains("t.csv:5: 3 columns"), "{e}");
    let c = read_with(
        m,
        t,
        ReadOptions {
            invalid_rows: InvalidRows::Skip,
        },
    )
    .unwrap();
    assert_eq!(c.rows.iter().map(|r| r.line).collect::<Vec<_>>(), [2, 7]);
    assert_eq!(
        c.skipped.iter().map(|r| r.line).collect::<Vec<_>>(),
        [3, 5, 6]
    );
    // Many bad rows: all counted, the first ROWS_SHOWN listed.
    let mut t = String::from("a,x,y,z\n");
    for _ in 0..100 {
        t += "0,1,2,\n";
    }
    let DriverError::Rows { count, rows, .. } = read(m, &t).unwrap_err() else {
        panic!()
    };
    assert_eq!((count, rows.len()), (100, ROWS_SHOWN));
}

#[test]
fn mappings_are_checked() {
    let t = "a,x,y,z\n0,1,2,3\n";
    let bad_map = |m: &str| Mapping::from_json("map.json", m).unwrap_err().to_string();
    assert!(bad_map(r#"{"joint":["a"]}"#).contains("unknown field `joint`"));
    assert!(bad_map(r#"{"separator":"|"}"#).contains("map.json:1: not a column mapping"));
    assert!(bad_map(r#"{"rotation":{"kind":"euler","columns":["a","b","c"],"sequence":"XXY","frame":"intrinsic"}}"#).contains("Euler sequence \"XXY\""));
    assert!(
        bad_map(r#"{"joints":["a"],"units":{"joints":["rad","m"]}}"#)
            .contains("2 units for 1 joints")
    );
    assert!(
        bad_map(r#"{"header":false,"joints":["a"],"position":[1,2,3]}"#).contains("no header row")
    );
    assert!(bad_map(r#"{"joints":[0]}"#).contains("count from 1"));
    assert!(bad_map(r#"{"position":[["x","y","z"],["u","v","w"]],"rotation":{"kind":"matrix","columns":[1,2,3,4,5,6,7,8,9]}}"#).contains("2 position triples with a rotation"));
    let m = r#"{"joints":["a"],"position":["x","y","z"]}"#;
    assert!(
        err(m, "a,x,y,z,extra\n0,1,2,3,4\n")
            .contains(r#"unknown column(s) ["extra"] (map them or list them under "ignore")"#)
    );
    assert!(err(m, "a,x,y,z,x\n").contains("column x appears twice"));
    assert!(
        err(r#"{"joints":["a","a"],"position":["x","y","z"]}"#, t)
            .contains("column a is mapped twice")
    );
    assert!(
        err(r#"{"joints":[9],"position":["x","y","z"]}"#, t)
            .contains("reads column 9, the header has 4")
    );
    assert!(err("{}", "a,x,y,z\n").contains("no joint columns q1"));
    assert!(err("{}", "").contains("empty, not even a header row"));
    assert!(err("{}", "q1,x,y,z\n").contains("t.csv: no rows"));
    assert!(err("{}", "q1,x,y\n").contains("lacks the position columns"));
    assert!(err("{}", "q1,x,y,z,qw,qx,qy\n").contains("one set only"));
}

#[test]
fn hostile_input_is_an_error_not_a_panic() {
    // A line over the cap, with or without a header before it.
    let long = "1,".repeat(crate::MAX_LINE_BYTES / 2 + 1);
    let e = err("{}", &long);
    assert!(
        e.contains("t.csv:1: the line is longer than 1048576 bytes"),
        "{e}"
    );
    assert!(err("{}", &format!("q1,x,y,z\n{long}\n")).contains("t.csv:2: the line is longer"));
    // Binary: a header that is not text, a row that is not.
    let e = read_bytes(b"\xff\xfe\x00q1,x\n");
    assert!(
        e.contains("t.csv:1: the header row: the line is not UTF-8 text"),
        "{e}"
    );
    let e = read_bytes(b"q1,x,y,z\n0,\xff,0,0\n");
    assert!(e.contains("t.csv:2: the line is not UTF-8 text"), "{e}");
    // A column position far beyond any row, without a header: every row too short, no
    // allocation by the declared count.
    let m = r#"{"header":false,"joints":[1000000000],"position":[1,2,3]}"#;
    assert!(err(m, "0,1,2\n").contains("3 columns, the mapping reads column 1000000000"));
    // A header of many columns: refused as unknown, not a crash.
    let wide = format!(
        "q1,x,y,z,{}\n",
        (0..100_000)
            .map(|i| format!("c{i}"))
            .collect::<Vec<_>>()
            .join(",")
    );
    assert!(err("{}", &wide).contains("unknown column(s)"));
    // Rotations that are not rotations.
    assert!(err("{}", "q1,x,y,z,qw,qx,qy,qz\n0,0,0,0,2,0,0,0\n").contains("has norm 2"));
    assert!(
        err(
            "{}",
            "q1,x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33\n0,0,0,0,1,0,0,0,1,0,0,0,-1\n"
        )
        .contains("t.csv:2:")
    );
    assert!(err("{}", "q1,x,y,z\n0,1e400,0,0\n").contains("column x = 1e400 is not finite"));
}

fn read_bytes(bytes: &[u8]) -> String {
    Campaign::from_reader("t.csv", bytes, &Mapping::plain(), ReadOptions::default())
        .unwrap_err()
        .to_string()
}

#[test]
fn a_byte_order_mark_before_the_header_is_dropped_only_there() {
    let plain = Mapping::plain();
    let table = "\u{feff}q1,x,y,z\n0.5,1,2,3\n";
    let c = Campaign::from_reader("t.csv", table.as_bytes(), &plain, ReadOptions::default())
        .expect("a BOM before the header is not part of the first column's name");
    assert_eq!(c.format.joints, vec!["q1".to_owned()]);
    assert_eq!(c.rows.len(), 1);
    assert_eq!(c.rows[0].joints, vec![0.5]);
    // Anywhere else it is text, and a row that starts with it is not a number.
    let table = "q1,x,y,z\n\u{feff}0.5,1,2,3\n";
    let e = Campaign::from_reader("t.csv", table.as_bytes(), &plain, ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("t.csv:2: "), "{e}");
}
