//! The farm generator (`msqs::tools::farm`, `msqs farm`): generated decks parse with the right
//! counts, the new lines pull with the anchor lines' horizontal tension at rest, every body
//! balances at rest, the layout's symmetries hold, and bad input is refused, in the farm's
//! words by the library and with the options' names by the command line.

use msqs::body::place_bodies;
use msqs::catenary::LineProperties;
use msqs::deck::BodyId;
use msqs::deck::{self, NodeKind};
use msqs::element::{self, ElementOptions};
use msqs::equilibrium::{Equilibrium, Solution};
use msqs::model::{EnvironmentSettings, System};
use msqs::tools::farm::{self, Farm, FarmError, FarmSpec, Item, LineKind, NoSharedLines, Platform};
use msqs::vessel::Pose;

use crate::cli::msqs;

fn spec(rows: usize, cols: usize, shared: bool, anchors: bool, buoys: bool) -> FarmSpec {
    FarmSpec {
        shared,
        shared_anchors: anchors,
        buoys,
        ..FarmSpec::new(rows, cols)
    }
}

fn generate(s: &FarmSpec) -> Farm {
    farm::generate(s).unwrap_or_else(|e| panic!("{s:?}: {e}"))
}

/// The BODIES rows as written: (id, reference, node ids).
fn bodies_section(text: &str) -> Vec<(usize, [f64; 3], Vec<usize>)> {
    let mut rows = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        let header = line.trim_start().starts_with("--");
        if header {
            inside = line.to_ascii_uppercase().contains("BODIES");
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        if !inside || words.is_empty() || words[0] == "Body" || words[0].starts_with('(') {
            continue;
        }
        let n = |i: usize| words[i].parse::<f64>().unwrap();
        rows.push((
            words[0].parse().unwrap(),
            [n(1), n(2), n(3)],
            words[4..].iter().map(|w| w.parse().unwrap()).collect(),
        ));
    }
    rows
}

fn parse(text: &str) -> deck::Deck {
    deck::parse(text)
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
        .deck
}

fn system(text: &str) -> System {
    System::from_deck(
        &parse(text),
        &EnvironmentSettings::default(),
        &mut Vec::new(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The expected (nodes, elements, Connect nodes) of a default-spar farm.
fn expected_counts(
    r: usize,
    c: usize,
    shared: bool,
    anchors: bool,
    buoys: bool,
) -> (usize, usize, usize) {
    let (xp, yp) = (r * (c - 1), (r - 1) * c);
    let x_line = shared && c > 1;
    let y_line = shared && !anchors && r > 1;
    let x_anchor = !shared && anchors && c > 1;
    let y_anchor = anchors && r > 1;
    let outside = 4 * r * c
        - 2 * xp * usize::from(x_line || x_anchor)
        - 2 * yp * usize::from(y_line || y_anchor);
    let lines = xp * usize::from(x_line) + yp * usize::from(y_line);
    let shared_anchors = xp * usize::from(x_anchor) + yp * usize::from(y_anchor);
    let buoy_count = if buoys { lines } else { 0 };
    let nodes = 4 * r * c + outside + shared_anchors + buoy_count;
    let elements = outside + lines + buoy_count + 2 * shared_anchors;
    (nodes, elements, buoy_count)
}

#[test]
fn generated_decks_parse_with_the_counts_of_their_layout() {
    for (r, c) in [(3, 3), (2, 4), (1, 3), (4, 1), (1, 1), (2, 2)] {
        for (shared, anchors, buoys) in [
            (false, false, false),
            (true, false, false),
            (true, false, true),
            (false, true, false),
            (true, true, false),
            (true, true, true),
        ] {
            let s = spec(r, c, shared, anchors, buoys);
            let has_lines = shared && (c > 1 || (!anchors && r > 1));
            if buoys && !has_lines {
                assert!(farm::generate(&s).is_err(), "{s:?} has no shared line");
                continue;
            }
            let f = generate(&s);
            let d = parse(&f.deck);
            let (nodes, elements, connect) = expected_counts(r, c, shared, anchors, buoys);
            let kinds = |k: NodeKind| d.nodes.iter().filter(|n| n.kind == k).count();
            let what = format!("{r} x {c} shared {shared} anchors {anchors} buoys {buoys}");
            assert_eq!(d.nodes.len(), nodes, "{what}");
            assert_eq!(d.lines.len(), elements, "{what}");
            assert_eq!(kinds(NodeKind::Connect), connect, "{what}");
            assert_eq!(kinds(NodeKind::Vessel), 4 * r * c, "{what}");
            let sm = &f.summary;
            assert_eq!(
                (sm.nodes, sm.elements, sm.buoys, sm.bodies.len()),
                (nodes, elements, connect, r * c),
                "{what}"
            );
            assert_eq!(
                sm.anchor_lines + sm.shared_lines + sm.buoys + sm.shared_anchor_lines,
                elements,
                "{what}"
            );
            // BODIES: 1..R*C row-major, 4 Vessel nodes each, every Vessel node once; the
            // parser reads what the summary says.
            let bodies = bodies_section(&f.deck);
            assert_eq!(bodies.len(), r * c, "{what}");
            assert_eq!(d.bodies.len(), r * c, "{what}");
            for (row, info) in d.bodies.iter().zip(&sm.bodies) {
                assert_eq!(row.id, BodyId::Number(info.id as u64));
                assert_eq!(row.reference, info.reference);
                let ids: Vec<usize> = row.nodes.iter().map(|n| n + 1).collect();
                assert_eq!(ids, info.nodes);
            }
            let mut seen = vec![0; d.nodes.len()];
            for (k, (id, reference, ids)) in bodies.iter().enumerate() {
                assert_eq!(*id, k + 1);
                let (row, col) = (k / c, k % c);
                let want = [
                    (col as f64 - (c as f64 - 1.0) / 2.0) * sm.spacing,
                    (row as f64 - (r as f64 - 1.0) / 2.0) * sm.spacing,
                    0.0,
                ];
                for a in 0..3 {
                    assert!((reference[a] - want[a]).abs() < 1e-6, "{what}: body {id}");
                }
                assert_eq!(ids.len(), 4);
                assert_eq!(ids, &sm.bodies[k].nodes);
                for &n in ids {
                    assert_eq!(d.nodes[n - 1].kind, NodeKind::Vessel);
                    seen[n - 1] += 1;
                }
            }
            for (n, node) in d.nodes.iter().enumerate() {
                let want = usize::from(node.kind == NodeKind::Vessel);
                assert_eq!(seen[n], want, "{what}: node {}", n + 1);
            }
            // The header says what made it.
            assert!(f.deck.starts_with("! Generated by msqs"), "{what}");
        }
    }
}

/// The horizontal tension each line puts on its Vessel end(s) at the deck's positions (a
/// buoy at its `#` guess), from `element::solve` directly.
#[allow(non_snake_case)] // H: the paper's horizontal tension
fn vessel_H(sys: &System) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    for (i, e) in sys.elements.iter().enumerate() {
        let (a, f) = (&sys.nodes[e.anchor], &sys.nodes[e.fairlead]);
        let l = (f.position[0] - a.position[0]).hypot(f.position[1] - a.position[1]);
        let h = f.position[2] - a.position[2];
        let s = element::solve(l, h, &e.properties, None, &ElementOptions::default()).unwrap();
        if f.kind == NodeKind::Vessel {
            out.push((i, s.H));
        }
        if a.kind == NodeKind::Vessel {
            out.push((i, s.HA));
        }
    }
    out
}

#[test]
#[allow(non_snake_case)] // H: the paper's horizontal tension
fn every_line_pulls_its_platform_with_the_anchor_lines_horizontal_tension() {
    for (shared, anchors, buoys) in [
        (true, false, false),
        (true, false, true),
        (false, true, false),
        (true, true, false),
        (true, true, true),
    ] {
        let f = generate(&spec(3, 3, shared, anchors, buoys));
        let sys = system(&f.deck);
        let hs = vessel_H(&sys);
        let anchor_H = f
            .summary
            .sizing
            .iter()
            .find(|z| z.kind == LineKind::Platform)
            .unwrap()
            .H;
        assert!(anchor_H > 7e5 && anchor_H < 7.5e5, "{anchor_H}");
        assert_eq!(hs.len(), 4 * 9);
        for (i, h) in hs {
            assert!(
                (h - anchor_H).abs() <= 1e-9 * anchor_H,
                "shared {shared} anchors {anchors} buoys {buoys}: element {} H {h} vs {anchor_H}",
                i + 1
            );
        }
        // The summary's numbers are the deck's.
        for z in &f.summary.sizing {
            assert!((z.H - z.target_H).abs() <= 1e-9 * z.target_H, "{z:?}");
            if let Some(c) = z.clearance {
                assert!(c >= 0.5 * 250.0 - 1e-6 || buoys, "{z:?}");
            }
        }
    }
}

#[test]
fn default_spacing_keeps_the_shared_line_halfway_clear() {
    let f = generate(&spec(2, 2, true, false, false));
    assert_eq!(f.summary.spacing, 1020.0);
    let z = f
        .summary
        .sizing
        .iter()
        .find(|z| z.kind == LineKind::Shared)
        .unwrap();
    // Drop from the fairleads (z = -70) to the seabed (-320): 250 m; at most half of it.
    let sag = z.sag.unwrap();
    assert!(sag <= 125.0 && sag > 110.0, "{sag}");
    assert!((z.clearance.unwrap() - (250.0 - sag)).abs() < 1e-9);
    // 10 m more would sag past halfway.
    let wider = farm::generate(&FarmSpec {
        spacing: Some(1030.0),
        ..spec(2, 2, true, false, false)
    })
    .unwrap();
    let z = wider
        .summary
        .sizing
        .iter()
        .find(|z| z.kind == LineKind::Shared)
        .unwrap();
    assert!(z.sag.unwrap() > 125.0);
    // The sag, checked by the profile: the lowest of 2001 points along the line.
    let p = LineProperties {
        L: z.length,
        EA: 384.243e6,
        W: 9.81 * (77.7066 - 1025.0 * std::f64::consts::PI * 0.09 * 0.09 / 4.0),
        CB: 0.001,
        anchor_on_seabed: false,
    };
    let s = element::solve(z.span, 0.0, &p, None, &ElementOptions::default()).unwrap();
    let lowest = (0..=2000)
        .map(|k| {
            msqs::catenary::profile_point(s.H, s.V, s.regime, &p, z.span, p.L * k as f64 / 2000.0).z
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        (-lowest - z.sag.unwrap()).abs() < 1e-3,
        "{lowest} {:?}",
        z.sag
    );
    // Without shared lines: twice the anchor radius, rounded up to 10 m.
    assert_eq!(
        generate(&spec(2, 2, false, false, false)).summary.spacing,
        1710.0
    );
    assert_eq!(
        generate(&spec(2, 2, false, true, false)).summary.spacing,
        1710.0
    );
}

/// Each body's load (Fx, Fy, Fz, Mx, My, Mz) about its displaced reference point [N, N m],
/// with the bodies at `poses`.
fn body_loads(sys: &System, s: &Solution, poses: &[Pose]) -> Vec<[f64; 6]> {
    msqs::body::body_loads(s, sys, &msqs::body::references(sys, poses))
}

/// Solves the farm with bodies moved (body index, pose); the rest at zero pose.
fn solve_moved(f: &Farm, moves: &[(usize, Pose)]) -> (System, Solution, Vec<Pose>) {
    let sys = system(&f.deck);
    let mut poses = vec![Pose::default(); sys.bodies.len()];
    for &(b, p) in moves {
        poses[b] = p;
    }
    let mut eq = Equilibrium::new(sys.clone());
    place_bodies(&mut eq, &poses).unwrap();
    let s = eq
        .solve()
        .unwrap_or_else(|e| panic!("{}: {e:?}", f.summary.platform));
    (sys, s, poses)
}

#[test]
#[allow(non_snake_case)] // H: the paper's horizontal tension
fn every_body_balances_at_rest_in_the_3x3_farms() {
    for (shared, anchors, buoys) in [
        (true, false, false),
        (true, false, true),
        (false, true, false),
        (true, true, false),
        (true, true, true),
    ] {
        let f = generate(&spec(3, 3, shared, anchors, buoys));
        let (sys, s, poses) = solve_moved(&f, &[]);
        let what = format!("shared {shared} anchors {anchors} buoys {buoys}");
        assert!(s.residual < 1e-9, "{what}: residual {}", s.residual);
        let H = f.summary.sizing[0].H;
        let r = 5.2;
        for (b, load) in body_loads(&sys, &s, &poses).iter().enumerate() {
            assert!(
                load[0].hypot(load[1]) <= 1e-8 * H,
                "{what}: body {} horizontal load {:?}",
                b + 1,
                load
            );
            assert!(
                load[5].abs() <= 1e-8 * H * r,
                "{what}: body {} yaw {:?}",
                b + 1,
                load
            );
            assert!(load[2] < 0.0, "{what}: the lines pull every platform down");
        }
        // The buoys float where the deck guessed them.
        for (i, n) in sys.nodes.iter().enumerate() {
            if n.kind == NodeKind::Connect {
                for a in 0..3 {
                    assert!(
                        (s.positions[i][a] - n.position[a]).abs() < 1e-4,
                        "{what}: buoy {} moved from {:?} to {:?}",
                        n.id,
                        n.position,
                        s.positions[i]
                    );
                }
            }
        }
        // The estimate of the summary agrees.
        let b = f.summary.balance.unwrap();
        assert!(
            b.max_horizontal <= 1e-8 * H && b.max_yaw <= 1e-8 * H * r,
            "{b:?}"
        );
    }
}

#[test]
fn without_sharing_every_body_carries_the_lone_platforms_load() {
    let lone = system(farm::OC3_FOUR_LINE_SPAR.replace("depth", "-320").as_str());
    let s = Equilibrium::new(lone.clone()).solve().unwrap();
    let want = msqs::body::body_loads(&s, &lone, &[[0.0; 3]])[0];
    let f = generate(&spec(2, 3, false, false, false));
    let (sys, s, poses) = solve_moved(&f, &[]);
    for load in body_loads(&sys, &s, &poses) {
        for k in 0..6 {
            assert!(
                (load[k] - want[k]).abs() <= 1e-6 * want[2].abs(),
                "{load:?} {want:?}"
            );
        }
    }
}

/// Mirror x -> -x (or y -> -y) about the array centre: body (r, c) <-> (r, C - 1 - c) (or
/// (R - 1 - r, c)); a force maps to (-Fx, Fy, Fz) and a moment, a pseudovector, to
/// (Mx, -My, -Mz) (for y: (Fx, -Fy, Fz), (-Mx, My, -Mz)); a pose (x, y, z, roll, pitch, yaw)
/// to (-x, y, z, roll, -pitch, -yaw) (for y: (x, -y, z, -roll, pitch, -yaw)).
#[test]
fn mirroring_the_layout_mirrors_the_body_loads() {
    for (shared, anchors, buoys) in [
        (true, false, false),
        (true, false, true),
        (false, true, false),
        (true, true, false),
        (true, true, true),
    ] {
        let (rows, cols) = (3, 3);
        let f = generate(&spec(rows, cols, shared, anchors, buoys));
        // Body (0, 0) moved by (8, 3, -0.5) m, roll 0.5, pitch 1, yaw 2 deg; then its image.
        let pose = Pose {
            translation: [8.0, 3.0, -0.5],
            rotation: [0.5f64.to_radians(), 1f64.to_radians(), 2f64.to_radians()],
        };
        let (sys, a, pa) = solve_moved(&f, &[(0, pose)]);
        let la = body_loads(&sys, &a, &pa);
        let scale = la.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for axis in [0, 1] {
            let what = format!("shared {shared} anchors {anchors} buoys {buoys}, mirror {axis}");
            let (t, r) = (pose.translation, pose.rotation);
            let (image, body, sign) = if axis == 0 {
                (
                    Pose {
                        translation: [-t[0], t[1], t[2]],
                        rotation: [r[0], -r[1], -r[2]],
                    },
                    cols - 1,
                    [-1.0, 1.0, 1.0, 1.0, -1.0, -1.0],
                )
            } else {
                (
                    Pose {
                        translation: [t[0], -t[1], t[2]],
                        rotation: [-r[0], r[1], -r[2]],
                    },
                    (rows - 1) * cols,
                    [1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
                )
            };
            let (_, b, pb) = solve_moved(&f, &[(body, image)]);
            let lb = body_loads(&sys, &b, &pb);
            for r in 0..rows {
                for c in 0..cols {
                    let i = r * cols + c;
                    let j = if axis == 0 {
                        r * cols + cols - 1 - c
                    } else {
                        (rows - 1 - r) * cols + c
                    };
                    for k in 0..6 {
                        assert!(
                            (la[i][k] - sign[k] * lb[j][k]).abs() <= 1e-7 * scale,
                            "{what}: body {} component {k}: {} vs mirrored {}",
                            i + 1,
                            la[i][k],
                            sign[k] * lb[j][k]
                        );
                    }
                }
            }
        }
        // The move is felt by a neighbour only through a shared line.
        let (_, rest, p0) = solve_moved(&f, &[]);
        let l0 = body_loads(&sys, &rest, &p0);
        let felt = (la[1][0] - l0[1][0]).abs();
        if shared {
            assert!(felt > 1e3, "{shared} {anchors}: {felt}");
        } else {
            assert!(felt < 1e-6 * scale, "{shared} {anchors}: {felt}");
        }
    }
}

/// Bodies couple where a shared line (with or without a buoy) joins them, not through a
/// shared anchor (fixed): the coupled stiffness's block structure is the grid's.
#[test]
fn bodies_couple_through_shared_lines_only() {
    for (shared, anchors, buoys) in [
        (true, false, false),
        (true, false, true),
        (false, true, false),
        (true, true, false),
        (false, false, false),
    ] {
        let (rows, cols) = (3, 4);
        let f = generate(&spec(rows, cols, shared, anchors, buoys));
        let sys = system(&f.deck);
        let coupled = msqs::body::coupling(&sys);
        for r in 0..rows {
            for c in 0..cols {
                let i = r * cols + c;
                let mut want = vec![i];
                if shared {
                    if c > 0 {
                        want.push(i - 1);
                    }
                    if c + 1 < cols {
                        want.push(i + 1);
                    }
                    if !anchors {
                        if r > 0 {
                            want.push(i - cols);
                        }
                        if r + 1 < rows {
                            want.push(i + cols);
                        }
                    }
                }
                want.sort();
                assert_eq!(
                    coupled[i],
                    want,
                    "shared {shared} anchors {anchors}: body {}",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn a_platform_deck_is_copied_per_body() {
    // Fig. 8 of the paper: Connect nodes, two line types, paper format.
    let text = std::fs::read_to_string(format!(
        "{}/tests/data/decks/fig8.map",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let one = System::from_deck(
        &deck::parse(&text).unwrap().deck,
        &EnvironmentSettings::default(),
        &mut Vec::new(),
    )
    .unwrap();
    let f = generate(&FarmSpec {
        platform: Platform::Deck {
            name: "fig8.map".into(),
            text: text.clone(),
        },
        ..spec(2, 2, false, false, false)
    });
    let d = parse(&f.deck);
    assert_eq!(d.nodes.len(), 4 * one.nodes.len());
    assert_eq!(d.lines.len(), 4 * one.elements.len());
    assert!(f.summary.balance.is_none());
    let s1 = Equilibrium::new(one.clone()).solve().unwrap();
    let want = msqs::body::body_loads(&s1, &one, &[[0.0; 3]])[0];
    let (sys, s, poses) = solve_moved(&f, &[]);
    for load in body_loads(&sys, &s, &poses) {
        for k in 0..6 {
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                (load[k] - want[k]).abs() <= 1e-6 * scale,
                "{load:?} {want:?}"
            );
        }
    }
    // Shared lines need a line towards each neighbour: Fig. 8 has none towards +x.
    let e = farm::generate(&FarmSpec {
        platform: Platform::Deck {
            name: "fig8.map".into(),
            text,
        },
        ..spec(1, 2, true, false, false)
    })
    .unwrap_err();
    assert!(matches!(e, FarmError::Platform(_)), "{e:?}");
    assert!(e.to_string().contains("no line"), "{e}");
}

#[test]
#[allow(non_snake_case)] // H: the paper's horizontal tension
fn a_three_line_platform_shares_along_y_only_within_30_degrees() {
    // OC3's three lines (0, 120, 240 deg): +y and -y are 30 deg from 120 and 240, -x is 60
    // from both.
    let text = std::fs::read_to_string(format!(
        "{}/tests/data/decks/OC3Hywind_MAP.dat",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let deck = |rows, cols| FarmSpec {
        platform: Platform::Deck {
            name: "OC3Hywind_MAP.dat".into(),
            text: text.clone(),
        },
        depth: Some(320.0),
        ..spec(rows, cols, false, true, false)
    };
    let f = generate(&deck(2, 1));
    assert_eq!(f.summary.shared_anchors, 1);
    // The new lines pull along y, the lines they replace at 30 deg from it: the balance
    // estimate shows the difference.
    let b = f.summary.balance.unwrap();
    let H = f.summary.sizing[0].H;
    assert!(
        b.platform_horizontal < 1e-6 * H && b.max_horizontal > 0.1 * H,
        "{b:?}"
    );
    let e = farm::generate(&deck(1, 2)).unwrap_err().to_string();
    assert!(e.contains("-x neighbour") && e.contains("60.0 deg"), "{e}");
    // Without the depth, the deck's `depth` anchors have none.
    let e = farm::generate(&FarmSpec {
        depth: None,
        ..deck(2, 1)
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("depth"), "{e}");
}

#[test]
fn bad_input_is_refused_with_the_numbers() {
    // Every message names the farm's items in words, never a command-line option.
    let err = |s: FarmSpec| {
        let e = farm::generate(&s).unwrap_err();
        assert!(!e.to_string().contains("--"), "{e}");
        e
    };
    let text = |s: FarmSpec| err(s).to_string();
    assert!(text(spec(0, 3, false, false, false)).contains("at least 1 row"));
    assert_eq!(
        err(spec(3, 0, false, false, false)),
        FarmError::EmptyGrid { rows: 3, cols: 0 }
    );
    for bad in [-5.0, 0.0, f64::NAN, f64::INFINITY] {
        let e = err(FarmSpec {
            spacing: Some(bad),
            ..spec(2, 2, true, false, false)
        });
        assert!(
            matches!(e, FarmError::NotPositive { item: Item::Spacing, value } if value.to_bits() == bad.to_bits()),
            "{e:?}"
        );
        assert!(e.to_string().contains("spacing must be a positive"), "{e}");
    }
    let e = err(FarmSpec {
        depth: Some(-1.0),
        ..spec(2, 2, true, false, false)
    });
    assert_eq!(
        e,
        FarmError::NotPositive {
            item: Item::Depth,
            value: -1.0
        }
    );
    assert_eq!(e.item(), Some(Item::Depth));
    // A shared line that would sag onto the seabed: the largest spacing that works is named.
    let e = err(FarmSpec {
        spacing: Some(1500.0),
        ..spec(2, 2, true, false, false)
    });
    assert_eq!(e.item(), Some(Item::Spacing));
    let e = e.to_string();
    assert!(
        e.contains("sags")
            && e.contains("largest spacing that keeps it clear is 1366.8 m")
            && e.ends_with("(or add midspan buoys)"),
        "{e}"
    );
    // With buoys the same spacing works.
    let f = generate(&FarmSpec {
        spacing: Some(1500.0),
        ..spec(2, 2, true, false, true)
    });
    assert!(f
        .summary
        .sizing
        .iter()
        .all(|z| z.clearance.is_none_or(|c| c > 25.0)));
    // Own lines that would cross, platforms that would overlap.
    let e = text(FarmSpec {
        spacing: Some(1000.0),
        ..spec(2, 2, false, false, false)
    });
    assert!(e.contains("anchor lines would cross"), "{e}");
    let e = text(FarmSpec {
        spacing: Some(10.0),
        ..spec(2, 2, true, false, false)
    });
    assert!(e.contains("at least 11.4 m"), "{e}");
    let e = text(FarmSpec {
        spacing: Some(10.0),
        ..spec(2, 2, false, true, false)
    });
    assert!(e.contains("inside the fairleads"), "{e}");
    assert_eq!(
        err(spec(2, 2, false, false, true)),
        FarmError::BuoysWithoutSharedLines(NoSharedLines::NotAsked)
    );
    let e = err(spec(2, 1, true, true, true));
    assert_eq!(
        e,
        FarmError::BuoysWithoutSharedLines(NoSharedLines::AnchorsAlongY)
    );
    assert!(e.to_string().contains("no shared lines"), "{e}");
    assert_eq!(
        err(spec(1, 1, true, false, true)),
        FarmError::BuoysWithoutSharedLines(NoSharedLines::SinglePlatform)
    );
    assert!(text(spec(101, 100, false, false, false)).contains("at most 10000"));
    // A platform deck without fairleads.
    let e = text(FarmSpec {
        platform: Platform::Deck {
            name: "fig5.map".into(),
            text: std::fs::read_to_string(format!(
                "{}/tests/data/decks/fig5.map",
                env!("CARGO_MANIFEST_DIR")
            ))
            .unwrap(),
        },
        ..spec(2, 2, false, false, false)
    });
    assert!(e.contains("Vessel node"), "{e}");
}

#[test]
fn the_cli_names_its_options_in_farm_errors() {
    let path = std::env::temp_dir().join(format!("msqs-farm-errors-{}.dat", std::process::id()));
    let p = path.to_str().unwrap();
    for (args, want) in [
        (
            &["--rows", "0", "--cols", "2"][..],
            "a farm needs at least 1 row and 1 column, got --rows 0 --cols 2",
        ),
        (
            &["--rows", "2", "--cols", "2", "--spacing", "-5"],
            "--spacing must be a positive number of metres, got -5",
        ),
        (
            &["--rows", "2", "--cols", "2", "--depth", "-1"],
            "--depth must be a positive number of metres, got -1",
        ),
        (
            &["--rows", "2", "--cols", "2", "--buoys"],
            "--buoys puts a buoy on every shared line: it needs --shared",
        ),
        (
            &["--rows", "1", "--cols", "1", "--shared", "--buoys"],
            "--buoys: a single platform has no shared lines",
        ),
        (
            &[
                "--rows",
                "2",
                "--cols",
                "1",
                "--shared",
                "--shared-anchors",
                "--buoys",
            ],
            "(with --shared-anchors too, shared lines run along x only",
        ),
        (
            &["--rows", "2", "--cols", "2", "--spacing", "1000"],
            "--spacing 1000 m: neighbours that keep their own lines need at least twice the \
             anchor radius, 1708 m, or their anchor lines would cross (share them with --shared \
             or --shared-anchors, or widen the spacing)",
        ),
        (
            &[
                "--rows",
                "2",
                "--cols",
                "2",
                "--shared",
                "--spacing",
                "1500",
            ],
            "the largest spacing that keeps it clear is 1366.8 m (or add midspan buoys with \
             --buoys)",
        ),
        (
            &["--rows", "2", "--cols", "2", "--shared", "--depth", "100"],
            "from the fairleads (pass --spacing to try one)",
        ),
    ] {
        let mut all = vec!["farm"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["-o", p]);
        let (code, _, err) = msqs(&all);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: missing '{want}' in\n{err}");
    }
}

#[test]
fn the_cli_writes_the_deck_and_says_what_it_made() {
    let dir = std::env::temp_dir().join(format!("msqs-farm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("farm.dat");
    let p = path.to_str().unwrap();
    let (code, out, err) = msqs(&[
        "farm", "--rows", "3", "--cols", "3", "--shared", "--buoys", "-o", p,
    ]);
    assert_eq!(code, 0, "{err}");
    for want in [
        "bodies         9",
        "anchor lines   12",
        "shared lines   12",
        "buoys          12",
        "nodes          60 (36 Vessel, 12 Fix, 12 Connect)",
        "elements       36",
        "spacing        1020 m",
        "buoy x: B",
        "wrote",
    ] {
        assert!(out.contains(want), "missing '{want}' in\n{out}");
    }
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(&format!(
        "msqs farm --rows 3 --cols 3 --shared --buoys -o {p}"
    )));
    assert_eq!(
        text,
        generate(&FarmSpec {
            command: Some(format!(
                "msqs farm --rows 3 --cols 3 --shared --buoys -o {p}"
            )),
            ..spec(3, 3, true, false, true)
        })
        .deck
    );
    // msqs solve reads it: nine bodies, each balanced horizontally at rest.
    let (code, out, err) = msqs(&["solve", p, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let bodies = v["bodies"].as_array().unwrap();
    assert_eq!(bodies.len(), 9);
    for b in bodies {
        let load: Vec<f64> = b["load"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(load[0].hypot(load[1]) < 1e-3 && load[5].abs() < 1e-2, "{b}");
    }
    // Overwriting is fine; JSON on request.
    let (code, out, err) = msqs(&["farm", "--rows", "1", "--cols", "2", "--json", "-o", p]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["bodies"].as_array().unwrap().len(), 2);
    assert_eq!(v["output"], p);
    // Bad input: exit 2 and a message.
    for args in [
        vec!["farm", "--rows", "0", "--cols", "3", "-o", p],
        vec![
            "farm",
            "--rows",
            "2",
            "--cols",
            "2",
            "--spacing",
            "-5",
            "-o",
            p,
        ],
        vec![
            "farm",
            "--rows",
            "2",
            "--cols",
            "2",
            "--shared",
            "--spacing",
            "3000",
            "-o",
            p,
        ],
        vec![
            "farm",
            "--rows",
            "2",
            "--cols",
            "2",
            "--platform",
            "/nonexistent",
            "-o",
            p,
        ],
    ] {
        let (code, _, err) = msqs(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(err.starts_with("msqs: "), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_platform_deck_with_one_body_is_placed_by_its_reference_point() {
    // One line, written about a body whose reference point is at (100, 50, -10).
    let text = "\
---------------------- LINE DICTIONARY ---------------------------------------
LineType  Diam  MassDenInAir  EA  CB
(-)  (m)  (kg/m)  (N)  (-)
chain  0.09  77.7066  384.243E6  0.001
---------------------- NODE PROPERTIES ---------------------------------------
ID  Attachment  X  Y  Z  M  B  FX  FY  FZ
(-)  (-)  (m)  (m)  (m)  (kg)  (m^3)  (N)  (N)  (N)
1  Fix  953.87  50  -320  0  0  #  #  #
2  Vessel  105.2  50  -70  0  0  #  #  #
---------------------- LINE PROPERTIES ---------------------------------------
ID  LineType  UnstrLen  NodeAnch  NodeFair  Flags
(-)  (-)  (m)  (-)  (-)  (-)
1  chain  902.2  1  2
---------------------- BODIES ---------------------------------------
Body  X  Y  Z  Nodes
(-)  (m)  (m)  (m)  (-)
spar  100  50  -10  2
";
    let f = generate(&FarmSpec {
        platform: Platform::Deck {
            name: "one_line.map".into(),
            text: text.into(),
        },
        ..spec(1, 1, false, false, false)
    });
    let d = parse(&f.deck);
    assert_eq!(d.bodies.len(), 1);
    assert_eq!(d.bodies[0].reference, [0.0, 0.0, -10.0]);
    let fair = &d.nodes[d.bodies[0].nodes[0]];
    assert_eq!(
        (fair.x, fair.y),
        (deck::Value::Fixed(5.2), deck::Value::Fixed(0.0))
    );
    assert!(f
        .summary
        .notes
        .iter()
        .any(|n| n.contains("moved by (-100, -50) m")));
    // Several bodies are not one platform.
    let three = std::fs::read_to_string(format!(
        "{}/tests/data/decks/three_bodies.map",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let e = farm::generate(&FarmSpec {
        platform: Platform::Deck {
            name: "three_bodies.map".into(),
            text: three,
        },
        ..spec(2, 2, false, false, false)
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("expected one platform, found 3 bodies"), "{e}");
}
