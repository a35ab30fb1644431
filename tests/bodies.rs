//! Several rigid bodies (BODIES): the deck section and its errors, where a pose puts a body's
//! nodes, each body's load, and the coupled body stiffness against central differences of
//! the solver's own loads, for one body and for several.
#![allow(non_snake_case)]
#![allow(clippy::needless_range_loop)] // matrices read best with indices

use msqs::body::{body_loads, coupling, place_bodies, references};
use msqs::deck::{self, BodyId};
use msqs::equilibrium::Equilibrium;
use msqs::model::{EnvironmentSettings, System};
use msqs::vessel::Pose;
use serde_json::Value;

use crate::cli::msqs;

fn deck_path(name: &str) -> String {
    format!("{}/tests/data/decks/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn deck_text(name: &str) -> String {
    let path = deck_path(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn system(text: &str, depth: Option<f64>) -> System {
    let parsed = deck::parse(text).expect("deck parses");
    let env = EnvironmentSettings {
        depth,
        ..Default::default()
    };
    let mut warnings = Vec::new();
    let mut system = System::from_deck(&parsed.deck, &env, &mut warnings).expect("system");
    system.settings.tolerance = 1e-13; // differences of loads need tight solves
    system
}

fn pose(q: [f64; 6]) -> Pose {
    Pose {
        translation: [q[0], q[1], q[2]],
        rotation: [q[3], q[4], q[5]],
    }
}

/// exp([w]x) by Rodrigues' formula.
fn rotation_vector(w: [f64; 3]) -> [[f64; 3]; 3] {
    let angle = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if angle == 0.0 {
        return r;
    }
    let k = w.map(|x| x / angle);
    let (s, c) = angle.sin_cos();
    let cross = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    for i in 0..3 {
        for j in 0..3 {
            let delta = if i == j { 1.0 } else { 0.0 };
            r[i][j] = c * delta + s * cross[i][j] + (1.0 - c) * k[i] * k[j];
        }
    }
    r
}

/// The coupled 6M x 6M stiffness by central differences (Richardson) of the body loads: body
/// j moved rigidly about its displaced reference point by translation steps of 1e-3 m and
/// exact small rotations of 1e-5 rad about the global axes, the other bodies where they are.
fn fd_coupled(system: &System, poses: &[Pose]) -> Vec<Vec<f64>> {
    let mut eq = Equilibrium::new(system.clone());
    place_bodies(&mut eq, poses).unwrap();
    eq.solve().unwrap();
    let placed: Vec<[f64; 3]> = eq.positions().to_vec();
    let refs = references(system, poses);
    let n = 6 * system.bodies.len();
    let mut K = vec![vec![0.0; n]; n];
    for (j, body) in system.bodies.iter().enumerate() {
        for d in 0..6 {
            let mut load_at = |h: f64| -> Vec<f64> {
                let mut q = [0.0; 6];
                q[d] = h;
                let r = rotation_vector([q[3], q[4], q[5]]);
                let c = refs[j];
                for &k in &body.nodes {
                    let arm = [0, 1, 2].map(|i| placed[k][i] - c[i]);
                    let p = [0, 1, 2]
                        .map(|i| c[i] + q[i] + (0..3).map(|m| r[i][m] * arm[m]).sum::<f64>());
                    eq.set_position(k, p).unwrap();
                }
                let s = eq.solve().unwrap();
                let mut moved = refs.clone();
                for i in 0..3 {
                    moved[j][i] += q[i];
                }
                body_loads(&s, system, &moved).concat()
            };
            let step = if d < 3 { 1e-3 } else { 1e-5 };
            let mut derivative = |h: f64| {
                let (plus, minus) = (load_at(h), load_at(-h));
                (0..n)
                    .map(|i| -(plus[i] - minus[i]) / (2.0 * h))
                    .collect::<Vec<_>>()
            };
            let (coarse, fine) = (derivative(step), derivative(step / 2.0));
            for i in 0..n {
                K[i][6 * j + d] = (4.0 * fine[i] - coarse[i]) / 3.0;
            }
        }
        // Back to the pose.
        for &k in &body.nodes {
            eq.set_position(k, placed[k]).unwrap();
        }
    }
    K
}

fn analytic_coupled(system: &System, poses: &[Pose]) -> msqs::body::CoupledStiffness {
    let mut eq = Equilibrium::new(system.clone());
    place_bodies(&mut eq, poses).unwrap();
    eq.solve().unwrap();
    let refs = references(system, poses);
    eq.linearise().unwrap().coupled_stiffness(&refs).unwrap()
}

/// max |a - b| over each 6-row band of body i, relative to the largest |b| in that band,
/// separately for the force rows and the moment rows (they differ by ~100 m in scale).
fn worst_relative(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let mut worst: f64 = 0.0;
    for band in (0..a.len()).step_by(3) {
        let rows = band..band + 3;
        let scale = rows
            .clone()
            .flat_map(|r| b[r].iter().map(|v| v.abs()))
            .fold(0.0, f64::max);
        for r in rows {
            for c in 0..a.len() {
                worst = worst.max((a[r][c] - b[r][c]).abs() / scale);
            }
        }
    }
    worst
}

#[test]
fn three_bodies_coupled_stiffness_equals_central_differences() {
    let s = system(&deck_text("three_bodies.map"), None);
    assert_eq!(s.bodies.len(), 3);
    for poses in [
        vec![Pose::default(); 3],
        vec![
            pose([6.0, -2.0, 0.5, 0.02, -0.03, 0.05]),
            pose([-4.0, 3.0, -0.3, -0.01, 0.04, -0.08]),
            pose([2.0, 1.0, 0.2, 0.03, 0.02, 0.1]),
        ],
    ] {
        let k = analytic_coupled(&s, &poses);
        let fd = fd_coupled(&s, &poses);
        let rel = worst_relative(&k.dense(), &fd);
        assert!(
            rel <= 1e-6,
            "coupled K differs from central differences by {rel:.2e} at {poses:?}"
        );
        // Bodies 1 and east share no line and no unknown: their blocks are not stored, and
        // moving one does not change the other's load.
        assert!(k.block(0, 2).is_none() && k.block(2, 0).is_none());
        // (Up to the differences' noise: solves to 1e-13 of the force scale.)
        let row_scale = |r: usize| fd[r].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for r in 0..6 {
            for c in 12..18 {
                assert!(
                    fd[r][c].abs() <= 1e-8 * row_scale(r),
                    "{r} {c}: {}",
                    fd[r][c]
                );
                assert!(
                    fd[c][r].abs() <= 1e-8 * row_scale(c),
                    "{c} {r}: {}",
                    fd[c][r]
                );
            }
        }
    }
}

#[test]
fn one_body_coupled_stiffness_equals_central_differences() {
    for (name, depth, q) in [
        (
            "OC3Hywind_MAP.dat",
            Some(320.0),
            [8.0, -3.0, 1.0, 0.05, -0.04, 0.3],
        ),
        ("fig4.map", None, [3.0, 1.0, 0.0, 0.02, 0.03, 0.1]),
        (
            "clump_on_seabed.map",
            None,
            [3.0, -2.0, 0.5, 0.01, 0.0, 0.02],
        ),
    ] {
        let s = system(&deck_text(name), depth);
        assert_eq!(s.bodies.len(), 1, "{name}");
        assert_eq!(s.bodies[0].id, BodyId::Number(1));
        assert_eq!(s.bodies[0].nodes, s.vessel_nodes());
        let poses = [pose(q)];
        let analytic = analytic_coupled(&s, &poses).dense();
        let differences = fd_coupled(&s, &poses);
        let rel = worst_relative(&analytic, &differences);
        assert!(
            rel <= 1e-6,
            "{name}: K_body differs from central differences by {rel:.2e}"
        );
    }
}

#[test]
fn a_pose_turns_a_body_about_its_reference_point() {
    let s = system(&deck_text("three_bodies.map"), None);
    let mut eq = Equilibrium::new(s.clone());
    let quarter = std::f64::consts::FRAC_PI_2;
    let poses = [
        Pose::default(),
        pose([1.0, 2.0, 0.0, 0.0, 0.0, quarter]),
        Pose::default(),
    ];
    place_bodies(&mut eq, &poses).unwrap();
    // Node 4 of body 2 is 5 m east of its reference point (600, 0, 0): a quarter turn puts it
    // 5 m north of the displaced reference point (601, 2, 0).
    let p = eq.positions()[3];
    assert!((p[0] - 601.0).abs() < 1e-12 && (p[1] - 7.0).abs() < 1e-12 && p[2] == -20.0);
    assert_eq!(eq.positions()[0], s.nodes[0].position); // body 1 stays
    assert_eq!(s.bodies[1].reference_at(&poses[1]), [601.0, 2.0, 0.0]);
}

#[test]
fn coupling_follows_lines_and_shared_unknowns() {
    let s = system(&deck_text("three_bodies.map"), None);
    // 1-2 share a line; 2-east share the buoy (a Connect node) between their two lines.
    assert_eq!(coupling(&s), vec![vec![0, 1], vec![0, 1, 2], vec![1, 2]]);
}

#[test]
fn repeat_copies_join_their_originals_body() {
    let mut text = deck_text("OC3Hywind_MAP.dat");
    let at = text.find("---------------------- SOLVER OPTIONS").unwrap();
    text.insert_str(
        at,
        "---- BODIES ----\nBody X Y Z Nodes\n(-) (m) (m) (m) (-)\nspar 0 0 0 2\n",
    );
    let s = system(&text, Some(320.0));
    assert_eq!(s.bodies.len(), 1);
    assert_eq!(s.bodies[0].id, BodyId::Name("spar".into()));
    assert_eq!(s.bodies[0].nodes, vec![1, 3, 5]);
}

/// The three-body deck with its BODIES rows replaced by `rows`.
fn with_bodies(rows: &str) -> String {
    let text = deck_text("three_bodies.map");
    let start = text.find("---------------------- BODIES").unwrap();
    let end = text.find("---------------------- SOLVER OPTIONS").unwrap();
    format!(
        "{}---- BODIES ----\nBody X Y Z Nodes\n{rows}{}",
        &text[..start],
        &text[end..]
    )
}

#[test]
fn bodies_errors_point_at_the_problem() {
    let cases = [
        (
            "1 0 0 0 1 2 3\n1 600 0 0 4 5 6 7\n3 1200 0 0 8 9 10\n",
            "body 1 is already on deck line",
        ),
        (
            "1 0 0 0 1 2 3\n2 600 0 0 4 5 6 7 3\n3 1200 0 0 8 9 10\n",
            "node 3 is already in body 1",
        ),
        (
            "1 0 0 0 1 2 3\n2 600 0 0\n3 1200 0 0 4 5 6 7 8 9 10\n",
            "a body needs at least one node",
        ),
        (
            "1 0 0 0 1 2 3 11\n2 600 0 0 4 5 6 7\n3 1200 0 0 8 9 10\n",
            "node 11 is a Fix node",
        ),
        (
            "1 0 0 0 1 2 3\n2 600 0 0 4 5 6 7\n",
            "Vessel node 8 belongs to no body",
        ),
        (
            "1 0 0 0 1 2 3\n2x 600 0 0 4 5 6 7\n3 1200 0 0 8 9 10\n",
            "expected a body id",
        ),
        (
            "1 0 0 0 1 2 3\n0 600 0 0 4 5 6 7\n3 1200 0 0 8 9 10\n",
            "expected a body id",
        ),
        ("1 0 0 0 1 2 99\n", "expected a node number from 1 to 17"),
        ("1 0 zero 0 1 2 3\n", "expected a number for 'Y'"),
        ("1 0 0 0 1 2 2 3\n", "node 2 is already in body 1"),
        ("", "expected at least one body in BODIES"),
    ];
    for (rows, wanted) in cases {
        let err = deck::parse(&with_bodies(rows)).expect_err(rows).to_string();
        assert!(err.contains(wanted), "{rows:?}: {err}");
        assert!(err.contains("line "), "{rows:?}: no line in {err}");
    }
}

#[test]
fn cli_moves_bodies_by_id_and_reports_each_body() {
    let path = deck_path("three_bodies.map");
    let (code, out, err) = msqs(&[
        "solve",
        &path,
        "--json",
        "--stiffness",
        "--pose",
        "east=2,1,0,0,0,5",
        "--pose",
        "1=-3,0,0,0,1,0",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let bodies = v["bodies"].as_array().unwrap();
    assert_eq!(bodies.len(), 3);
    assert_eq!(bodies[0]["id"], 1);
    assert_eq!(bodies[2]["id"], "east");
    assert_eq!(
        bodies[2]["reference"],
        serde_json::json!([1202.0, 1.0, 0.0])
    );
    assert_eq!(bodies[0]["reference"], serde_json::json!([-3.0, 0.0, 0.0]));
    assert!(v.get("body_load").is_none(), "body_load is for one body");
    let k = v["stiffness"]["body"].as_array().unwrap();
    assert_eq!(k.len(), 18);
    assert!(k.iter().all(|r| r.as_array().unwrap().len() == 18));
    assert_eq!(
        v["stiffness"]["body_ids"],
        serde_json::json!([1, 2, "east"])
    );
    // The loads agree with the library's at the same poses.
    let s = system(&deck_text("three_bodies.map"), None);
    let poses = [
        pose([-3.0, 0.0, 0.0, 0.0, 1f64.to_radians(), 0.0]),
        Pose::default(),
        pose([2.0, 1.0, 0.0, 0.0, 0.0, 5f64.to_radians()]),
    ];
    let mut eq = Equilibrium::new(s.clone());
    place_bodies(&mut eq, &poses).unwrap();
    let sol = eq.solve().unwrap();
    let refs = references(&s, &poses);
    for (i, load) in body_loads(&sol, &s, &refs).iter().enumerate() {
        for d in 0..6 {
            let cli = bodies[i]["load"][d].as_f64().unwrap();
            assert!(
                (cli - load[d]).abs() <= 1e-6 * load[d].abs().max(1.0),
                "{i} {d}"
            );
        }
    }
}

#[test]
fn cli_pose_errors_are_clear() {
    let path = deck_path("three_bodies.map");
    let (code, out, err) = msqs(&["check", &path]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("bodies (3): 1 (nodes 1 2 3), 2 (nodes 4 5 6 7), east (nodes 8 9 10)"),
        "{out}"
    );
    for (pose, wanted) in [
        ("1,2,3,0,0,0", "the deck has 3 bodies; say which one"),
        (
            "west=1,2,3,0,0,0",
            "the deck has no body \"west\" (its bodies: 1, 2, east)",
        ),
        ("2=1,2,3", "--pose expects six finite numbers"),
    ] {
        let (code, _, err) = msqs(&["solve", &path, "--pose", pose]);
        assert_eq!(code, 2, "{pose}: {err}");
        assert!(err.contains(wanted), "{pose}: {err}");
    }
    let (code, _, err) = msqs(&[
        "solve",
        &path,
        "--pose",
        "2=1,0,0,0,0,0",
        "--pose",
        "2=0,0,0,0,0,0",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("body 2 is moved twice"), "{err}");
    // A deck without BODIES: one body, and a bare --pose moves it (as before).
    let oc3 = deck_path("OC3Hywind_MAP.dat");
    let (code, out, err) = msqs(&[
        "solve",
        &oc3,
        "--depth",
        "320",
        "--json",
        "--pose",
        "5,0,0,0,0,0",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["bodies"][0]["id"], 1);
    assert_eq!(
        v["bodies"][0]["reference"],
        serde_json::json!([5.0, 0.0, 0.0])
    );
    assert_eq!(v["bodies"][0]["load"], v["body_load"]);
    let (code, _, err) = msqs(&["solve", &oc3, "--depth", "320", "--pose", "1=5,0,0,0,0,0"]);
    assert_eq!(code, 0, "{err}");
}

/// The check, through the command line as a user runs it: `msqs farm --rows 3 --cols 3
/// --shared`, then `msqs solve --json --stiffness` gives 9 bodies and a 54 x 54 stiffness that
/// equals central differences of the body loads, each body moved with `--pose ID=...`.
#[test]
fn cli_farm_stiffness_equals_central_differences_of_poses() {
    let dir = std::env::temp_dir().join(format!("msqs-farm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let deck = dir.join("farm.dat");
    let deck = deck.to_str().unwrap();
    let (code, out, err) = msqs(&["farm", "--rows", "3", "--cols", "3", "--shared", "-o", deck]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("bodies"), "{out}");
    let solve = |poses: &[String]| -> Value {
        let mut args = vec!["solve", deck, "--json", "--stiffness"];
        for p in poses {
            args.extend(["--pose", p]);
        }
        let (code, out, err) = msqs(&args);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let rest = solve(&[]);
    let bodies = rest["bodies"].as_array().unwrap();
    assert_eq!(bodies.len(), 9);
    let ids: Vec<u64> = bodies.iter().map(|b| b["id"].as_u64().unwrap()).collect();
    assert_eq!(ids, (1..=9).collect::<Vec<_>>());
    let k: Vec<Vec<f64>> = serde_json::from_value(rest["stiffness"]["body"].clone()).unwrap();
    assert_eq!(k.len(), 54);
    assert!(k.iter().all(|r| r.len() == 54));
    let loads = |v: &Value| -> Vec<f64> {
        v["bodies"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|b| serde_json::from_value::<Vec<f64>>(b["load"].clone()).unwrap())
            .collect()
    };
    // At zero pose a small Euler angle is a small rotation about the global axis.
    let (ht, hr_deg) = (1e-3, 1e-3);
    let mut fd = vec![vec![0.0; 54]; 54];
    for (j, id) in ids.iter().enumerate() {
        for d in 0..6 {
            let h = if d < 3 { ht } else { hr_deg };
            let pose = |sign: f64| {
                let mut q = [0.0; 6];
                q[d] = sign * h;
                vec![format!(
                    "{id}={},{},{},{},{},{}",
                    q[0], q[1], q[2], q[3], q[4], q[5]
                )]
            };
            let (plus, minus) = (loads(&solve(&pose(1.0))), loads(&solve(&pose(-1.0))));
            let step = if d < 3 { h } else { h.to_radians() };
            for i in 0..54 {
                fd[i][6 * j + d] = -(plus[i] - minus[i]) / (2.0 * step);
            }
        }
    }
    let rel = worst_relative(&k, &fd);
    eprintln!("3 x 3 farm: the 54 x 54 K against central differences of --pose: {rel:.2e}");
    assert!(
        rel <= 1e-5,
        "54 x 54 K differs from central differences by {rel:.2e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `rates_along` (one solve for one direction) against the per-coordinate rates of
/// `node_stiffness_and_rates` summed along the same motion.
#[test]
fn rates_along_a_motion_equal_the_sum_of_the_coordinate_rates() {
    for (name, depth) in [
        ("three_bodies.map", None),
        ("fig8.map", None),
        ("clump_on_seabed.map", None),
        ("fig4.map", None),
    ] {
        let s = system(&deck_text(name), depth);
        let mut eq = Equilibrium::new(s.clone());
        eq.solve().unwrap();
        let linearisation = eq.linearise().unwrap();
        let k = linearisation.node_stiffness_and_rates(true).unwrap();
        let mut motion = vec![[0.0; 3]; s.nodes.len()];
        for (j, &v) in k.nodes.iter().enumerate() {
            motion[v] = [0.3 + j as f64, -0.7 * j as f64, 0.2];
        }
        let along = linearisation.rates_along(&motion).unwrap();
        for node in 0..s.nodes.len() {
            for a in 0..3 {
                let sum: f64 = (0..3 * k.nodes.len())
                    .map(|j| k.node_rates[j][node][a] * motion[k.nodes[j / 3]][j % 3])
                    .sum();
                let got = along.nodes[node][a];
                assert!(
                    (got - sum).abs() <= 1e-9 * (1.0 + sum.abs()),
                    "{name} {node} {a}: {got} {sum}"
                );
            }
        }
        for e in 0..s.elements.len() {
            let sum: f64 = (0..3 * k.nodes.len())
                .map(|j| k.length_rates[j][e] * motion[k.nodes[j / 3]][j % 3])
                .sum();
            assert!(
                (along.lengths[e] - sum).abs() <= 1e-9 * (1.0 + sum.abs()),
                "{name} L{e}"
            );
        }
    }
}
