//! The stress generator: a short run verifies, and the checker catches wrong answers.

use msqs::equilibrium::{Equilibrium, SolveError};
use msqs::stress::{
    check, generate, run, run_scene, summarise, vertical_support_scan, Family, Outcome, Scene,
};

/// The failed scenes of a run, one line each with what re-runs them.
fn failures(seed: u64, count: usize) -> Vec<String> {
    run(seed, count)
        .iter()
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
fn short_run_has_no_failures() {
    let f = failures(1, 300);
    assert!(f.is_empty(), "{}", f.join("\n"));
    let summary = summarise(&run(1, 300));
    assert_eq!(summary.len(), Family::ALL.len());
    assert!(summary.iter().all(|s| s.verified > 0), "{summary:?}");
}

/// The vessel positions of `scene` at offset `step`.
fn vessel_positions(scene: &Scene, step: usize) -> Vec<(usize, [f64; 3])> {
    let o = scene.offsets[step];
    scene
        .system
        .vessel_nodes()
        .into_iter()
        .map(|v| {
            let p = scene.system.nodes[v].position;
            (v, [p[0] + o[0], p[1] + o[1], p[2] + o[2]])
        })
        .collect()
}

/// Formerly failing spread-buoy scenes (seed 1: 35, 119, 287; 5447 at its second offset,
/// where the buoy needs only 1.7 N of support) have no equilibrium with every buoy off the
/// seabed: the line from a buoy to the vessel may not rest on the seabed (its anchor, the
/// buoy, is not a fixed seabed node), so its catenary sags below the seabed and hangs more
/// weight on the buoy than the buoy's net lift. They are rejected, and independently of the
/// solver a scan over the buoys' height shows a buoy that needs upward support at every
/// height from the seabed to the fairleads' depth. (The seabed probe used to give that line
/// seabed contact, V_A = 0, and so found every net-buoyant node lifting off.)
#[test]
fn sinking_buoys_are_rejected_for_a_reason_the_height_scan_confirms() {
    for (index, step) in [(35, 0), (119, 0), (287, 0), (5447, 1)] {
        let scene = generate(1, index);
        assert_eq!(scene.family, Family::SpreadBuoy);
        let r = run_scene(&scene);
        let Outcome::Rejected(reason) = &r.outcome else {
            panic!("scene {index}: {:?}", r.outcome);
        };
        assert!(
            reason.starts_with(&format!("step {step}: no equilibrium off the seabed"))
                && reason.contains("of seabed support")
                && reason.contains("was driven onto the seabed"),
            "scene {index}: {reason}"
        );
        let positions = vessel_positions(&scene, step);
        let depth = scene.system.environment.depth;
        let top = depth + positions[0].1[2];
        let mut heights = vec![0.0];
        let mut h = 1e-6;
        while h < top {
            heights.push(h);
            h *= 2.0;
        }
        heights.push(top * (1.0 - 1e-6));
        let rows: Vec<Vec<(usize, f64)>> =
            vertical_support_scan(&scene.system, &positions, &heights)
                .into_iter()
                .zip(&heights)
                .map(|(row, h)| row.unwrap_or_else(|e| panic!("scene {index} at {h} m: {e}")))
                .collect();
        let sinking = (0..rows[0].len())
            .filter(|&j| rows.iter().all(|row| row[j].1 > 0.0))
            .count();
        assert!(sinking > 0, "scene {index}: {rows:?}");
    }
}

/// The solver says why: the buoy ends on the seabed still pulled down, by what the pinned
/// probe finds it needs (seed 1, scene 287: 1.9488e3 N, within 0.1 %).
#[test]
fn a_sinking_buoy_is_reported_on_the_seabed_with_its_pull() {
    let scene = generate(1, 287);
    let mut eq = Equilibrium::new(scene.system.clone());
    for (v, p) in vessel_positions(&scene, 0) {
        eq.set_position(v, p).unwrap();
    }
    match eq.solve() {
        Err(SolveError::OnSeabed { z, depth, pull, .. }) => {
            assert!((z + depth).abs() <= 1e-6 * depth, "z = {z}");
            assert!((pull - 1948.75).abs() <= 2.0, "pull = {pull}");
        }
        other => panic!("{other:?}"),
    }
}

/// Formerly failing spread-buoy scenes that do have an equilibrium (seed 3: 4559, 7955): on a
/// ramp a buoy ends right below its vessel (l = 0: the line up to the vessel folded, the line
/// to the anchor slack, no lateral stiffness at the buoy), and the singular Jacobian used to
/// stop the solve.
#[test]
fn buoys_right_below_their_vessel_verify() {
    for index in [4559, 7955] {
        let r = run_scene(&generate(3, index));
        assert_eq!(r.outcome, Outcome::Verified, "scene {index}: {:?}", r.log);
    }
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
