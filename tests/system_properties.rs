//! Property tests of the outer (system) solve: the answer does not depend on the starting
//! guess, the solve respects the symmetries of the problem (rotation about z, mirroring in y),
//! forces change continuously with the vessel position, and the warm start is path
//! independent and cheaper than a cold start.
//!
//! `PROPTEST_CASES=N` sets the cases per property (default 32).
#![allow(non_snake_case)]

use msqs::deck;
use msqs::equilibrium::{Equilibrium, Solution};
use msqs::model::{EnvironmentSettings, System};
use msqs::vessel::Pose;
use proptest::prelude::*;
use std::f64::consts::TAU;
use std::sync::OnceLock;

fn deck_text(name: &str) -> String {
    let path = format!("{}/tests/data/decks/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn system_from(text: &str, env: EnvironmentSettings) -> System {
    let parsed = deck::parse(text).unwrap_or_else(|e| panic!("deck: {e:?}"));
    let mut warnings = Vec::new();
    System::from_deck(&parsed.deck, &env, &mut warnings).unwrap_or_else(|e| panic!("system: {e}"))
}

/// OpenFAST's environment: rho 1025, g 9.80665 and the given depth.
fn openfast_env(depth: f64) -> EnvironmentSettings {
    EnvironmentSettings {
        depth: Some(depth),
        rho: Some(1025.0),
        g: Some(9.80665),
    }
}

fn fig8() -> System {
    system_from(&deck_text("fig8.map"), EnvironmentSettings::default())
}

fn oc3() -> System {
    system_from(&deck_text("OC3Hywind_MAP.dat"), openfast_env(320.0))
}

/// Index of the node with deck number `id`.
fn node(system: &System, id: usize) -> usize {
    system
        .nodes
        .iter()
        .position(|n| n.id == id)
        .unwrap_or_else(|| panic!("no node {id}"))
}

/// Moves every Vessel node to its deck position carried by `pose`.
fn place_vessel(eq: &mut Equilibrium, pose: &Pose) {
    let moves: Vec<(usize, [f64; 3])> = eq
        .system()
        .vessel_nodes()
        .into_iter()
        .map(|i| (i, pose.apply(eq.system().nodes[i].position)))
        .collect();
    for (i, p) in moves {
        eq.set_position(i, p).expect("finite position");
    }
}

fn translation(t: [f64; 3]) -> Pose {
    Pose {
        translation: t,
        rotation: [0.0; 3],
    }
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The largest finite element stiffness entry of a solution [N/m].
fn largest_stiffness(s: &Solution) -> f64 {
    s.elements
        .iter()
        .flat_map(|e| e.solution.stiffness.iter().flatten())
        .map(|k| k.abs())
        .filter(|k| k.is_finite())
        .fold(0.0, f64::max)
}

/// Every node force of `got` equals that of `want` within `tol` relative to the node force's
/// magnitude (a node whose force is zero must match exactly).
fn same_node_forces(got: &Solution, want: &Solution, tol: f64, what: &str) -> Result<(), String> {
    for (n, (g, w)) in got.node_forces.iter().zip(&want.node_forces).enumerate() {
        let scale = norm3(*w);
        for k in 0..3 {
            if (g[k] - w[k]).abs() > tol * scale {
                return Err(format!(
                    "{what}: node index {n} F{k}: {} vs {} (difference {:.3e}, |F| = {scale:.6e})",
                    g[k],
                    w[k],
                    (g[k] - w[k]).abs()
                ));
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Fig. 8: the answer does not depend on the starting guess.

/// Fig. 8 solved from the printed guesses.
fn fig8_reference() -> &'static Solution {
    static REFERENCE: OnceLock<Solution> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        Equilibrium::new(fig8())
            .solve()
            .unwrap_or_else(|e| panic!("Fig. 8 from the printed guesses: {e}"))
    })
}

// ---------------------------------------------------------------------------------------------
// A three-line spread built as a MAP++ deck: OC3-like lines at 120 degrees, optionally split by
// a Connect node carrying a clump weight.

/// Anchor radius, fairlead radius and fairlead depth of the OC3 lines [m].
const ANCHOR_RADIUS: f64 = 853.87;
const FAIRLEAD_RADIUS: f64 = 5.2;
const FAIRLEAD_Z: f64 = -70.0;
/// OC3 line length [m]; with a clump, split at `CLUMP_ARC` from the anchor.
const LINE_LENGTH: f64 = 902.2;
const CLUMP_ARC: f64 = 450.0;
/// Clump mass [kg] and its position guess (radius, z) [m].
const CLUMP_MASS: f64 = 5000.0;
const CLUMP_GUESS: (f64, f64) = (430.0, -290.0);
/// Vessel offset (surge, sway) of the unrotated spread [m].
const OFFSET: [f64; 3] = [10.0, 3.0, 0.0];

/// The spread rotated by `theta` about z, then, with `mirror`, mirrored in y (y -> -y).
struct Spread {
    theta: f64,
    mirror: bool,
    clump: bool,
}

impl Spread {
    /// A horizontal vector of the unrotated spread, rotated by `theta` and then mirrored.
    fn map(&self, v: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        let p = [c * v[0] - s * v[1], s * v[0] + c * v[1]];
        if self.mirror {
            [p[0], -p[1]]
        } else {
            p
        }
    }

    /// The point at `radius` in the direction `angle` of the unrotated spread, mapped.
    fn point(&self, radius: f64, angle: f64) -> [f64; 2] {
        self.map([radius * angle.cos(), radius * angle.sin()])
    }

    /// Maps a force or position of the unrotated, unmirrored spread.
    fn map3(&self, v: [f64; 3]) -> [f64; 3] {
        let [x, y] = self.map([v[0], v[1]]);
        [x, y, v[2]]
    }

    fn deck(&self) -> String {
        let mut nodes = String::new();
        let mut lines = String::new();
        let mut id = 0;
        for k in 0..3 {
            let angle = TAU * k as f64 / 3.0;
            let a = self.point(ANCHOR_RADIUS, angle);
            let f = self.point(FAIRLEAD_RADIUS, angle);
            id += 1;
            let anchor = id;
            nodes.push_str(&format!("{id} Fix {} {} depth 0 0 # # #\n", a[0], a[1]));
            let mut below = anchor;
            if self.clump {
                let c = self.point(CLUMP_GUESS.0, angle);
                id += 1;
                nodes.push_str(&format!(
                    "{id} Connect #{} #{} #{} {CLUMP_MASS} 0 0 0 0\n",
                    c[0], c[1], CLUMP_GUESS.1
                ));
                lines.push_str(&format!(
                    "{} Material {CLUMP_ARC} {anchor} {id} tension_fair\n",
                    lines.lines().count() + 1
                ));
                below = id;
            }
            id += 1;
            nodes.push_str(&format!(
                "{id} Vessel {} {} {FAIRLEAD_Z} 0 0 # # #\n",
                f[0], f[1]
            ));
            let length = if self.clump {
                LINE_LENGTH - CLUMP_ARC
            } else {
                LINE_LENGTH
            };
            lines.push_str(&format!(
                "{} Material {length} {below} {id} tension_fair\n",
                lines.lines().count() + 1
            ));
        }
        format!(
            "---------------------- LINE DICTIONARY ---------------------------------------\n\
             LineType Diam MassDenInAir EA CB CIntDamp Ca Cdn Cdt\n\
             (-) (m) (kg/m) (N) (-) (Pa-s) (-) (-) (-)\n\
             Material 0.09 77.7066 384.243E6 0.001 1.0E8 0.6 -1.0 0.05\n\
             ---------------------- NODE PROPERTIES ---------------------------------------\n\
             ID Attachment X Y Z M B FX FY FZ\n\
             (-) (-) (m) (m) (m) (kg) (m^3) (N) (N) (N)\n\
             {nodes}\
             ---------------------- LINE PROPERTIES ---------------------------------------\n\
             ID LineType UnstrLen NodeAnch NodeFair Flags\n\
             (-) (-) (m) (-) (-) (-)\n\
             {lines}\
             ---------------------- SOLVER OPTIONS-----------------------------------------\n\
             Option\n\
             (-)\n"
        )
    }

    /// The spread solved with its vessel offset (`OFFSET`, rotated and mirrored with it).
    fn solve(&self) -> Result<Solution, String> {
        let text = self.deck();
        let system = system_from(&text, openfast_env(320.0));
        let mut eq = Equilibrium::new(system);
        place_vessel(&mut eq, &translation(self.map3(OFFSET)));
        eq.solve().map_err(|e| {
            format!(
                "spread theta = {} mirror = {}: {e}",
                self.theta, self.mirror
            )
        })
    }
}

/// `got` is `want` mapped by `spread` (same H, V per element; node forces and positions mapped).
fn mapped(got: &Solution, want: &Solution, spread: &Spread) -> Result<(), String> {
    let what = format!("theta = {} mirror = {}", spread.theta, spread.mirror);
    for (i, (g, w)) in got.elements.iter().zip(&want.elements).enumerate() {
        let T = w.solution.fairlead_tension();
        for (name, a, b) in [
            ("H", g.solution.H, w.solution.H),
            ("V", g.solution.V, w.solution.V),
        ] {
            if (a - b).abs() > 1e-8 * T {
                return Err(format!(
                    "{what}: element index {i} {name}: {a} vs {b} (T = {T})"
                ));
            }
        }
    }
    let expected = Solution {
        node_forces: want.node_forces.iter().map(|f| spread.map3(*f)).collect(),
        ..want.clone()
    };
    same_node_forces(got, &expected, 1e-8, &what)?;
    for (n, (g, w)) in got.positions.iter().zip(&want.positions).enumerate() {
        let w = spread.map3(*w);
        if norm3([g[0] - w[0], g[1] - w[1], g[2] - w[2]]) > 1e-6 {
            return Err(format!("{what}: node index {n} at {g:?}, expected {w:?}"));
        }
    }
    Ok(())
}

fn spread_reference(clump: bool) -> &'static Solution {
    static PLAIN: OnceLock<Solution> = OnceLock::new();
    static CLUMP: OnceLock<Solution> = OnceLock::new();
    let cell = if clump { &CLUMP } else { &PLAIN };
    cell.get_or_init(|| {
        Spread {
            theta: 0.0,
            mirror: false,
            clump,
        }
        .solve()
        .unwrap_or_else(|e| panic!("{e}"))
    })
}

// ---------------------------------------------------------------------------------------------
// Small vessel motions.

/// Moves the vessel of `system` by `STEP` along each of `directions` in turn (warm re-solves),
/// checking that no node force changes by more than 10 x the largest element stiffness x the
/// step; then moves back to the start and checks the original forces come back (1e-9).
fn small_motions(system: System, directions: &[(f64, f64)]) -> Result<(), String> {
    const STEP: f64 = 1e-4;
    let mut eq = Equilibrium::new(system);
    let original = eq.solve().map_err(|e| format!("cold solve: {e}"))?;
    let mut offset = [0.0; 3];
    let mut previous = original.clone();
    for (step, &(azimuth, cos_polar)) in directions.iter().enumerate() {
        let sin_polar = (1.0 - cos_polar * cos_polar).max(0.0).sqrt();
        let d = [
            sin_polar * azimuth.cos(),
            sin_polar * azimuth.sin(),
            cos_polar,
        ];
        for k in 0..3 {
            offset[k] += STEP * d[k];
        }
        place_vessel(&mut eq, &translation(offset));
        let s = eq
            .solve()
            .map_err(|e| format!("step {step} to offset {offset:?}: {e}"))?;
        let bound = 10.0 * largest_stiffness(&previous).max(largest_stiffness(&s)) * STEP;
        for (n, (a, b)) in s.node_forces.iter().zip(&previous.node_forces).enumerate() {
            for k in 0..3 {
                let change = (a[k] - b[k]).abs();
                if change > bound {
                    return Err(format!(
                        "step {step} to offset {offset:?}: node index {n} F{k} changed by \
                         {change:.6e} N > bound {bound:.6e} N"
                    ));
                }
            }
        }
        previous = s;
    }
    place_vessel(&mut eq, &translation([0.0; 3]));
    let back = eq
        .solve()
        .map_err(|e| format!("back from offset {offset:?}: {e}"))?;
    same_node_forces(
        &back,
        &original,
        1e-9,
        &format!("back from offset {offset:?}"),
    )
}

/// A random direction: (azimuth, cos of the polar angle).
fn direction() -> impl Strategy<Value = (f64, f64)> {
    (0.0..TAU, -1.0..1.0f64)
}

proptest! {
    // 32 cases per property by default; PROPTEST_CASES=N for a longer run.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|n| n.parse().ok()).unwrap_or(32),
        ..ProptestConfig::default()
    })]

    /// Fig. 8 from guesses of nodes 2, 6 and 9 moved by up to +-30 m (z kept in [-349, -1])
    /// converges to the answer from the printed guesses: positions within 1e-6 m, each
    /// element's H and V within 1e-6 of its fairlead tension.
    #[test]
    fn fig8_answer_does_not_depend_on_the_guess(
        dx in prop::array::uniform9(-30.0..30.0f64),
    ) {
        let want = fig8_reference();
        let mut system = fig8();
        let mut moved = Vec::new();
        for (j, id) in [2, 6, 9].into_iter().enumerate() {
            let i = node(&system, id);
            let n = &mut system.nodes[i];
            for k in 0..3 {
                prop_assert!(n.iterated[k], "node {id} coordinate {k} is not iterated");
                n.position[k] += dx[3 * j + k];
            }
            n.position[2] = n.position[2].clamp(-349.0, -1.0);
            moved.push((id, n.position));
        }
        let input = format!("Fig. 8 with guesses (node, [x, y, z]) {moved:?}");
        let got = Equilibrium::new(system)
            .solve()
            .map_err(|e| TestCaseError::fail(format!("{input}: solve failed: {e}")))?;
        for (i, (g, w)) in got.positions.iter().zip(&want.positions).enumerate() {
            let d = norm3([g[0] - w[0], g[1] - w[1], g[2] - w[2]]);
            prop_assert!(d <= 1e-6, "{}: node index {} at {:?}, expected {:?}", input, i, g, w);
        }
        for (i, (g, w)) in got.elements.iter().zip(&want.elements).enumerate() {
            let T = w.solution.fairlead_tension();
            prop_assert!((g.solution.H - w.solution.H).abs() <= 1e-6 * T,
                "{}: element {} H {} vs {}", input, i + 1, g.solution.H, w.solution.H);
            prop_assert!((g.solution.V - w.solution.V).abs() <= 1e-6 * T,
                "{}: element {} V {} vs {}", input, i + 1, g.solution.V, w.solution.V);
        }
    }

    /// The three-line spread (plain and with clump weights on Connect nodes), offset by the
    /// vessel and rotated as a whole about z by a random angle: the same H and V per element,
    /// node forces (and positions) rotated by that angle (1e-8 relative).
    #[test]
    fn spread_rotated_about_z(theta in 0.0..TAU, clump in any::<bool>()) {
        let spread = Spread { theta, mirror: false, clump };
        let got = spread.solve().map_err(TestCaseError::fail)?;
        mapped(&got, spread_reference(clump), &spread).map_err(TestCaseError::fail)?;
    }

    /// The spread rotated by a random angle, then mirrored in y (every node and the vessel
    /// offset): the same H and V per element, node forces with FY flipped.
    #[test]
    fn spread_mirrored_in_y(theta in 0.0..TAU, clump in any::<bool>()) {
        let rotated = Spread { theta, mirror: false, clump }
            .solve()
            .map_err(TestCaseError::fail)?;
        let spread = Spread { theta: 0.0, mirror: true, clump };
        let mirrored = Spread { theta, mirror: true, clump }
            .solve()
            .map_err(TestCaseError::fail)?;
        mapped(&mirrored, &rotated, &spread).map_err(TestCaseError::fail)?;
    }

    /// OC3: 1e-4 m vessel steps in random directions change every node force by at most
    /// 10 x the largest element stiffness x the step; moving back restores the forces (1e-9).
    #[test]
    fn oc3_small_motions(directions in prop::collection::vec(direction(), 1..8)) {
        small_motions(oc3(), &directions).map_err(TestCaseError::fail)?;
    }

    /// The same for Fig. 8 (vessel nodes 3, 4, 7, 8), through the outer solve.
    #[test]
    fn fig8_small_motions(directions in prop::collection::vec(direction(), 1..8)) {
        small_motions(fig8(), &directions).map_err(TestCaseError::fail)?;
    }
}

/// The spread's geometry is what the deck says: three lines, fairleads at 5.2 m radius.
#[test]
fn spread_deck_is_the_intended_system() {
    for clump in [false, true] {
        let spread = Spread {
            theta: 0.0,
            mirror: false,
            clump,
        };
        let system = system_from(&spread.deck(), openfast_env(320.0));
        assert_eq!(system.elements.len(), if clump { 6 } else { 3 });
        assert_eq!(system.vessel_nodes().len(), 3);
        assert_eq!(system.unknowns.len(), if clump { 9 } else { 0 });
        for i in system.vessel_nodes() {
            let p = system.nodes[i].position;
            assert!((p[0].hypot(p[1]) - FAIRLEAD_RADIUS).abs() < 1e-12);
        }
        let s = spread_reference(clump);
        if clump {
            assert!(
                s.iterations > 0,
                "the clump variant exercises the outer solve"
            );
        } else {
            assert_eq!(s.iterations, 0);
        }
        // The offset loads the lines unequally.
        let H: Vec<f64> = s.elements.iter().map(|e| e.solution.H).collect();
        assert!((H[0] - H[H.len() - 1]).abs() > 1e3, "{H:?}");
    }
}

/// Warm start: Fig. 8 solved after a 0.1 m surge of its vessel nodes, then moved back, gives
/// the cold answer (1e-9 relative), and both re-solves take fewer iterations than the cold one.
#[test]
fn fig8_warm_start_returns_the_cold_answer() {
    let mut eq = Equilibrium::new(fig8());
    let cold = eq.solve().expect("cold solve");
    place_vessel(&mut eq, &translation([0.1, 0.0, 0.0]));
    let surged = eq.solve().expect("surged solve");
    place_vessel(&mut eq, &translation([0.0; 3]));
    let back = eq.solve().expect("solve back");
    // The first-order predictor (and its chord step) makes a 0.1 m move a one- or
    // two-iteration re-solve; without it this takes 4-6.
    assert!(
        surged.iterations <= 2 && back.iterations <= 2,
        "iterations: cold {}, surged {}, back {}",
        cold.iterations,
        surged.iterations,
        back.iterations
    );
    same_node_forces(&back, &cold, 1e-9, "back from a 0.1 m surge").unwrap();
    for (i, (g, w)) in back.elements.iter().zip(&cold.elements).enumerate() {
        let T = w.solution.fairlead_tension();
        assert!(
            (g.solution.H - w.solution.H).abs() <= 1e-9 * T
                && (g.solution.V - w.solution.V).abs() <= 1e-9 * T,
            "element {}: (H, V) ({}, {}) vs ({}, {})",
            i + 1,
            g.solution.H,
            g.solution.V,
            w.solution.H,
            w.solution.V
        );
    }
    for (i, (g, w)) in back.positions.iter().zip(&cold.positions).enumerate() {
        let d = norm3([g[0] - w[0], g[1] - w[1], g[2] - w[2]]);
        assert!(d <= 1e-9 * 500.0, "node index {i}: {g:?} vs {w:?}");
    }
}

/// A buoy guessed right below its vessel fairlead, in a spread where that is where it hangs
/// (stress seed 3, scene 4559: the line to the anchor slack, the line up to the vessel
/// folded): at l = 0 no line resists a sideways move to first order (the folded line's
/// lateral stiffness tends to zero like W / (2 ln(1/H))), so the Jacobian is singular there,
/// yet the node is in balance. The solve converges and the answer verifies.
#[test]
fn buoy_right_below_its_fairlead_converges() {
    use msqs::deck::NodeKind;
    use msqs::tools::stress::{check, generate};
    let mut system = generate(3, 4559).system;
    let depth = system.environment.depth;
    for k in 0..system.nodes.len() {
        if system.nodes[k].kind == NodeKind::Connect {
            // Nodes come as anchor, vessel, buoy per line.
            let v = system.nodes[k - 1].position;
            assert_eq!(system.nodes[k - 1].kind, NodeKind::Vessel);
            system.nodes[k].position = [v[0], v[1], -0.9 * depth];
        }
    }
    let s = Equilibrium::new(system.clone())
        .solve()
        .unwrap_or_else(|e| panic!("{e}"));
    let c = check(&system, &s);
    assert!(c.verified(), "{:?}", c.problems);
    for (i, e) in s.elements.iter().enumerate() {
        if i % 2 == 1 {
            assert_eq!(e.l, 0.0, "element {}: {e:?}", i + 1);
        }
    }
}
