//! The stress generator: a short run verifies, and the checker catches wrong answers.

use msqs::equilibrium::Equilibrium;
use msqs::tools::stress::{
    check, generate, no_equilibrium, run, run_scene, summarise, vertical_support_scan, Family,
    Outcome, ScanError, Scene, Support,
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

/// 2000 scenes of one seed: nothing fails, clumps rest on the seabed in many of them and those
/// verify (the checker's contact conditions: z = -depth, R >= 0, the vertical balance with R,
/// the lines from the resting node checked with their anchor on the seabed), and the only
/// rejections are buoys for which the independent height scan shows that the model has no
/// equilibrium.
#[test]
fn clumps_rest_on_the_seabed_and_only_sinking_buoys_are_rejected() {
    let results = run(2, 2000);
    let failed: Vec<String> = results
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Failed(m) => Some(format!("--seed 2 --only {}: {m}", r.index)),
            _ => None,
        })
        .collect();
    assert!(failed.is_empty(), "{}", failed.join("\n"));
    for r in &results {
        if let Outcome::Rejected(m) = &r.outcome {
            assert_eq!(r.family, Family::SpreadBuoy, "scene {}: {m}", r.index);
            assert!(
                m.contains("the model has no equilibrium")
                    && m.contains("cannot rest on the seabed")
                    && m.contains("through the seabed"),
                "scene {}: {m}",
                r.index
            );
        }
    }
    let summary = summarise(&results);
    let clump = summary
        .iter()
        .find(|s| s.family == Family::SpreadClump)
        .unwrap();
    assert_eq!(clump.verified, clump.count, "{clump:?}");
    assert!(clump.on_seabed >= clump.count / 4, "{clump:?}");
    assert!(
        summary
            .iter()
            .filter(|s| s.family != Family::SpreadClump)
            .all(|s| s.on_seabed == 0),
        "{summary:?}"
    );
}

/// Clump scenes whose clumps come to rest on the seabed (seed 1: 10, 22, 34 at its second
/// offset; without node-seabed contact they have no equilibrium) solve, and the reaction agrees with an independent formulation: the clumps
/// pinned at z = -depth (z no longer solved, the vertical force that holds them there a
/// reaction) where the line to the vessel is fully suspended, so that contact does not matter.
#[test]
fn resting_clumps_verify_and_their_reaction_is_the_pinned_support() {
    let mut compared = 0;
    for (index, step) in [(10, 0), (22, 0), (34, 1)] {
        let scene = generate(1, index);
        assert_eq!(scene.family, Family::SpreadClump);
        let r = run_scene(&scene);
        assert_eq!(r.outcome, Outcome::Verified, "scene {index}: {:?}", r.log);
        assert!(r.on_seabed, "scene {index}: {:?}", r.log);
        let mut eq = Equilibrium::new(scene.system.clone());
        for k in 0..=step {
            for (v, p) in vessel_positions(&scene, k) {
                eq.set_position(v, p).unwrap();
            }
            let s = eq.solve().unwrap();
            if k < step {
                continue;
            }
            assert!(check(&scene.system, &s).verified());
            let depth = scene.system.environment.depth;
            let pinned = vertical_support_scan(&scene.system, &vessel_positions(&scene, k), &[0.0])
                .remove(0)
                .unwrap_or_else(|e| panic!("scene {index}: {e}"));
            for p in pinned {
                let Some(reaction) = s.seabed_reactions[p.node] else {
                    continue;
                };
                assert_eq!(s.positions[p.node][2], -depth);
                // Only where the line from the clump to its vessel hangs free.
                let to_vessel = scene
                    .system
                    .elements
                    .iter()
                    .position(|e| e.anchor == p.node)
                    .unwrap();
                if s.elements[to_vessel].solution.VA <= 0.0 {
                    continue;
                }
                assert!(
                    (reaction - p.force).abs() <= 1e-9 * s.force_scale,
                    "scene {index}, node index {}: R = {reaction}, pinned {}",
                    p.node,
                    p.force
                );
                compared += 1;
            }
        }
    }
    assert!(compared >= 3, "{compared}");
}

/// Spread-buoy scenes (seed 1: 35, 119, 287; 5447 at its second offset, where the buoy needs
/// only 1.7 N of support) for which the model has no equilibrium: a buoy cannot rest on the
/// seabed (the lines there lie flat or pull it up), and off the seabed the line from a buoy to
/// the vessel, free of the seabed because its anchor (the buoy) is off it, sags through the
/// seabed and hangs more weight on the buoy than its net lift, at every height from the seabed
/// to the fairleads' depth. They are rejected with that evidence, which this test re-derives.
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
            reason.starts_with(&format!("step {step}: the model has no equilibrium"))
                && reason.contains("cannot rest on the seabed"),
            "scene {index}: {reason}"
        );
        let positions = vessel_positions(&scene, step);
        let depth = scene.system.environment.depth;
        let top = depth + positions[0].1[2];
        let mut heights = vec![1e-9];
        let mut h = 1e-6;
        while h < top {
            heights.push(h);
            h *= 1.5;
        }
        heights.push(top * (1.0 - 1e-6));
        let rows: Vec<Vec<Support>> = vertical_support_scan(&scene.system, &positions, &heights)
            .into_iter()
            .zip(&heights)
            .map(|(row, h)| row.unwrap_or_else(|e| panic!("scene {index} at {h} m: {e}")))
            .collect();
        let sinking = (0..rows[0].len())
            .filter(|&j| rows.iter().all(|row| row[j].force > 0.0) && rows[0][j].lowest < 0.0)
            .count();
        assert!(sinking > 0, "scene {index}: {rows:?}");
    }
}

/// The solver does not converge where no equilibrium exists (seed 1, scene 287), and the
/// scan finds what holds a buoy down just above the seabed: 1.9488e3 N (within 0.1 %; the
/// pull on the buoy when it is driven onto the seabed).
#[test]
fn a_sinking_buoy_fails_to_solve_and_the_scan_finds_its_pull() {
    let scene = generate(1, 287);
    let positions = vessel_positions(&scene, 0);
    let mut eq = Equilibrium::new(scene.system.clone());
    for &(v, p) in &positions {
        eq.set_position(v, p).unwrap();
    }
    assert!(eq.solve().is_err());
    let row = vertical_support_scan(&scene.system, &positions, &[1e-6])
        .remove(0)
        .unwrap();
    for s in row {
        assert!((s.force - 1948.75).abs() <= 2.0, "{s:?}");
        assert!(s.lowest < -200.0, "{s:?}");
    }
}

/// Spread-buoy scenes that do have an equilibrium where the outer Jacobian is singular (seed 3:
/// 4559, 7955): on a ramp a buoy ends right below its vessel (l = 0: the line up to the vessel
/// folded, the line to the anchor slack, no lateral stiffness at the buoy), and the solve
/// still converges.
#[test]
fn buoys_right_below_their_vessel_verify() {
    for index in [4559, 7955] {
        let r = run_scene(&generate(3, index));
        assert_eq!(r.outcome, Outcome::Verified, "scene {index}: {:?}", r.log);
    }
}

/// The height scan says why it shows no missing equilibrium: no fairlead above the seabed to
/// scan up to, or (a clump scene, whose clumps are not buoys) the force that holds each Connect
/// node at every height, none of them a buoy pulled down everywhere.
#[test]
fn the_height_scan_says_why_it_finds_nothing() {
    let scene = generate(1, 10);
    assert_eq!(scene.family, Family::SpreadClump);
    let positions = vessel_positions(&scene, 0);
    let depth = scene.system.environment.depth;
    let sunk: Vec<_> = positions
        .iter()
        .map(|&(v, p)| (v, [p[0], p[1], -2.0 * depth]))
        .collect();
    assert_eq!(
        no_equilibrium(&scene.system, &sunk),
        Err(ScanError::NoFairleadAbove)
    );
    let e = no_equilibrium(&scene.system, &positions).expect_err("clumps are not buoys");
    let ScanError::NoBuoyWithoutEquilibrium { forces } = &e else {
        panic!("{e:?}")
    };
    let connect = scene
        .system
        .nodes
        .iter()
        .filter(|n| n.kind == msqs::deck::NodeKind::Connect)
        .count();
    assert!(forces.len() > 10, "{forces:?}");
    assert!(forces.iter().all(|(_, f)| f.len() == connect), "{forces:?}");
    assert!(
        e.to_string()
            .starts_with("the height scan finds no buoy without an equilibrium"),
        "{e}"
    );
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

/// A solved scene of `family` with no node on the seabed (the first of seed 1).
fn solved(family: Family) -> (msqs::model::System, msqs::equilibrium::Solution) {
    for i in 0..1000 {
        let scene = generate(1, i);
        if scene.family != family {
            continue;
        }
        let mut eq = Equilibrium::new(scene.system.clone());
        if let Ok(s) = eq.solve() {
            assert!(check(&scene.system, &s).verified());
            if s.seabed_reactions.iter().all(Option::is_none) {
                return (scene.system, s);
            }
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

/// Seed 1, scene 10 at its second offset: clumps (nodes 3 and 9) rest on the seabed, and the
/// line from node 9 to its vessel lies on the seabed from it.
fn resting() -> (msqs::model::System, msqs::equilibrium::Solution) {
    let scene = generate(1, 10);
    let mut eq = Equilibrium::new(scene.system.clone());
    let mut s = None;
    for step in 0..2 {
        for (v, p) in vessel_positions(&scene, step) {
            eq.set_position(v, p).unwrap();
        }
        s = Some(eq.solve().unwrap());
    }
    (scene.system, s.unwrap())
}

#[test]
fn checker_catches_wrong_contact() {
    let (system, good) = resting();
    let c = check(&system, &good);
    assert!(c.verified(), "{:?}", c.problems);
    let depth = system.environment.depth;
    let node = 8; // node 9
    let reaction = good.seabed_reactions[node].expect("node 9 rests on the seabed");
    assert!(reaction > 0.0);
    let line = system
        .elements
        .iter()
        .position(|e| e.anchor == node)
        .unwrap();
    assert!(
        good.elements[line].solution.LB > 0.0,
        "{:?}",
        good.elements[line]
    );
    let fails = |bad: &msqs::equilibrium::Solution, what: &str| {
        let c = check(&system, bad);
        assert!(!c.verified(), "{what}: {c:?}");
        c.problems.join("; ")
    };
    // A wrong reaction, or none: the vertical balance no longer closes.
    let mut bad = good.clone();
    bad.seabed_reactions[node] = Some(reaction * (1.0 + 1e-6));
    assert!(fails(&bad, "R off").contains("FZ force balance"));
    let mut bad = good.clone();
    bad.seabed_reactions[node] = None;
    assert!(fails(&bad, "R dropped").contains("FZ force balance"));
    // The seabed pulling a node down.
    let mut bad = good.clone();
    bad.seabed_reactions[node] = Some(-reaction);
    assert!(fails(&bad, "R < 0").contains("seabed reaction R"));
    // A reaction on a node without seabed contact (a vessel node).
    let mut bad = good.clone();
    bad.seabed_reactions[7] = Some(0.0);
    assert!(fails(&bad, "vessel R").contains("no seabed contact"));
    // Resting, but off the seabed.
    let mut bad = good.clone();
    bad.positions[node][2] = -depth + 1e-3;
    assert!(fails(&bad, "lifted").contains("rests on the seabed but z"));
    // Below the seabed.
    let mut bad = good.clone();
    bad.positions[node][2] = -depth * (1.0 + 1e-6);
    assert!(fails(&bad, "sunk").contains("below the seabed"));
    // The line lying on the seabed from the resting node: a wrong seabed length, and the same
    // answer checked against a line that may not touch the seabed (omit_contact).
    let mut bad = good.clone();
    bad.elements[line].solution.LB *= 1.0 + 1e-6;
    assert!(fails(&bad, "L_B").contains("span residual"));
    let mut omit = system.clone();
    omit.elements[line].omit_contact = true;
    assert!(!check(&omit, &good).verified());
}

#[test]
fn farm_scenes_move_several_bodies_each_on_its_own_and_verify() {
    use msqs::tools::stress::FARM_INDEX_BASE;
    let (mut shared, mut buoys, mut anchors) = (0, 0, 0);
    for k in 0..40 {
        let scene = generate(2, FARM_INDEX_BASE + k);
        assert_eq!(scene.family, Family::Farm);
        let bodies = scene.system.bodies.len();
        assert!((2..=9).contains(&bodies), "{}", scene.description);
        assert_eq!(scene.poses.len(), scene.offsets.len());
        assert!(scene.poses.iter().all(|p| p.len() == bodies));
        let last = scene.poses.last().unwrap();
        assert_ne!(last[0], last[1], "bodies move on their own");
        let r = run_scene(&scene);
        assert_eq!(
            r.outcome,
            Outcome::Verified,
            "{}: {:?}",
            scene.description,
            r.log
        );
        shared += scene.description.contains("shared=true") as usize;
        buoys += scene.description.contains("buoys=true") as usize;
        anchors += scene.description.contains("shared_anchors=true") as usize;
    }
    // Every kind of farm is drawn.
    assert!(
        shared > 0 && buoys > 0 && anchors > 0,
        "{shared} {buoys} {anchors}"
    );
    // A run of N scenes has N / 12 farms (rounded up) after the others, whose indices stay.
    let results = run(2, 25);
    assert_eq!(results.len(), 25 + 3);
    assert!(results[..25].iter().all(|r| r.family != Family::Farm));
    assert!(results[25..].iter().all(|r| r.family == Family::Farm));
}
