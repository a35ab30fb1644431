//! The five shared decks (verbatim copies in tests/data/decks) and what they must give.

use crate::deck::{parse, DeckFormat, Height, Material, NodeKind, Parsed, Value};

pub(super) const FIG4: &str = include_str!("../../../tests/data/decks/fig4.map");
pub(super) const FIG5: &str = include_str!("../../../tests/data/decks/fig5.map");
pub(super) const FIG8: &str = include_str!("../../../tests/data/decks/fig8.map");
pub(super) const OC3: &str = include_str!("../../../tests/data/decks/OC3Hywind_MAP.dat");
pub(super) const OC4: &str = include_str!("../../../tests/data/decks/OC4Semi_MAP.dat");
/// Every shared deck, with a name for messages.
pub(super) const ALL: [(&str, &str); 5] = [
    ("fig4", FIG4),
    ("fig5", FIG5),
    ("fig8", FIG8),
    ("OC3", OC3),
    ("OC4", OC4),
];

/// One tolerance for the derived quantities (relative).
const REL_TOL: f64 = 1e-12;

fn ok(text: &str) -> Parsed {
    match parse(text) {
        Ok(p) => p,
        Err(e) => panic!("shared deck must parse: {e}"),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= REL_TOL * b.abs().max(1.0)
}

const fn it(guess: f64) -> Value {
    Value::Iterated { guess: Some(guess) }
}
const FREE: Value = Value::Iterated { guess: None };

#[test]
fn counts_and_formats() {
    // (deck, format, line types, nodes, lines)
    let table = [
        (FIG4, DeckFormat::Paper, 2, 4, 3),
        (FIG5, DeckFormat::Paper, 1, 10, 9),
        (FIG8, DeckFormat::Paper, 2, 10, 9),
        (OC3, DeckFormat::MapPlusPlus, 1, 2, 1),
        (OC4, DeckFormat::MapPlusPlus, 1, 2, 1),
    ];
    for (text, format, types, nodes, lines) in table {
        let d = ok(text).deck;
        assert_eq!(d.format, format);
        assert_eq!(
            (d.line_types.len(), d.nodes.len(), d.lines.len()),
            (types, nodes, lines)
        );
        for (i, n) in d.nodes.iter().enumerate() {
            assert_eq!(n.id, i + 1);
        }
        for (i, l) in d.lines.iter().enumerate() {
            assert_eq!(l.id, i + 1);
        }
    }
}

#[test]
fn fig4_bridle() {
    let p = ok(FIG4);
    let d = &p.deck;
    assert_eq!(d.line_types[1].name, "nylon");
    assert_eq!(
        d.line_types[1].material,
        Material::Paper {
            density_in_air: 1400.0,
            youngs_modulus: 14e9
        }
    );
    let n1 = &d.nodes[0];
    assert_eq!(n1.kind, NodeKind::Fix);
    assert_eq!(
        (n1.x, n1.y, n1.z),
        (
            Value::Fixed(400.0),
            Value::Fixed(0.0),
            Height::Value(Value::Fixed(-350.0))
        )
    );
    assert_eq!((n1.fx, n1.fy, n1.fz), (FREE, FREE, FREE));
    let n2 = &d.nodes[1];
    assert_eq!(n2.kind, NodeKind::Connect);
    assert_eq!(
        (n2.x, n2.y, n2.z),
        (it(90.0), it(0.0), Height::Value(it(-80.0)))
    );
    assert_eq!(n2.fz, Value::Fixed(0.0));
    assert_eq!(d.nodes[2].kind, NodeKind::Vessel);
    assert_eq!(d.nodes[2].fz, Value::Fixed(500_000.0));
    assert_eq!(d.nodes[2].line, 11);

    assert_eq!(d.lines[0].unstretched_length, Value::Fixed(450.0));
    assert_eq!(d.lines[1].unstretched_length, it(90.0));
    assert_eq!(
        (d.lines[1].line_type, d.lines[1].anchor, d.lines[1].fairlead),
        (1, 1, 2)
    );
    assert_eq!(d.lines[2].flags, vec!["plot".to_string()]);
    assert!(d.lines[2].has_flag("PLOT"));
    assert_eq!(d.lines[2].line, 18);
}

#[test]
fn fig4_petsc_options() {
    let p = ok(FIG4);
    let o = &p.deck.options;
    assert_eq!(o.outer_max_iterations, Some(500));
    assert_eq!(o.outer_tolerance, Some(1e-6));
    assert_eq!(o.outer_relative_tolerance, Some(1e-6));
    assert_eq!(o.outer_step_tolerance, Some(1e-6));
    assert!(o.repeat_angles_deg.is_empty());
    assert_eq!(o.raw.len(), 7);
    assert_eq!(o.raw[0].name, "-snes_type");
    assert_eq!(o.raw[0].arguments, vec!["tr".to_string()]);
    assert_eq!(o.raw[0].line, 21);
    // -snes_type, -pc_type, -ksp_type: PETSc-only, one warning each, at their lines.
    let petsc: Vec<(usize, usize)> = p
        .warnings
        .iter()
        .filter(|w| w.message.contains("PETSc-specific"))
        .map(|w| (w.line, w.column))
        .collect();
    assert_eq!(petsc, vec![(21, 1), (23, 1), (24, 1)]);
    assert_eq!(p.warnings.len(), 3, "{:?}", p.warnings);
    assert!(p.warnings[1].message.contains("-pc_type"));
    assert_eq!(
        p.warnings[2].to_string(),
        "deck line 24, column 1: warning: option '-ksp_type' has no effect in msqs \
         (PETSc-specific)"
    );
}

#[test]
fn fig5_steel_weight_and_stiffness() {
    let d = ok(FIG5).deck;
    let steel = &d.line_types[0];
    // reference/paper.md erratum 1: W = 9.81·π·0.25²/4·(7000 − 1025) = 2877.245 N/m,
    // EA = 200e9·π·0.25²/4 = 9.8175e9 N.
    let area = std::f64::consts::PI * 0.25 * 0.25 / 4.0;
    let w = steel.weight_per_length(1025.0, 9.81);
    assert!(close(w, 9.81 * area * (7000.0 - 1025.0)), "{w}");
    assert!((w - 2877.2448).abs() < 1e-4, "{w}");
    assert!(close(steel.axial_stiffness(), 200e9 * area));
    assert!((steel.axial_stiffness() - 9.8175e9).abs() < 1e5);
    assert_eq!(steel.seabed_friction, 1.0);
    assert_eq!(d.nodes[9].kind, NodeKind::Fix);
    assert_eq!(d.lines[8].unstretched_length, Value::Fixed(55.60));
    assert_eq!(
        d.lines[8].flags,
        vec!["x_force".to_string(), "z_force".to_string()]
    );
    assert_eq!(d.options.outer_max_iterations, Some(500));
}

#[test]
fn fig8_buoy_node() {
    let p = ok(FIG8);
    let d = &p.deck;
    let n9 = &d.nodes[8];
    assert_eq!(n9.kind, NodeKind::Connect);
    assert_eq!(n9.displaced_volume, 100.0);
    assert_eq!(n9.mass, 0.0);
    assert_eq!((n9.x, n9.y), (it(-90.0), it(-55.0)));
    // Nodes 2 and 6 are Connect nodes with '#' forces (see the module report).
    assert_eq!(d.nodes[1].fx, FREE);
    assert_eq!(d.line_types[1].diameter, 0.35);
    // Element 8 runs from node 9 to node 6.
    assert_eq!((d.lines[7].anchor, d.lines[7].fairlead), (8, 5));
    assert_eq!(p.warnings.len(), 3);
    assert_eq!(d.options.outer_max_iterations, None);
}

#[test]
fn oc3_map_plus_plus() {
    let p = ok(OC3);
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    let d = &p.deck;
    let t = &d.line_types[0];
    assert_eq!(t.name, "Material");
    assert_eq!(
        t.material,
        Material::MapPlusPlus {
            mass_per_length_in_air: 77.7066,
            axial_stiffness: 384.243e6
        }
    );
    assert_eq!(t.axial_stiffness(), 384.243e6);
    assert_eq!(t.seabed_friction, 0.001);
    assert_eq!(
        (
            t.internal_damping,
            t.added_mass_coefficient,
            t.normal_drag,
            t.tangential_drag
        ),
        (Some(1.0e8), Some(0.6), Some(-1.0), Some(0.05))
    );
    let w = t.weight_per_length(1025.0, 9.80665);
    assert!(close(w, 698.0945369153751), "{w}");

    let n1 = &d.nodes[0];
    assert_eq!(n1.kind, NodeKind::Fix);
    assert_eq!(n1.z, Height::Depth);
    assert_eq!(n1.x, Value::Fixed(853.87));
    assert_eq!(d.nodes[1].kind, NodeKind::Vessel);
    assert_eq!(d.nodes[1].z, Height::Value(Value::Fixed(-70.0)));
    assert_eq!(
        d.lines[0].flags,
        vec!["tension_fair".to_string(), "tension_anch".to_string()]
    );
    assert_eq!(d.lines[0].unstretched_length, Value::Fixed(902.2));
    assert_eq!(d.options.repeat_angles_deg, vec![240.0, 120.0]);
    assert_eq!(d.options.raw.len(), 1);
}

#[test]
fn oc3_expand_repeats_follows_map_plus_plus() {
    let d = ok(OC3).deck;
    let e = d.expand_repeats();
    assert_eq!((e.nodes.len(), e.lines.len()), (6, 3));
    assert!(e.options.repeat_angles_deg.is_empty());
    assert_eq!(e.expand_repeats(), e);
    let ids: Vec<usize> = e.nodes.iter().map(|n| n.id).collect();
    assert_eq!(ids, vec![1, 2, 3, 4, 5, 6]);
    // MAP++ (mapinit.c): x' = x cos a + y sin a, y' = -x sin a + y cos a.
    let r = 853.87;
    let expect = [
        (3, 240f64, r, NodeKind::Fix),
        (4, 240.0, 5.2, NodeKind::Vessel),
        (5, 120.0, r, NodeKind::Fix),
        (6, 120.0, 5.2, NodeKind::Vessel),
    ];
    for (id, angle, radius, kind) in expect {
        let n = &e.nodes[id - 1];
        let a = angle.to_radians();
        let (Value::Fixed(x), Value::Fixed(y)) = (n.x, n.y) else {
            panic!("node {id}: fixed x, y expected, got {:?}", (n.x, n.y));
        };
        assert!(close(x, radius * a.cos()), "node {id} x {x}");
        assert!(close(y, -radius * a.sin()), "node {id} y {y}");
        assert_eq!(n.kind, kind);
        assert_eq!(n.z, d.nodes[(id - 1) % 2].z);
    }
    // The copy at 240° lands at azimuth +120° (y > 0), as in MAP++.
    assert!(matches!(e.nodes[2].y, Value::Fixed(y) if (y - 739.473).abs() < 1e-3));
    assert!(matches!(e.nodes[2].x, Value::Fixed(x) if (x + 426.935).abs() < 1e-3));
    let ends: Vec<(usize, usize)> = e.lines.iter().map(|l| (l.anchor, l.fairlead)).collect();
    assert_eq!(ends, vec![(0, 1), (2, 3), (4, 5)]);
    for l in &e.lines {
        assert_eq!(l.unstretched_length, Value::Fixed(902.2));
        assert_eq!(l.flags, d.lines[0].flags);
        assert_eq!(l.line, d.lines[0].line);
    }
}

#[test]
fn oc4_semi() {
    let p = ok(OC4);
    let d = &p.deck;
    assert_eq!(d.nodes[0].x, Value::Fixed(418.8));
    assert_eq!(d.nodes[0].y, Value::Fixed(725.383));
    assert_eq!(d.line_types[0].normal_drag, Some(0.0));
    let e = d.expand_repeats();
    assert_eq!((e.nodes.len(), e.lines.len()), (6, 3));
    // Every copy keeps the anchor radius.
    let radius = |v: (Value, Value)| match v {
        (Value::Fixed(x), Value::Fixed(y)) => x.hypot(y),
        _ => f64::NAN,
    };
    let r0 = radius((e.nodes[0].x, e.nodes[0].y));
    for n in e.nodes.iter().step_by(2) {
        assert!(close(radius((n.x, n.y)), r0));
    }
}

#[test]
fn iterated_guesses_and_forces_rotate_too() {
    let text = FIG4
        .replace("-snes_type tr", "repeat 90")
        .replace("#-80 0 0 0 0 0", "#-80 0 0 1000 0 0");
    let p = ok(&text);
    let e = p.deck.expand_repeats();
    assert_eq!((e.nodes.len(), e.lines.len()), (8, 6));
    let n6 = &e.nodes[5]; // copy of node 2 (#90 #0 #-80)
    let (Value::Iterated { guess: Some(x) }, Value::Iterated { guess: Some(y) }) = (n6.x, n6.y)
    else {
        panic!("{:?}", (n6.x, n6.y));
    };
    assert!(x.abs() < 1e-12 && (y + 90.0).abs() < 1e-12, "{x} {y}");
    assert_eq!(n6.z, Height::Value(it(-80.0)));
    let (Value::Fixed(fx), Value::Fixed(fy)) = (n6.fx, n6.fy) else {
        panic!("{:?}", (n6.fx, n6.fy));
    };
    assert!(fx.abs() < 1e-9 && (fy + 1000.0).abs() < 1e-9, "{fx} {fy}");
    assert_eq!(n6.fz, Value::Fixed(0.0));
    // A vessel copy keeps its bare '#' reactions and its prescribed FZ.
    assert_eq!(
        (e.nodes[6].fx, e.nodes[6].fz),
        (FREE, Value::Fixed(500_000.0))
    );
    // Line 5 (copy of line 2) joins node 6 to node 7 and keeps its iterated length.
    assert_eq!((e.lines[4].anchor, e.lines[4].fairlead), (5, 6));
    assert_eq!(e.lines[4].unstretched_length, it(90.0));
}
