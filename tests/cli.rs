//! The `msqs` binary as a user runs it.
use serde_json::Value;
use std::process::Command;

pub(crate) fn msqs(args: &[&str]) -> (i32, String, String) {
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

fn deck(name: &str) -> String {
    format!("{}/tests/data/decks/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn solve_json_has_the_documented_keys() {
    let (code, out, err) = msqs(&["solve", &deck("fig4.map"), "--json", "--profile", "5"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let nodes = v["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), 4);
    for key in ["id", "kind", "x", "y", "z", "Fx", "Fy", "Fz"] {
        assert!(nodes[0].get(key).is_some(), "node key {key}");
    }
    let elements = v["elements"].as_array().unwrap();
    assert_eq!(elements.len(), 3);
    for key in [
        "id", "anchor", "fairlead", "l", "h", "L", "H", "V", "HA", "VA", "LB", "T_fair", "T_anch",
    ] {
        assert!(elements[0].get(key).is_some(), "element key {key}");
    }
    assert_eq!(elements[1]["profile"].as_array().unwrap().len(), 5);
    assert!(v["solver"]["iterations"].as_u64().unwrap() > 0);
    assert!(v["solver"]["residual"].as_f64().unwrap() < 1e-9);
    // Fig. 4: node 1 FX = 158,079 N (paper sign: the reaction applied to the node).
    assert!((nodes[0]["Fx"].as_f64().unwrap() - 158_079.4).abs() < 1.0);
}

#[test]
fn solve_pose_moves_the_vessel_nodes() {
    let args = |pose: &str| {
        let (code, out, err) = msqs(&[
            "solve",
            &deck("OC3Hywind_MAP.dat"),
            "--depth",
            "320",
            "--g",
            "9.80665",
            "--json",
            "--pose",
            pose,
        ]);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<Value>(&out).unwrap()
    };
    let moved = args("10,0,0,0,0,90");
    let node2 = &moved["nodes"][1];
    assert_eq!(node2["kind"], "vessel");
    // (5.2, 0, -70) yawed 90 degrees, then surged 10 m: (10, 5.2, -70).
    assert!((node2["x"].as_f64().unwrap() - 10.0).abs() < 1e-9);
    assert!((node2["y"].as_f64().unwrap() - 5.2).abs() < 1e-9);
    let (code, _, err) = msqs(&["solve", &deck("fig4.map"), "--pose", "1,2,3"]);
    assert_eq!(code, 2);
    assert!(err.contains("x,y,z,roll,pitch,yaw"), "{err}");
}

#[test]
fn solve_table_and_plot() {
    let dir = std::env::temp_dir().join(format!("msqs-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("fig8.svg");
    let (code, out, err) = msqs(&["solve", &deck("fig8.map"), "--plot", svg.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("T_fair [N]") && out.contains("outer Newton iterations"),
        "{out}"
    );
    assert!(err.contains("node 2: X and FX are both `#`"), "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.matches("<polyline").count() == 18);
    for (plot, why) in [
        ("x.pdf", "unsupported extension .pdf"),
        ("x", "no extension"),
    ] {
        let (code, _, err) = msqs(&["solve", &deck("fig8.map"), "--plot", plot]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(&format!("--plot {plot}: {why}"))
                && err.contains("the supported formats are FILE.svg and FILE.png"),
            "{err}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--plot FILE.png`: the SVG's figure at 2 pixels per SVG pixel (rounded), with its lines and its text
/// (the font is built into msqs: the title's pixels are there on a machine without fonts).
#[cfg(feature = "png")]
#[test]
fn solve_plot_png_is_the_svg_rasterised() {
    use resvg::tiny_skia::Pixmap;
    let dir = std::env::temp_dir().join(format!("msqs-plot-png-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (svg, png) = (dir.join("fig8.svg"), dir.join("fig8.PNG"));
    for path in [&svg, &png] {
        let (code, _, err) = msqs(&["solve", &deck("fig8.map"), "--plot", path.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("wrote the profile plot to"), "{err}");
    }
    let text = std::fs::read_to_string(&svg).unwrap();
    let attribute = |name: &str| -> u32 {
        let start = text.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        let value: f64 = text[start..start + text[start..].find('"').unwrap()]
            .parse()
            .unwrap();
        (2.0 * value).round() as u32
    };
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "a PNG signature");
    let image = Pixmap::decode_png(&bytes).expect("a PNG that decodes");
    assert_eq!(
        (image.width(), image.height()),
        (attribute("width"), attribute("height"))
    );
    let (w, pixels) = (image.width() as usize, image.pixels());
    assert!(
        pixels.iter().all(|p| p.alpha() == 255),
        "opaque (a white background)"
    );
    let white = pixels
        .iter()
        .filter(|p| (p.red(), p.green(), p.blue()) == (255, 255, 255))
        .count();
    assert!(
        white < pixels.len() * 99 / 100,
        "not an empty canvas: {white} white"
    );
    // The line colours of src/cli/plot.rs (#1f77b4 blue, #d62728 red, #2ca02c green).
    for (r, g, b) in [(0x1f, 0x77, 0xb4), (0xd6, 0x27, 0x28), (0x2c, 0xa0, 0x2c)] {
        assert!(
            pixels
                .iter()
                .any(|p| (p.red(), p.green(), p.blue()) == (r, g, b)),
            "a line in #{r:02x}{g:02x}{b:02x}"
        );
    }
    // The title "msqs: DECK" (black, 14 px at y = 22) is alone above y = 30: its text is drawn.
    let dark_in_title = pixels[..30 * 2 * w]
        .iter()
        .filter(|p| p.red() < 100 && p.green() < 100 && p.blue() < 100)
        .count();
    assert!(
        dark_in_title > 500,
        "the title's text: {dark_in_title} dark pixels"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_reports_unknowns_and_equations() {
    let (code, out, err) = msqs(&["check", &deck("fig4.map")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("unknowns (5): node 2 X, node 2 Y, node 2 Z, element 2 L, element 3 L"));
    assert!(out.contains("equations (5): node 2 FX, node 2 FY, node 2 FZ, node 3 FZ, node 4 FZ"));
}

#[test]
fn bad_decks_are_errors_with_their_reason() {
    let dir = std::env::temp_dir().join(format!("msqs-decks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Fig. 4 with node 3's FZ left to the solver: one equation short.
    let text = std::fs::read_to_string(deck("fig4.map")).unwrap().replace(
        "3 Vessel 20 20 -10 0 0 # # 500000",
        "3 Vessel 20 20 -10 0 0 # # #",
    );
    let short = dir.join("short.map");
    std::fs::write(&short, text).unwrap();
    let (code, _, err) = msqs(&["check", short.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("5 unknowns but 4 equations"), "{err}");
    assert!(
        err.contains("node 2 X") && err.contains("node 4 FZ"),
        "{err}"
    );
    let (code, _, err) = msqs(&["solve", &deck("OC3Hywind_MAP.dat")]);
    assert_eq!(code, 2);
    assert!(err.contains("--depth"), "{err}");
    let (code, _, err) = msqs(&["solve", "/nonexistent.map"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn bench_quick_writes_a_report_and_a_plot() {
    let dir = std::env::temp_dir().join(format!("msqs-bench-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, out, err) = msqs(&["bench", "--quick", "--write", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(err.contains("wrote"), "says what it wrote: {err}");
    let md = std::fs::read_to_string(dir.join("benchmarks.md")).expect("benchmarks.md");
    // It names the command that made it, the machine, and every quick scene and tolerance.
    assert!(md.contains("bench --quick --write"), "{md}");
    assert!(md.contains("- machine: "), "{md}");
    for scene in ["OC3 Hywind", "Fig. 4", "Fig. 8", "chain N = 10"] {
        assert!(md.contains(&format!("### {scene} (")), "{scene} missing");
    }
    for tol in [
        "| 1e-4 |",
        "| 1e-8 |",
        "| 1e-12 |",
        "| default (1e-10 / 1e-9) |",
    ] {
        assert!(md.contains(tol), "{tol} missing");
    }
    // Every headline row has a measured time and error (no NaN, no inf).
    assert!(!md.contains("NaN") && !md.contains("| inf"), "{md}");
    let svg = std::fs::read_to_string(dir.join("benchmarks.svg")).expect("benchmarks.svg");
    assert!(svg.starts_with("<svg") && svg.matches("<polyline").count() >= 8);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_decks_are_solvable_decks() {
    let dir = std::env::temp_dir().join(format!("msqs-bench-decks-{}", std::process::id()));
    let (code, _, err) = msqs(&["bench", "--decks", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for deck in ["spread12.map", "chain10.map"] {
        let path = dir.join(deck);
        let (code, out, err) = msqs(&["solve", path.to_str().unwrap(), "--json"]);
        assert_eq!(code, 0, "{deck}: {err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        assert!(v["elements"].as_array().is_some_and(|e| !e.is_empty()));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    use std::process::Stdio;
    let element = [&PAPER_LINE[..], &["--json", "--profile", "20000"]].concat();
    let cases: [&[&str]; 3] = [
        &["solve", &deck("fig4.map"), "--json", "--profile", "5000"],
        &["solve", &deck("fig4.map"), "--profile", "5000"],
        &element,
    ];
    for args in cases {
        let mut child = Command::new(env!("CARGO_BIN_EXE_msqs"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run msqs");
        // Close the read end before msqs writes (it solves first; the output is far larger
        // than a pipe's buffer either way).
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe"),
            "{args:?}: {err}"
        );
        let code = out.status.code();
        assert!(
            matches!(code, Some(0) | Some(141)),
            "{args:?}: {code:?} {err}"
        );
    }
}

#[test]
fn negative_numbers_after_options() {
    let (code, out, err) = msqs(&[
        "solve",
        &deck("OC3Hywind_MAP.dat"),
        "--depth",
        "320",
        "--json",
        "--pose",
        "-3.5,1,0,0,0,0",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    // Node 2 (5.2, 0, -70) surged by -3.5 m and swayed by 1 m.
    assert!((v["nodes"][1]["x"].as_f64().unwrap() - 1.7).abs() < 1e-9);
    assert!((v["nodes"][1]["y"].as_f64().unwrap() - 1.0).abs() < 1e-9);
    // A negative depth or tolerance is read as a number and refused for what it is.
    let (code, _, err) = msqs(&["solve", &deck("fig4.map"), "--depth", "-5"]);
    assert_eq!(code, 2);
    assert!(!err.contains("unexpected argument"), "{err}");
    let (code, _, err) = msqs(&["solve", &deck("fig4.map"), "--tolerance", "-1e-9"]);
    assert_eq!(code, 2);
    assert!(err.contains("--tolerance must be in (0, 1)"), "{err}");
}

#[test]
fn element_exit_codes_tell_a_failed_solve_from_bad_arguments() {
    let mut args = PAPER_LINE.to_vec();
    args.extend(["--max-iterations", "1"]);
    let (code, _, err) = msqs(&args);
    assert_eq!(code, 1, "a solve that does not converge exits 1: {err}");
    assert!(err.contains("did not converge"), "{err}");
    let mut args = PAPER_LINE.to_vec();
    args.extend(["--length", "-5"]);
    let (code, _, err) = msqs(&args);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn element_takes_negative_numbers_with_exponents() {
    let (code, out, err) = msqs(&[
        "element",
        "--horizontal-span",
        "300",
        "--vertical-span",
        "-1.5e2",
        "--length",
        "400",
        "--ea",
        "1e9",
        "--weight",
        "-1.2e2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(serde_json::from_str::<Value>(&out).is_ok(), "{out}");
}

/// Runs msqs under a 3 GB address-space limit (`ulimit -v`): an input over the caps must be
/// refused before it allocates that much.
fn msqs_limited(args: &[&str]) -> (i32, String, String, f64) {
    let t0 = std::time::Instant::now();
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 3000000 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_msqs"))
        .args(args)
        .output()
        .expect("run msqs under sh");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        t0.elapsed().as_secs_f64(),
    )
}

#[test]
fn a_million_repeat_angles_are_refused_at_once() {
    let dir = std::env::temp_dir().join(format!("msqs-caps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let angles: Vec<String> = (1..=1_000_000)
        .map(|k| format!("{}", k % 359 + 1))
        .collect();
    let text = std::fs::read_to_string(deck("OC3Hywind_MAP.dat"))
        .unwrap()
        .replace("repeat 240 120", &format!("repeat {}", angles.join(" ")));
    let path = dir.join("repeat.dat");
    std::fs::write(&path, text).unwrap();
    for command in ["check", "solve"] {
        let (code, _, err, seconds) =
            msqs_limited(&[command, path.to_str().unwrap(), "--depth", "320"]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("at most 1000 repeat angles (copies) in all, the deck has 1000000")
                && err.contains("column"),
            "{err}"
        );
        assert!(seconds < 10.0, "{seconds} s");
    }
    // Few angles but a large pattern: the total node count is capped.
    let rows: String = (3..=40_000)
        .map(|k| format!("{k} Connect #{k} #0 #-100 0 0 0 0 0\n"))
        .collect();
    let text = std::fs::read_to_string(deck("OC3Hywind_MAP.dat"))
        .unwrap()
        .replace("repeat 240 120", "repeat 90 180")
        .replacen(
            "---------------------- LINE PROPERTIES",
            &format!("{rows}---------------------- LINE PROPERTIES"),
            1,
        );
    std::fs::write(&path, text).unwrap();
    let (code, _, err, _) = msqs_limited(&["check", path.to_str().unwrap(), "--depth", "320"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("at most 100000 nodes with the repeat copies")
            && err.contains("120000 in all"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_million_profile_points_are_refused_at_once() {
    let (code, _, err, seconds) =
        msqs_limited(&["solve", &deck("fig4.map"), "--profile", "1000000", "--json"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("at most 100000 points per element"), "{err}");
    assert!(seconds < 10.0, "{seconds} s");
    let mut args = PAPER_LINE.to_vec();
    args.extend(["--profile", "1000000", "--json"]);
    let (code, _, err, _) = msqs_limited(&args);
    assert_eq!(code, 2, "{err}");
    // The cap itself is cheap: fig4's 3 x 100,000 points are written as they are made.
    let (code, out, err, _) =
        msqs_limited(&["solve", &deck("fig4.map"), "--profile", "100000", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        v["elements"][2]["profile"].as_array().unwrap().len(),
        100_000
    );
}

#[test]
fn invalid_utf8_in_a_deck_is_located() {
    let dir = std::env::temp_dir().join(format!("msqs-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bytes = std::fs::read(deck("fig4.map")).unwrap();
    // A Latin-1 degree sign (0xb0) after "ok, " on a new third line: line 3, column 5.
    let second_line_end = bytes
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == b'\n')
        .nth(1)
        .unwrap()
        .0;
    let insert: &[u8] = b"ok, \xb0C\n";
    bytes.splice(
        second_line_end + 1..second_line_end + 1,
        insert.iter().copied(),
    );
    let path = dir.join("latin1.map");
    std::fs::write(&path, bytes).unwrap();
    let (code, _, err) = msqs(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("deck line 3, column 5: expected UTF-8") && err.contains("\\xb0"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn numbers_in_messages_are_short() {
    let line = |span: &str, ea: &str, seabed: bool| {
        let mut args = vec![
            "element",
            "--horizontal-span",
            "300",
            "--vertical-span",
            span,
            "--length",
            "400",
            "--ea",
            ea,
            "--weight",
            "100",
        ];
        if seabed {
            args.push("--on-seabed");
        }
        msqs(&args)
    };
    let (code, _, err) = line("-0.000001036146500155155", "1e9", true);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("the fairlead is 1.036e-6 m below it"), "{err}");
    let (code, _, err) = line("10", "-1e300", false);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("got -1e300") && err.len() < 200, "{err}");
}
