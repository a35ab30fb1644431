//! The linearised stiffness against central differences of the solver's own loads, and OC3's
//! zero-offset 6x6 against MoorPy (../shared/reference/openfast.md).
#![allow(non_snake_case)]
#![allow(clippy::needless_range_loop)] // matrices read best with indices

use msqs::body::body_loads;
use msqs::deck;
use msqs::equilibrium::{Equilibrium, Solution};
use msqs::model::{EnvironmentSettings, System};
use msqs::stiffness::NodeStiffness;
use msqs::vessel::Pose;

fn deck_text(name: &str) -> String {
    let path = format!("{}/tests/data/decks/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn system(text: &str, env: EnvironmentSettings) -> System {
    let parsed = deck::parse(text).expect("deck parses");
    let mut warnings = Vec::new();
    let mut system = System::from_deck(&parsed.deck, &env, &mut warnings).expect("system");
    system.settings.tolerance = 1e-13; // differences of loads need tight solves
    system
}

fn openfast_env(depth: f64) -> EnvironmentSettings {
    EnvironmentSettings {
        depth: Some(depth),
        rho: Some(1025.0),
        g: Some(9.80665),
    }
}

/// The equilibrium with its vessel nodes at `pose` (about the origin), and the deck positions.
fn at_pose(system: &System, pose: &Pose) -> (Equilibrium, Vec<[f64; 3]>) {
    let mut eq = Equilibrium::new(system.clone());
    let base: Vec<[f64; 3]> = system.nodes.iter().map(|n| n.position).collect();
    for v in system.vessel_nodes() {
        eq.set_position(v, pose.apply(base[v])).unwrap();
    }
    (eq, base)
}

/// Line loads on the vessel nodes, flattened.
fn vessel_loads(s: &Solution, system: &System) -> Vec<f64> {
    let f = s.line_forces(system);
    system.vessel_nodes().iter().flat_map(|&v| f[v]).collect()
}

fn frobenius_relative(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let mut diff = 0.0;
    let mut norm = 0.0;
    for (ra, rb) in a.iter().zip(b) {
        for (x, y) in ra.iter().zip(rb) {
            diff += (x - y) * (x - y);
            norm += y * y;
        }
    }
    (diff / norm).sqrt()
}

/// K_nodes by central differences, Richardson-extrapolated from steps d and d/2 (error O(d^4)).
/// Step d = 1e-3 m: small against the metres over which the line forces change.
fn fd_node_stiffness(eq: &mut Equilibrium, system: &System) -> Vec<Vec<f64>> {
    let vessels = system.vessel_nodes();
    let n = 3 * vessels.len();
    let base: Vec<[f64; 3]> = eq.positions().to_vec();
    let mut K = vec![vec![0.0; n]; n];
    let mut column = |j: usize, d: f64| -> Vec<f64> {
        let (v, axis) = (vessels[j / 3], j % 3);
        let mut loads = Vec::new();
        for sign in [1.0, -1.0] {
            let mut p = base[v];
            p[axis] += sign * d;
            eq.set_position(v, p).unwrap();
            loads.push(vessel_loads(&eq.solve().unwrap(), system));
        }
        eq.set_position(v, base[v]).unwrap();
        (0..n)
            .map(|i| -(loads[0][i] - loads[1][i]) / (2.0 * d))
            .collect()
    };
    for j in 0..n {
        let (coarse, fine) = (column(j, 1e-3), column(j, 5e-4));
        for i in 0..n {
            K[i][j] = (4.0 * fine[i] - coarse[i]) / 3.0;
        }
    }
    K
}

/// K_body by central differences of the body load under rigid motion about the current pose:
/// translation steps 1e-3 m, rotation steps 1e-5 rad (exact rotations, Rodrigues), Richardson.
fn fd_body_stiffness(system: &System, pose: &Pose) -> [[f64; 6]; 6] {
    let (mut eq, base) = at_pose(system, pose);
    eq.solve().unwrap();
    let vessels = system.vessel_nodes();
    let current: Vec<[f64; 3]> = vessels.iter().map(|&v| pose.apply(base[v])).collect();
    let reference = pose.translation;
    let load_at = |eq: &mut Equilibrium, q: [f64; 6]| -> [f64; 6] {
        let r = rotation_vector([q[3], q[4], q[5]]);
        let t = [0, 1, 2].map(|i| reference[i] + q[i]);
        for (k, &v) in vessels.iter().enumerate() {
            let arm = [0, 1, 2].map(|i| current[k][i] - reference[i]);
            let p = [0, 1, 2].map(|i| t[i] + (0..3).map(|j| r[i][j] * arm[j]).sum::<f64>());
            eq.set_position(v, p).unwrap();
        }
        let s = eq.solve().unwrap();
        body_loads(&s, system, &[t])[0]
    };
    let mut K = [[0.0; 6]; 6];
    for j in 0..6 {
        let step = if j < 3 { 1e-3 } else { 1e-5 };
        let mut derivative = |d: f64| {
            let mut q = [0.0; 6];
            q[j] = d;
            let plus = load_at(&mut eq, q);
            q[j] = -d;
            let minus = load_at(&mut eq, q);
            [0, 1, 2, 3, 4, 5].map(|i| -(plus[i] - minus[i]) / (2.0 * d))
        };
        let (coarse, fine) = (derivative(step), derivative(step / 2.0));
        for i in 0..6 {
            K[i][j] = (4.0 * fine[i] - coarse[i]) / 3.0;
        }
    }
    K
}

/// exp([w]x) by Rodrigues' formula.
fn rotation_vector(w: [f64; 3]) -> [[f64; 3]; 3] {
    let angle = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    if angle == 0.0 {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    }
    let k = w.map(|x| x / angle);
    let (s, c) = angle.sin_cos();
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let delta = if i == j { 1.0 } else { 0.0 };
            let cross = match (i, j) {
                (0, 1) => -k[2],
                (0, 2) => k[1],
                (1, 0) => k[2],
                (1, 2) => -k[0],
                (2, 0) => -k[1],
                (2, 1) => k[0],
                _ => 0.0,
            };
            r[i][j] = c * delta + s * cross + (1.0 - c) * k[i] * k[j];
        }
    }
    r
}

fn analytic(system: &System, pose: &Pose) -> (NodeStiffness, [[f64; 6]; 6], Equilibrium) {
    let (mut eq, _) = at_pose(system, pose);
    eq.solve().unwrap();
    let linearisation = eq.linearise().unwrap();
    let k = linearisation.node_stiffness().unwrap();
    // The system's one body (all Vessel nodes, reference point at the origin): moments about
    // the displaced reference point, the pose's translation.
    let dense = linearisation
        .coupled_stiffness(&[pose.translation])
        .unwrap()
        .dense();
    let body = std::array::from_fn(|i| std::array::from_fn(|j| dense[i][j]));
    (k, body, eq)
}

fn check(name: &str, system: &System, pose: Pose) {
    let (k, body, mut eq) = analytic(system, &pose);
    let fd = fd_node_stiffness(&mut eq, system);
    let rel = frobenius_relative(&k.matrix, &fd);
    assert!(
        rel <= 1e-6,
        "{name}: K_nodes differs from central differences by {rel:.2e}"
    );
    let fd_body = fd_body_stiffness(system, &pose);
    let to_rows = |m: &[[f64; 6]; 6]| m.iter().map(|r| r.to_vec()).collect::<Vec<_>>();
    let rel = frobenius_relative(&to_rows(&body), &to_rows(&fd_body));
    assert!(
        rel <= 1e-6,
        "{name}: K_body differs from central differences by {rel:.2e}\n{body:?}\n{fd_body:?}"
    );
}

fn surge(x: f64) -> Pose {
    Pose {
        translation: [x, 0.0, 0.0],
        rotation: [0.0; 3],
    }
}

#[test]
fn oc3_stiffness_equals_central_differences() {
    let s = system(&deck_text("OC3Hywind_MAP.dat"), openfast_env(320.0));
    for x in [0.0, 10.0, 20.0] {
        check(&format!("OC3 at {x} m surge"), &s, surge(x));
    }
}

#[test]
fn oc4_and_fig8_stiffness_equal_central_differences() {
    let oc4 = system(&deck_text("OC4Semi_MAP.dat"), openfast_env(200.0));
    check("OC4 at zero offset", &oc4, surge(0.0));
    let fig8 = system(&deck_text("fig8.map"), EnvironmentSettings::default());
    assert_eq!(fig8.vessel_nodes().len(), 4);
    check("Fig. 8", &fig8, surge(0.0));
    check(
        "Fig. 8 moved",
        &fig8,
        Pose {
            translation: [2.0, -1.0, 0.5],
            rotation: [0.01, -0.02, 0.03],
        },
    );
}

/// Eight vertical tendons (l = 0), taut, like a TLP.
fn tendon_spread() -> String {
    let mut nodes = String::new();
    let mut lines = String::new();
    let corners = [(-20.0, -20.0), (-20.0, 20.0), (20.0, -20.0), (20.0, 20.0)];
    let mut id = 0;
    for (k, (x, y)) in corners.iter().enumerate() {
        for dx in [-1.0, 1.0] {
            id += 1;
            let (anchor, fairlead) = (2 * id - 1, 2 * id);
            nodes.push_str(&format!("{anchor} fix {} {y} -200 0 0 # # #\n", x + dx));
            nodes.push_str(&format!("{fairlead} vessel {} {y} -30 0 0 # # #\n", x + dx));
            lines.push_str(&format!("{id} tendon 169.9 {anchor} {fairlead} plot\n"));
        }
        let _ = k;
    }
    format!(
        "----- LINE DICTIONARY -----\nLineType Diam RhoInAir E CB\n(-) (m) (kg/m^3) (N/m^2) (-)\n\
         tendon 0.3 7850 200E9 0.0\n----- NODE PROPERTIES -----\n\
         Node Type X Y Z M B FX FY FZ\n(-) (-) (m) (m) (m) (kg) (m^3) (N) (N) (N)\n{nodes}\
         ----- LINE PROPERTIES -----\nElement LineType UnstrLen NodeAnch NodeFair Flags\n\
         (-) (-) (m) (-) (-) (-)\n{lines}----- SOLVER OPTIONS -----\nOption\n(-)\n"
    )
}

#[test]
fn vertical_tendons_stiffness_equals_central_differences() {
    let s = system(&tendon_spread(), EnvironmentSettings::default());
    assert_eq!(s.vessel_nodes().len(), 8);
    let (k, _, mut eq) = analytic(&s, &surge(0.0));
    // At zero offset every tendon is exactly vertical (l = 0): its lateral stiffness is the
    // limit T/length, the same in x and y.
    let sol = eq.solve().unwrap();
    assert!(sol.elements.iter().all(|e| e.l == 0.0));
    assert!((k.matrix[0][0] - k.matrix[1][1]).abs() <= 1e-9 * k.matrix[0][0]);
    check("tendons at zero offset", &s, surge(0.0));
    check("tendons at 3 m surge", &s, surge(3.0));
}

/// OC3 as MoorPy has it: MoorPy drops seabed friction, so the deck's CB = 0.001 becomes 0
/// (reference/openfast.md).
fn oc3_without_friction() -> System {
    let text = deck_text("OC3Hywind_MAP.dat").replace("0.001   1.0E8", "0.0     1.0E8");
    assert_ne!(
        text,
        deck_text("OC3Hywind_MAP.dat"),
        "the CB column was found"
    );
    system(&text, openfast_env(320.0))
}

#[test]
fn oc3_body_stiffness_matches_moorpy_at_zero_offset() {
    let s = oc3_without_friction();
    let (_, K, _) = analytic(&s, &surge(0.0));
    let expect = [
        ((0, 0), 41_181.2),
        ((1, 1), 41_181.2),
        ((2, 2), 11_941.5),
        ((3, 3), 3.10785e8),
        ((4, 4), 3.10785e8),
        ((5, 5), 1.15667e7),
        ((0, 4), -2.81543e6),
        ((4, 0), -2.81543e6),
        ((1, 3), 2.81543e6),
        ((3, 1), 2.81543e6),
    ];
    for ((i, j), want) in expect {
        let got = K[i][j];
        assert!(
            (got - want).abs() <= 1e-4 * want.abs(),
            "K{}{} = {got} vs MoorPy {want}",
            i + 1,
            j + 1
        );
    }
    let largest = K.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..6 {
        for j in 0..6 {
            if !expect.iter().any(|((a, b), _)| (*a, *b) == (i, j)) {
                assert!(
                    K[i][j].abs() <= 1e-6 * largest,
                    "K{}{} = {} should be ~0",
                    i + 1,
                    j + 1,
                    K[i][j]
                );
            }
        }
    }
}

#[test]
fn oc3_body_stiffness_matches_moorpy_at_20_m_surge() {
    // Away from equilibrium K is not symmetric (reference/openfast.md, same conventions as
    // MoorPy: moments about the displaced reference point, small rotations about global axes).
    let s = oc3_without_friction();
    let (_, K, _) = analytic(&s, &surge(20.0));
    for ((i, j), want) in [
        ((0, 0), 37_842.0),
        ((1, 1), 68_574.2),
        ((2, 2), 12_861.8),
        ((0, 2), 8_281.8),
        ((2, 0), 8_281.8),
        ((0, 4), -2.58944e6),
        ((1, 3), 4.70224e6),
        ((2, 4), -5.70077e5),
        ((3, 3), 4.48826e8),
        ((4, 4), 3.00110e8),
        ((5, 5), 1.33995e7),
        ((1, 5), 3_858.5),
        ((3, 5), -9.59465e5),
        ((5, 3), -5.16646e7),
    ] {
        let got = K[i][j];
        assert!(
            (got - want).abs() <= 1e-4 * want.abs(),
            "K{}{} = {got} vs MoorPy {want}",
            i + 1,
            j + 1
        );
    }
}

#[test]
fn slack_lines_stiffness_is_the_slack_side() {
    // OC3 with 1200 m lines: longer than they can hang (L - L_h > l), so H = 0 and the
    // lateral stiffness is zero (the slack side of the kink at the slack limit); vertically
    // each line adds dV/dh = W / (1 + W L_h / EA).
    let text = deck_text("OC3Hywind_MAP.dat").replace("902.2", "1200.0");
    let s = system(&text, openfast_env(320.0));
    let (k, _, mut eq) = analytic(&s, &surge(0.0));
    let sol = eq.solve().unwrap();
    assert!(sol
        .elements
        .iter()
        .all(|e| e.solution.regime == msqs::catenary::Regime::SlackLimit));
    let W = s.elements[0].properties.W;
    let EA = s.elements[0].properties.EA;
    let Lh = msqs::catenary::hanging_length(250.0, W, EA);
    for v in 0..3 {
        assert_eq!(k.matrix[3 * v][3 * v], 0.0);
        let kz = k.matrix[3 * v + 2][3 * v + 2];
        assert!((kz - W / (1.0 + W * Lh / EA)).abs() <= 1e-9 * kz, "{kz}");
    }
    check("OC3 with slack lines", &s, surge(0.0));
}

/// Three clump weights resting on the seabed (node-seabed contact, issue 11): the lower line
/// lies stretched flat on the seabed to each clump (dV/dh infinite there), the upper line lies
/// on the seabed from it. The contact rows keep the clumps' z on the seabed, and K stays exact.
#[test]
fn clumps_resting_on_the_seabed_stiffness_equals_central_differences() {
    let s = system(
        &deck_text("clump_on_seabed.map"),
        EnvironmentSettings::default(),
    );
    let (_, _, mut eq) = analytic(&s, &surge(0.0));
    let sol = eq.solve().unwrap();
    assert_eq!(sol.seabed_reactions.iter().flatten().count(), 3);
    check("clumps on the seabed", &s, surge(0.0));
    check(
        "clumps on the seabed, moved",
        &s,
        Pose {
            translation: [3.0, -2.0, 0.5],
            rotation: [0.01, 0.0, 0.02],
        },
    );
    // Shorter upper lines leave the resting clumps upwards and carry part of their weight.
    let text = deck_text("clump_on_seabed.map").replace("chain 330", "chain 306");
    let s = system(&text, EnvironmentSettings::default());
    let (_, _, mut eq) = analytic(&s, &surge(0.0));
    let sol = eq.solve().unwrap();
    assert_eq!(sol.seabed_reactions.iter().flatten().count(), 3);
    assert!(sol
        .elements
        .iter()
        .all(|e| e.solution.LB == 0.0 || e.h == 0.0));
    check("clumps on the seabed, lines pulling up", &s, surge(0.0));
}
