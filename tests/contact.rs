//! No false failures: node-seabed contact and the globally convergent outer solve.
//!
//! - A clump weight at low tension rests on the seabed: its reaction is the clump's net weight
//!   minus the lines' vertical pull, computed here from the element end forces.
//! - Fig. 4 with a lighter steel line (weightless in water at 1025 kg/m^3, or nearly so) solves
//!   from the deck's own guesses: plain Newton cannot (the slack steel line leaves node 2 and
//!   the nylon lengths a near-null direction), the pseudo-transient fallback does.
//!
//! (The stiffness with resting nodes against central differences is in tests/stiffness.rs.)

use msqs::deck;
use msqs::equilibrium::{Equilibrium, Solution, SolveError};
use msqs::model::{EnvironmentSettings, System};
use serde_json::Value;
use std::process::Command;

fn deck_text(name: &str) -> String {
    let path = format!("{}/tests/data/decks/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn system(text: &str) -> System {
    let parsed = deck::parse(text).expect("deck parses");
    let mut warnings = Vec::new();
    System::from_deck(&parsed.deck, &EnvironmentSettings::default(), &mut warnings).expect("system")
}

fn solve(text: &str) -> Result<Solution, SolveError> {
    Equilibrium::new(system(text)).solve()
}

/// The clump deck with its SOLVER OPTIONS extended by `option`.
fn clump_deck_with(option: &str) -> String {
    let text = deck_text("clump_on_seabed.map");
    assert!(
        text.trim_end().ends_with("(-)"),
        "the deck ends with its options"
    );
    format!("{}\n{option}\n", text.trim_end())
}

/// The clump deck with the upper lines `L` m long (330 in the deck: they lie on the seabed
/// from the clump; 306: they leave the clump upwards and carry part of its weight).
#[allow(non_snake_case)] // L: the paper's unstretched length
fn clump_deck_with_upper_lines(L: f64) -> String {
    let text = deck_text("clump_on_seabed.map");
    let changed = text.replace("chain 330", &format!("chain {L}"));
    assert_eq!(changed.matches(&format!("chain {L} ")).count(), 3);
    changed
}

#[test]
#[allow(non_snake_case)] // L: the paper's unstretched length
fn clump_on_the_seabed_rests_with_its_net_weight_less_the_lines_pull() {
    for L in [330.0, 306.0] {
        clump_rests(&clump_deck_with_upper_lines(L), L == 306.0);
    }
}

#[allow(non_snake_case)] // R: the seabed reaction
fn clump_rests(text: &str, pulled_up: bool) {
    let system = system(text);
    let s = Equilibrium::new(system.clone()).solve().expect("solves");
    let env = system.environment;
    let mut resting = 0;
    for (i, node) in system.nodes.iter().enumerate() {
        let Some(R) = s.seabed_reactions[i] else {
            assert!(
                node.mass == 0.0,
                "node {} has a clump but is not resting",
                node.id
            );
            continue;
        };
        resting += 1;
        assert_eq!(
            s.positions[i][2], -env.depth,
            "node {} is on the seabed",
            node.id
        );
        // The lines' vertical pull on the clump from the element end forces: up by -V where
        // the clump is the fairlead (V is what the line pulls the fairlead down with), up by
        // VA where it is the anchor.
        let mut pull = 0.0;
        for (e, st) in system.elements.iter().zip(&s.elements) {
            if e.fairlead == i {
                pull -= st.solution.V;
            }
            if e.anchor == i {
                pull += st.solution.VA;
            }
        }
        let net_weight = node.mass * env.g - env.rho * env.g * node.displaced_volume;
        let expected = net_weight - pull;
        if pulled_up {
            assert!(pull > 0.1 * net_weight, "node {}: pull {pull} N", node.id);
        } else {
            assert_eq!(
                pull, 0.0,
                "node {}: its lines lie on the seabed there",
                node.id
            );
        }
        assert!(R > 0.0, "node {}: R = {R} N", node.id);
        assert!(
            (R - expected).abs() <= 1e-9 * net_weight,
            "node {}: R = {R} N, net weight {net_weight} N less the lines' pull {pull} N = \
             {expected} N",
            node.id
        );
    }
    assert_eq!(resting, 3, "the three clumps rest on the seabed");
    // The line from each resting clump up to the vessel lies on the seabed from it (when long).
    for (e, st) in system.elements.iter().zip(&s.elements) {
        if system.nodes[e.anchor].mass > 0.0 && !pulled_up {
            assert!(
                st.solution.LB > 0.0,
                "element {}: L_B = {}",
                e.id,
                st.solution.LB
            );
            assert_eq!(st.solution.VA, 0.0);
        }
    }
}

#[test]
fn no_node_contact_finds_no_equilibrium_off_the_seabed() {
    for option in ["no_node_contact", "no_node_contact 2 5 8"] {
        let err = solve(&clump_deck_with(option)).expect_err("no contact: no equilibrium");
        let message = err.to_string();
        assert!(
            matches!(
                err,
                SolveError::OnSeabed { .. } | SolveError::BelowSeabed { .. }
            ),
            "{option}: {message}"
        );
        assert!(message.contains("seabed"), "{option}: {message}");
    }
    // Contact off for one clump only: that clump is the one reported.
    let err = solve(&clump_deck_with("no_node_contact 5")).expect_err("node 5 has no contact");
    assert!(err.to_string().contains("node 5"), "{err}");
}

#[test]
fn no_node_contact_naming_a_missing_node_is_an_error() {
    let parsed = deck::parse(&clump_deck_with("no_node_contact 42")).expect("parses");
    let err = System::from_deck(
        &parsed.deck,
        &EnvironmentSettings::default(),
        &mut Vec::new(),
    )
    .expect_err("node 42 does not exist");
    assert!(err.to_string().contains("node 42"), "{err}");
}

/// Fig. 4 with the steel line's RhoInAir set to `rho` [kg/m^3].
fn fig4_with_steel(rho: f64) -> String {
    let text = deck_text("fig4.map");
    let changed = text.replace("steel 0.25 6500", &format!("steel 0.25 {rho}"));
    assert_ne!(changed, text, "the steel line was found");
    changed
}

/// Node 2 of Fig. 4 solved from the deck's own guesses and from a guess `near` the answer.
fn node2(text: &str) -> [f64; 3] {
    solve(text)
        .expect("solves from the deck's guesses")
        .positions[1]
}

#[test]
fn fig4_with_a_light_steel_line_solves_from_the_decks_guesses() {
    // An independent solution of the 1025 kg/m^3 variant (msqs from a guess near it, residual
    // 9e-14).
    let p = node2(&fig4_with_steel(1025.0));
    let given = [64.29830, 0.0, -50.22629];
    for k in 0..3 {
        assert!(
            (p[k] - given[k]).abs() <= 1e-3,
            "1025 kg/m^3: node 2 at {p:?}, the independent solution at {given:?}"
        );
    }
    // All three variants: the same answer as Newton from a guess next to it.
    for rho in [1025.0, 1100.0, 1300.0] {
        let text = fig4_with_steel(rho);
        let p = node2(&text);
        // 0.2 m further from the anchor in x and z: the steel line stays taut.
        let near = text.replace(
            "#90 #0 #-80",
            &format!("#{:.1} #0 #{:.1}", p[0] - 0.2, p[2] + 0.2),
        );
        assert_ne!(near, text, "node 2's guess was found");
        let q = solve(&near).expect("solves from a near guess");
        let d = (0..3)
            .map(|k| (p[k] - q.positions[1][k]).abs())
            .fold(0.0, f64::max);
        assert!(
            d <= 1e-6,
            "{rho} kg/m^3: {p:?} from the deck, {:?} from a near guess",
            q.positions[1]
        );
        assert!(q.seabed_reactions.iter().all(Option::is_none));
    }
}

#[test]
#[allow(non_snake_case)] // R: the seabed reaction
fn solve_json_reports_each_node_on_the_seabed_and_its_reaction() {
    let deck = format!(
        "{}/tests/data/decks/clump_on_seabed.map",
        env!("CARGO_MANIFEST_DIR")
    );
    let out = Command::new(env!("CARGO_BIN_EXE_msqs"))
        .args(["solve", &deck, "--json"])
        .output()
        .expect("run msqs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let nodes = v["nodes"].as_array().expect("nodes");
    for n in nodes {
        let clump = n["kind"] == "connect";
        assert_eq!(n["on_seabed"], Value::Bool(clump), "{n}");
        let R = n["R"].as_f64().expect("R");
        assert!(if clump { R > 0.0 } else { R == 0.0 }, "{n}");
    }
    // The text output says it too.
    let out = Command::new(env!("CARGO_BIN_EXE_msqs"))
        .args(["solve", &deck])
        .output()
        .expect("run msqs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("rests on the seabed").count(), 3, "{text}");
}
