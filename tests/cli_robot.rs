//! `robot fk` and `robot ik`: JSON shape, round trip through the command
//! line, exit codes (0 ok, 1 unreachable, 2 malformed input).

use std::process::{Command, Output};

fn panelshield(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_panelshield"))
        .args(args)
        .output()
        .expect("run panelshield")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&o.stdout)))
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn join(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn fk_json_shape_and_zero_pose() {
    let o = panelshield(&[
        "--format",
        "json",
        "robot",
        "fk",
        "--model",
        "ur3",
        "--joints",
        "0,0,0,0,0,0",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = json(&o);
    let p = numbers(&v["position"]);
    // The pendant's zero pose of a UR3: (−456.9, −194.25, 66.55) mm.
    for (a, b) in p.iter().zip([-0.4569, -0.19425, 0.06655]) {
        assert!((a - b).abs() < 1e-12, "{p:?}");
    }
    assert_eq!(numbers(&v["rotation_vector"]).len(), 3);
    let m = v["matrix"].as_array().unwrap();
    assert_eq!(m.len(), 4);
    assert_eq!(numbers(&m[3]), vec![0.0, 0.0, 0.0, 1.0]);
    assert_eq!(numbers(&m[0])[3], p[0]);
}

#[test]
fn fk_then_ik_round_trip() {
    let q = [0.3, -1.2, 1.4, -1.7, -1.5, 0.2];
    for model in ["ur3", "ur3e"] {
        for tcp in [None, Some("0,0,0.12,0,0,0.5")] {
            let mut args = vec!["--format", "json", "robot", "fk", "--model", model];
            let joints = join(&q);
            args.extend(["--joints", &joints]);
            if let Some(t) = tcp {
                args.extend(["--tcp", t]);
            }
            let fk = json(&panelshield(&args));
            let pose: Vec<f64> = numbers(&fk["position"])
                .into_iter()
                .chain(numbers(&fk["rotation_vector"]))
                .collect();
            let pose = join(&pose);
            let mut args = vec![
                "--format", "json", "robot", "ik", "--model", model, "--pose", &pose, "--seed",
                &joints,
            ];
            if let Some(t) = tcp {
                args.extend(["--tcp", t]);
            }
            let o = panelshield(&args);
            assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
            let v = json(&o);
            let sols = v["solutions"].as_array().unwrap();
            assert!(!sols.is_empty() && sols.len() <= 8);
            let sel = numbers(&v["selected"]);
            assert_eq!(sel, numbers(&sols[0]));
            for (a, b) in sel.iter().zip(q) {
                assert!((a - b).abs() < 1e-9, "{model} {tcp:?}: {sel:?}");
            }
        }
    }
}

#[test]
fn ik_human_output_lists_solutions() {
    let o = panelshield(&[
        "robot",
        "ik",
        "--model",
        "ur3e",
        "--pose",
        "-0.3,-0.2,0.3,0,3.14159,0",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("solution(s)") && out.contains("(selected"),
        "{out}"
    );
}

#[test]
fn unreachable_exits_1() {
    let o = panelshield(&[
        "--format",
        "json",
        "robot",
        "ik",
        "--model",
        "ur3",
        "--pose",
        "2,0,0,0,0,0",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v = json(&o);
    assert_eq!(v["solutions"], serde_json::json!([]));
    assert!(v["selected"].is_null());
    assert!(v["unreachable"].as_str().unwrap().contains("reach"));
    let o = panelshield(&["robot", "ik", "--model", "ur3", "--pose", "2,0,0,0,0,0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stdout).contains("unreachable"));
}

#[test]
fn malformed_input_exits_2_and_names_the_value() {
    let cases: [(&[&str], &str); 6] = [
        (
            &["robot", "fk", "--model", "ur3", "--joints", "0,0,0"],
            "6 comma-separated",
        ),
        (
            &["robot", "fk", "--model", "ur3", "--joints", "0,0,x,0,0,0"],
            "value 3",
        ),
        (
            &["robot", "fk", "--model", "ur3", "--joints", "0,0,0,0,NaN,0"],
            "value 5",
        ),
        (
            &["robot", "fk", "--model", "ur5", "--joints", "0,0,0,0,0,0"],
            "ur5",
        ),
        (
            &[
                "robot",
                "ik",
                "--model",
                "ur3",
                "--pose",
                "0.3,0.1,0.2,0,0,inf",
            ],
            "value 6",
        ),
        (
            &[
                "robot",
                "ik",
                "--model",
                "ur3",
                "--pose",
                "0.3,0.1,0.2,0,0,0",
                "--seed",
                "1,2",
            ],
            "--seed",
        ),
    ];
    for (args, needle) in cases {
        let o = panelshield(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stdout));
        assert!(
            text(&o.stderr).contains(needle),
            "{args:?}: {}",
            text(&o.stderr)
        );
    }
}
