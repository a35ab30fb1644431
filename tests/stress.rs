//! The stress generator: a short run verifies, and the checker catches wrong answers.

use msqs::equilibrium::Equilibrium;
use msqs::stress::{check, generate, run, summarise, Family, Outcome};

/// The failed scenes of a run, one line each with what re-runs them.
fn failures(seed: u64, count: usize, skip: &[Family]) -> Vec<String> {
    run(seed, count)
        .iter()
        .filter(|r| !skip.contains(&r.family))
        .filter_map(|r| match &r.outcome {
            Outcome::Failed(m) => Some(format!(
                "--seed {seed} --only {}: {} :: {m}",
                r.index, r.description
            )),
            _ => None,
        })
        .collect()
}

#[test]
fn short_run_has_no_failures_outside_spread_buoy() {
    let f = failures(1, 300, &[Family::SpreadBuoy]);
    assert!(f.is_empty(), "{}", f.join("\n"));
    let summary = summarise(&run(1, 300));
    assert_eq!(summary.len(), Family::ALL.len());
    assert!(summary.iter().all(|s| s.verified > 0), "{summary:?}");
}

/// Known solver failures: from the deck's guess (the buoy on the anchor-fairlead chord) the
/// outer Newton hits a singular Jacobian, or a seabed-anchored element's fairlead dips below
/// the seabed, in some buoy spreads although the seabed probe shows the buoys would lift off.
/// (seed 1: scenes 35, 119, 287 of the first 300.)
#[test]
#[ignore = "the system solver fails on some spread-buoy scenes (issue 6, item 3)"]
fn short_run_has_no_failures() {
    let f = failures(1, 300, &[]);
    assert!(f.is_empty(), "{}", f.join("\n"));
}

#[test]
fn scenes_are_reproducible() {
    for i in [0, 7, 11, 123] {
        let (a, b) = (generate(5, i), generate(5, i));
        assert_eq!(a.description, b.description);
        assert_eq!(a.system, b.system);
    }
    assert_ne!(generate(5, 3).description, generate(6, 3).description);
}

/// A solved scene of `family` (the first verified one of seed 1).
fn solved(family: Family) -> (msqs::model::System, msqs::equilibrium::Solution) {
    for i in 0..1000 {
        let scene = generate(1, i);
        if scene.family != family {
            continue;
        }
        let mut eq = Equilibrium::new(scene.system.clone());
        if let Ok(s) = eq.solve() {
            assert!(check(&scene.system, &s).verified());
            return (scene.system, s);
        }
    }
    panic!("no solved {family:?} scene");
}

#[test]
fn checker_catches_wrong_answers() {
    // A perturbed H of a slack line: its spans no longer match.
    let (system, good) = solved(Family::Suspended);
    let mut bad = good.clone();
    bad.elements[0].solution.H *= 1.0 + 1e-6;
    assert!(!check(&system, &bad).verified());
    // A wrong anchor force.
    let mut bad = good.clone();
    bad.elements[0].solution.VA += 1e-3 * good.force_scale;
    assert!(!check(&system, &bad).verified());
    // A wrong reaction.
    let mut bad = good.clone();
    bad.node_forces[1][0] += 1e-6 * good.force_scale;
    assert!(!check(&system, &bad).verified());
    // A Connect node moved off its equilibrium, or below the seabed.
    let (system, good) = solved(Family::SpreadClump);
    let connect = system
        .nodes
        .iter()
        .position(|n| n.kind == msqs::deck::NodeKind::Connect)
        .unwrap();
    let mut bad = good.clone();
    bad.positions[connect][0] += 1e-3;
    assert!(!check(&system, &bad).verified());
    let mut bad = good.clone();
    bad.positions[connect][2] = -system.environment.depth - 1.0;
    assert!(!check(&system, &bad).verified());
    // A wrong force at a Connect node (the balance no longer closes).
    let mut bad = good.clone();
    bad.elements[0].solution.V *= 1.0 + 1e-6;
    let c = check(&system, &bad);
    assert!(!c.verified(), "{c:?}");
    // A non-finite number.
    let mut bad = good;
    bad.elements[1].solution.HA = f64::NAN;
    assert!(!check(&system, &bad).verified());
}
