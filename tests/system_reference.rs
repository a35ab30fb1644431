//! The paper's Figs. 4, 5 and 8 and OpenFAST's OC3 and OC4 decks, solved from the decks as
//! printed (copies in tests/data/decks/), against `../shared/reference/paper.md` and
//! `../shared/reference/openfast.md` (errata applied as documented there).
#![allow(non_snake_case)]

use msqs::catenary::LineProperties;
use msqs::deck;
use msqs::element::{solve, ElementOptions};
use msqs::equilibrium::{Equilibrium, Solution};
use msqs::model::{EnvironmentSettings, System};

fn deck_text(name: &str) -> String {
    let path = format!("{}/tests/data/decks/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn solve_text(text: &str, env: EnvironmentSettings) -> (System, Solution) {
    let parsed = deck::parse(text).expect("deck parses");
    let mut warnings = Vec::new();
    let system = System::from_deck(&parsed.deck, &env, &mut warnings).expect("system");
    let mut eq = Equilibrium::new(system.clone());
    let solution = eq.solve().unwrap_or_else(|e| panic!("solve: {e}"));
    (system, solution)
}

/// `got` rounds to `value` at `decimals` decimals (for values computed exactly: Table 1 as
/// corrected, and MAP++'s summaries).
fn rounds_to(got: f64, value: f64, decimals: i32, what: &str) {
    let half_ulp = 0.5 * 10f64.powi(-decimals);
    assert!(
        (got - value).abs() <= half_ulp * (1.0 + 1e-9),
        "{what}: {got} does not round to {value}"
    );
}

/// `got` agrees with a value printed in the 2013 paper to its last digit, within one unit of
/// that digit. The paper's numbers come from MAP's 2013 solver, converged to about 1 N
/// (reference/paper.md: "independent re-solutions agree with this table to about 1 N"), and
/// they are sometimes rounded and sometimes truncated: with our exact solution Table 2 shows
/// l1 = 363.2765 printed 363.27, H2 = 323,831.5 printed 323,831, but H1 = 516,314.996 printed
/// 516,315, and Fig. 4 FY3 = 91,970.79 printed 91,970.
fn printed(got: f64, value: f64, decimals: i32, what: &str) {
    let unit = 10f64.powi(-decimals);
    assert!(
        (got - value).abs() <= unit * (1.0 + 1e-9),
        "{what}: {got} does not agree with the printed {value} to its last digit"
    );
}

fn relative(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol * want.abs(),
        "{what}: {got} vs {want} (rel {:.2e})",
        (got - want).abs() / want.abs()
    );
}

/// The exact single-line solution of the paper's example (reference/single_line.json, S01).
const S01_H: f64 = 615_676.915_086_503_5;
const S01_V: f64 = 1_505_124.168_891_926_8;

#[test]
fn fig5_equals_the_single_line_solution() {
    let (system, s) = solve_text(&deck_text("fig5.map"), EnvironmentSettings::default());
    let e9 = &s.elements[8].solution;
    relative(e9.H, S01_H, 1e-8, "element 9 H");
    relative(e9.V, S01_V, 1e-8, "element 9 V");
    // Each element's fairlead tension is the single line's T_e(s) at the same arc length
    // (Eq. 4), s = the sum of the printed lengths (55.55 m each, the last 55.60 m).
    let single = LineProperties {
        L: 500.0,
        ..system.elements[0].properties
    };
    let line = solve(
        325.0,
        350.0,
        &LineProperties {
            anchor_on_seabed: false,
            ..single
        },
        None,
        &ElementOptions::default(),
    )
    .unwrap();
    let mut arc = 0.0;
    for (k, e) in s.elements.iter().enumerate() {
        arc += e.L;
        let T = (line.H.powi(2) + (line.VA + single.W * arc).powi(2)).sqrt();
        relative(
            e.solution.fairlead_tension(),
            T,
            1e-8,
            &format!("element {} tension", k + 1),
        );
    }
}

#[test]
fn fig5_with_equal_segments_gives_table_1_corrected() {
    // Table 1's corrected tensions are at s = k L/9 (errata 2); the printed deck's segments
    // are 55.55 m, so re-run it with nine segments of 500/9 m.
    let text = deck_text("fig5.map")
        .replace("55.55 ", &format!("{} ", 500.0 / 9.0))
        .replace("55.60 ", &format!("{} ", 500.0 / 9.0));
    let (_, s) = solve_text(&text, EnvironmentSettings::default());
    let table1 = [
        655_966.3,
        726_777.2,
        822_934.1,
        936_663.3,
        1_062_335.9,
        1_196_193.7,
        1_335_778.1,
        1_479_469.1,
        1_626_178.6,
    ];
    for (k, (e, T)) in s.elements.iter().zip(table1).enumerate() {
        rounds_to(
            e.solution.fairlead_tension(),
            T,
            1,
            &format!("Table 1, element {}", k + 1),
        );
    }
}

#[test]
fn fig4_bridle() {
    let (system, s) = solve_text(&deck_text("fig4.map"), EnvironmentSettings::default());
    let node = |id: usize| system.nodes.iter().position(|n| n.id == id).unwrap();
    printed(s.node_forces[node(1)][0], 158_079.0, 0, "node 1 FX");
    printed(s.node_forces[node(1)][1], 0.0, 0, "node 1 FY");
    printed(s.node_forces[node(1)][2], 0.0, 0, "node 1 FZ");
    let p2 = s.positions[node(2)];
    printed(p2[0], 64.012, 3, "node 2 X");
    printed(p2[1], 0.0, 3, "node 2 Y");
    printed(p2[2], -115.425, 3, "node 2 Z");
    printed(s.node_forces[node(3)][0], -202_389.0, 0, "node 3 FX");
    printed(s.node_forces[node(3)][1], 91_970.0, 0, "node 3 FY");
    printed(s.node_forces[node(4)][0], -202_389.0, 0, "node 4 FX");
    printed(s.node_forces[node(4)][1], -91_970.0, 0, "node 4 FY");
    printed(s.elements[1].L, 115.92, 2, "element 2 L");
    printed(s.elements[2].L, 115.92, 2, "element 3 L");
    // The prescribed vessel forces hold.
    assert_eq!(s.node_forces[node(3)][2], 500_000.0);
}

#[test]
fn fig8_table_2_and_the_buoy() {
    let (system, s) = solve_text(&deck_text("fig8.map"), EnvironmentSettings::default());
    // Table 2 as corrected in reference/paper.md (element 9: l = 214.13), MAP column.
    let table2: [(&[usize], f64, f64, f64, f64); 5] = [
        (&[1, 4], 363.27, 254.60, 516_315.0, 1_069_377.0),
        (&[2, 6], 28.61, 85.40, 323_831.0, 982_562.0),
        (&[3, 5], 28.46, 85.40, 101_892.0, 321_982.0),
        (&[7, 8], 88.02, -20.13, 143_286.0, 92_188.0),
        (&[9], 214.13, 234.47, 236_345.0, 821_147.0),
    ];
    for (ids, l, h, H, V) in table2 {
        for &id in ids {
            let e = &s.elements[id - 1];
            printed(e.l, l, 2, &format!("element {id} l"));
            // Elements 7 and 8: the paper prints -20.13 for both. Signed (errata 5), element 7
            // (node 2 -> 9) falls by 20.13 m and element 8 (node 9 -> 6) rises by as much.
            let signed_h = if id == 8 { -h } else { h };
            printed(e.h, signed_h, 2, &format!("element {id} h"));
            printed(e.solution.H, H, 0, &format!("element {id} H"));
            // Element 8 runs from node 9 up to node 6, element 7's mirror image reversed: the
            // table's V for it is the force at node 9, its anchor end (-V_A).
            let v = if id == 8 {
                -e.solution.VA
            } else {
                e.solution.V
            };
            printed(v, V, 0, &format!("element {id} V"));
        }
    }
    // Eq. 18 at node 9: the vertical line forces carry the buoy, rho g B = 1,005,525 N.
    let env = system.environment;
    let buoyancy = env.rho * env.g * 100.0;
    let (e7, e8, e9) = (
        &s.elements[6].solution,
        &s.elements[7].solution,
        &s.elements[8].solution,
    );
    let lift = e7.V + e9.V - e8.VA;
    assert!(
        (lift - buoyancy).abs() <= 1.0,
        "V7 + V9 - VA8 = {lift} vs {buoyancy}"
    );
}

fn openfast(name: &str, depth: f64) -> (System, Solution) {
    solve_text(
        &deck_text(name),
        EnvironmentSettings {
            depth: Some(depth),
            rho: Some(1025.0),
            g: Some(9.80665),
        },
    )
}

#[test]
fn oc3_hywind_at_zero_offset() {
    let (_, s) = openfast("OC3Hywind_MAP.dat", 320.0);
    assert_eq!(s.elements.len(), 3, "repeat 240 120 makes three lines");
    assert_eq!(
        s.iterations, 0,
        "no Connect nodes, no iterated lengths: no outer loop"
    );
    // MAP++ r-test summary: line 1; lines 2 and 3 differ in MAP++ only because it rounds the
    // repeated coordinates to 1e-4 m (we do not), so all three compare with line 1's values
    // and with MAP++'s lines 2, 3 within 1e-6.
    for (i, e) in s.elements.iter().enumerate() {
        let e = &e.solution;
        relative(e.H, 736_939.290, 1e-6, &format!("OC3 line {} H", i + 1));
        relative(e.V, 535_727.992, 1e-6, &format!("OC3 line {} V", i + 1));
        relative(
            e.H,
            736_939.764,
            1e-6,
            &format!("OC3 line {} H vs MAP++ 2,3", i + 1),
        );
        relative(e.HA, 736_845.198, 1e-6, &format!("OC3 line {} HA", i + 1));
        rounds_to(e.LB, 134.785, 3, &format!("OC3 line {} L_B", i + 1));
        relative(
            e.fairlead_tension(),
            911_089.457,
            1e-6,
            &format!("OC3 line {} T", i + 1),
        );
        // ... and the 40-digit single-line reference (single_line.json F01_OC3).
        relative(e.H, 736_939.290_139_502_5, 1e-9, "OC3 H vs 40-digit");
        relative(e.V, 535_727.991_817_739_6, 1e-9, "OC3 V vs 40-digit");
    }
}

#[test]
fn oc4_semisubmersible_at_zero_offset() {
    let (_, s) = openfast("OC4Semi_MAP.dat", 200.0);
    assert_eq!(s.elements.len(), 3);
    for (i, e) in s.elements.iter().enumerate() {
        let e = &e.solution;
        // MAP++ 1.10 summary and a current MAP++ (909,408.426 / 631,704.299): both within 1e-6.
        for (H, V) in [(909_408.441, 631_704.309), (909_408.426, 631_704.299)] {
            relative(e.H, H, 1e-6, &format!("OC4 line {} H", i + 1));
            relative(e.V, V, 1e-6, &format!("OC4 line {} V", i + 1));
        }
        rounds_to(e.LB, 242.346, 3, &format!("OC4 line {} L_B", i + 1));
    }
}

/// A chain of 1000 stiff 0.5 m steel segments is exactly one elastic catenary of 500 m, cold
/// and after warm 0.1 m moves of its fairlead. Its node residuals bottom out at their rounding
/// floor (~1e-8 of the tension) before the element forces are exact, and the forces are off by
/// the sum of those imbalances: the solve must not stop there (it did, 5.9e-7 off, before the
/// convergence test also asked the Newton correction to change no element force by more than
/// the tolerance).
#[test]
fn chain_of_1000_segments_equals_the_single_catenary_warm_and_cold() {
    let n = 1000;
    let text = msqs::tools::scenes::chain_deck(n);
    let parsed = deck::parse(&text).expect("deck parses");
    let system = System::from_deck(
        &parsed.deck,
        &EnvironmentSettings::default(),
        &mut Vec::new(),
    )
    .expect("system");
    let props = LineProperties {
        L: 500.0,
        ..system.elements[0].properties
    };
    let fairlead = system.elements[n - 1].fairlead;
    let mut eq = Equilibrium::new(system);
    let base = eq.positions()[fairlead];
    let exact = ElementOptions {
        tolerance: 1e-14,
        ..ElementOptions::default()
    };
    for (step, dx) in [0.0, 0.1, 0.0, 0.1, 0.0].into_iter().enumerate() {
        eq.set_position(fairlead, [base[0] + dx, base[1], base[2]])
            .unwrap();
        let s = eq.solve().unwrap_or_else(|e| panic!("step {step}: {e}"));
        let (ra, rf) = (s.positions[0], s.positions[fairlead]);
        let l = (rf[0] - ra[0]).hypot(rf[1] - ra[1]);
        let single = solve(l, rf[2] - ra[2], &props, None, &exact).unwrap();
        let (top, bottom) = (&s.elements[n - 1].solution, &s.elements[0].solution);
        let scale = single.fairlead_tension();
        for (what, got, want) in [
            ("H", top.H, single.H),
            ("V", top.V, single.V),
            ("HA", bottom.HA, single.HA),
            ("VA", bottom.VA, single.VA),
        ] {
            assert!(
                (got - want).abs() <= 1e-8 * scale,
                "step {step} (dx = {dx}): {what} = {got} vs the single catenary's {want} \
                 ({:.1e} of the tension)",
                (got - want).abs() / scale
            );
        }
    }
}
