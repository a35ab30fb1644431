//! The `msqs` binary as a user runs it.
use serde_json::Value;
use std::process::Command;

fn msqs(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_msqs"))
        .args(args)
        .output()
        .expect("run msqs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const PAPER_LINE: [&str; 11] = [
    "element",
    "--horizontal-span",
    "325",
    "--vertical-span",
    "350",
    "--length",
    "500",
    "--ea",
    "9.8175e9",
    "--weight",
    "2877.245",
];

#[test]
fn element_json_has_the_documented_keys() {
    let mut args = PAPER_LINE.to_vec();
    args.extend(["--json", "--profile", "10"]);
    let (code, out, err) = msqs(&args);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    for key in [
        "H",
        "V",
        "HA",
        "VA",
        "LB",
        "regime",
        "K_fairlead",
        "iterations",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {out}");
    }
    assert!((v["H"].as_f64().unwrap() - 615_676.957).abs() < 1.0);
    let profile = v["profile"].as_array().unwrap();
    assert_eq!(profile.len(), 10);
    let last = &profile[9];
    assert!((last["x"].as_f64().unwrap() - 325.0).abs() < 1e-6);
    assert!((last["z"].as_f64().unwrap() - 350.0).abs() < 1e-6);
}

#[test]
fn element_table_names_the_regime() {
    let (code, out, _) = msqs(&PAPER_LINE);
    assert_eq!(code, 0);
    assert!(out.contains("fully suspended"), "{out}");
    assert!(out.contains("T_fair"), "{out}");
}

#[test]
fn cases_file_gives_one_result_per_case() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/single_line.json");
    let (code, out, err) = msqs(&["element", "--cases", path, "--json"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("solved 64 of 64 cases"), "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 64);
    for r in results {
        for key in ["id", "H", "V", "HA", "VA", "LB", "regime", "K_fairlead"] {
            assert!(r.get(key).is_some(), "missing {key} in {r}");
        }
    }
}

#[test]
fn bad_cases_are_reported_per_case() {
    let dir = std::env::temp_dir().join(format!("msqs-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cases.json");
    std::fs::write(
        &path,
        r#"{"cases": [
            {"id": "ok", "l": 325, "h": 350, "L": 500, "EA": 9.8175e9, "W": 2877.245, "CB": 0, "anchor_on_seabed": false},
            {"id": "negative_L", "l": 325, "h": 350, "L": -5, "EA": 9.8175e9, "W": 2877.245, "CB": 0, "anchor_on_seabed": false},
            {"id": "missing_W", "l": 325, "h": 350, "L": 500, "EA": 9.8175e9, "CB": 0, "anchor_on_seabed": false}
        ]}"#,
    )
    .unwrap();
    let (code, out, err) = msqs(&["element", "--cases", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 1, "a file with failed cases exits 1");
    assert!(err.contains("solved 1 of 3 cases"), "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let r = v["results"].as_array().unwrap();
    assert!(r[0].get("error").is_none());
    assert!(r[1]["error"]
        .as_str()
        .unwrap()
        .contains("unstretched length L must be positive"));
    assert!(r[2]["error"].as_str().unwrap().contains("`W`"));
}

#[test]
fn bad_arguments_are_clear_errors() {
    let (code, _, err) = msqs(&[
        "element",
        "--horizontal-span",
        "-1",
        "--vertical-span",
        "1",
        "--length",
        "2",
        "--ea",
        "1e9",
        "--weight",
        "1",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("horizontal span l must be >= 0"), "{err}");
    let (code, _, err) = msqs(&["element", "--horizontal-span", "1"]);
    assert_ne!(code, 0);
    assert!(err.contains("required"), "{err}");
}
