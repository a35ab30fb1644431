//! The scene families and the scenes: one line in every regime, 3-line spreads under vessel
//! offsets (with a clump weight or a buoy on each line), and farms under per-body poses.

use crate::deck::NodeKind;
use crate::model::System;
use crate::vessel::Pose;

use super::builder::Builder;
use super::rng::Rng;

/// The scene families; scene `index` belongs to family `index % Family::ALL.len()`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    Slack,
    Suspended,
    Taut,
    NearTaut,
    Vertical,
    NearVertical,
    Buoyant,
    Friction,
    SpreadJump,
    SpreadRamp,
    SpreadClump,
    SpreadBuoy,
    /// Farms of 2 to 9 platforms (`msqs farm`: shared lines, buoys, shared anchors at random),
    /// every body moved on its own.
    Farm,
}

/// Scene `index` below this belongs to the single-system family `index % 12`; farm scene k
/// has index `FARM_INDEX_BASE + k`, apart from that cycle, so that the number of farm scenes
/// in a run never changes another scene's index.
pub const FARM_INDEX_BASE: usize = 1_000_000_000;

/// The families that share the index cycle below [`FARM_INDEX_BASE`].
pub(super) const CYCLE: usize = 12;

impl Family {
    /// Every family, in table order.
    pub const ALL: [Family; 13] = [
        Family::Slack,
        Family::Suspended,
        Family::Taut,
        Family::NearTaut,
        Family::Vertical,
        Family::NearVertical,
        Family::Buoyant,
        Family::Friction,
        Family::SpreadJump,
        Family::SpreadRamp,
        Family::SpreadClump,
        Family::SpreadBuoy,
        Family::Farm,
    ];

    /// Short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Family::Slack => "slack",
            Family::Suspended => "suspended",
            Family::Taut => "taut",
            Family::NearTaut => "near-taut",
            Family::Vertical => "vertical",
            Family::NearVertical => "near-vertical",
            Family::Buoyant => "buoyant",
            Family::Friction => "friction",
            Family::SpreadJump => "spread-jump",
            Family::SpreadRamp => "spread-ramp",
            Family::SpreadClump => "spread-clump",
            Family::SpreadBuoy => "spread-buoy",
            Family::Farm => "farm",
        }
    }
}

/// A line material with its submerged weight [N/m] and axial stiffness [N] ranges.
#[derive(Debug, Clone, Copy)]
struct Material {
    name: &'static str,
    weight: (f64, f64),
    stiffness: (f64, f64),
}

const MATERIALS: [Material; 3] = [
    Material {
        name: "chain",
        weight: (100.0, 1500.0),
        stiffness: (1e8, 1e10),
    },
    Material {
        name: "wire",
        weight: (30.0, 500.0),
        stiffness: (1e8, 2e9),
    },
    Material {
        name: "polyester",
        weight: (5.0, 100.0),
        stiffness: (5e7, 5e8),
    },
];

/// One generated scene: the system, and the vessel translations to solve it at, in order
/// (each solve warm-started from the previous one).
#[derive(Debug, Clone)]
pub struct Scene {
    pub index: usize,
    /// The seed of the run (with `index`, all that is needed to rebuild the scene).
    pub seed: u64,
    pub family: Family,
    /// The scene's parameters in words, numbers in full precision.
    pub description: String,
    pub system: System,
    /// Vessel translations [m], applied to every Vessel node's deck position, one per solve.
    pub offsets: Vec<[f64; 3]>,
    /// For a farm: per solve, every body's pose (then `offsets` only counts the solves).
    pub poses: Vec<Vec<Pose>>,
}

/// The per-scene generator state, derived from (seed, index).
fn scene_rng(seed: u64, index: usize) -> Rng {
    let mut r = Rng::new(seed ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    r.next_u64();
    Rng::new(r.next_u64())
}

/// A material and its weight W [N/m] and stiffness EA [N], drawn log-uniformly.
fn pick_material(r: &mut Rng) -> (&'static str, f64, f64) {
    let m = MATERIALS[r.below(MATERIALS.len())];
    (
        m.name,
        r.log_range(m.weight.0, m.weight.1),
        r.log_range(m.stiffness.0, m.stiffness.1),
    )
}

/// Builds scene `index` of the run with `seed`.
pub fn generate(seed: u64, index: usize) -> Scene {
    if index >= FARM_INDEX_BASE {
        return farm_scene(seed, index);
    }
    let family = Family::ALL[index % CYCLE];
    let mut r = scene_rng(seed, index);
    let depth = r.log_range(50.0, 1000.0);
    let (material, weight, stiffness) = pick_material(&mut r);
    let line = Line {
        material,
        weight,
        stiffness,
    };
    let mut b = Builder::new(depth);
    let mut offsets = vec![[0.0; 3]];
    let description = match family {
        Family::Farm => unreachable!("farm scenes have indices from FARM_INDEX_BASE"),
        Family::SpreadJump | Family::SpreadRamp | Family::SpreadClump | Family::SpreadBuoy => {
            spread(family, &mut r, depth, line, &mut b, &mut offsets)
        }
        _ => single_line(family, &mut r, depth, line, &mut b),
    };
    Scene {
        index,
        seed,
        family,
        description: format!("{} {description}", family.name()),
        system: b.build(),
        offsets,
        poses: Vec::new(),
    }
}

/// A scene's line material: its name, submerged weight [N/m] and axial stiffness [N].
#[derive(Debug, Clone, Copy)]
struct Line {
    material: &'static str,
    weight: f64,
    stiffness: f64,
}

/// One line from a Fix node to a Vessel node, its geometry drawn for `family` (slack,
/// suspended, taut, ... friction) in water `depth` [m] deep; the scene in words.
#[allow(non_snake_case)] // L, W, EA, CB: the paper's symbols
fn single_line(family: Family, r: &mut Rng, depth: f64, line: Line, b: &mut Builder) -> String {
    let (material, mut W, EA) = (line.material, line.weight, line.stiffness);
    let mut CB = 0.0;
    let mut anchor_z = -depth;
    let mut fair_z = -r.range(0.0, 0.1) * depth;
    let (l, L);
    match family {
        Family::Slack | Family::Friction => {
            if family == Family::Friction {
                CB = r.range(1e-3, 2.0);
            }
            let h = fair_z - anchor_z;
            L = h * r.range(1.2, 4.0);
            l = (L * L - h * h).sqrt() * r.range(0.2, 1.0);
        }
        Family::Suspended => {
            anchor_z = -depth + r.range(0.1, 0.6) * depth;
            let h = fair_z - anchor_z;
            l = h * r.range(0.2, 4.0);
            L = l.hypot(h) * r.range(1.001, 1.5);
        }
        Family::Taut => {
            let h = fair_z - anchor_z;
            l = h * r.range(0.2, 4.0);
            L = l.hypot(h) * r.range(0.95, 0.999);
        }
        Family::NearTaut => {
            let h = fair_z - anchor_z;
            l = h * r.range(0.2, 4.0);
            L = l.hypot(h) * (1.0 + r.range(-1e-3, 1e-3));
        }
        Family::Vertical | Family::NearVertical => {
            if r.chance(0.5) {
                anchor_z = -depth + r.range(0.05, 0.6) * depth;
            }
            let h = fair_z - anchor_z;
            L = h * r.range(0.5, 2.0);
            l = if family == Family::Vertical || r.chance(0.1) {
                0.0
            } else {
                r.log_range(1e-12, 1e-3)
            };
        }
        _ => {
            // Buoyant: W < 0; the fairlead above or below the anchor.
            W = -W.min(500.0);
            if r.chance(0.5) {
                anchor_z = -depth + r.range(0.0, 0.8) * depth;
                std::mem::swap(&mut anchor_z, &mut fair_z);
            }
            let h = fair_z - anchor_z;
            l = h.abs() * r.range(0.1, 3.0);
            L = l.hypot(h) * r.range(0.9, 1.5);
        }
    }
    let a = b.node(NodeKind::Fix, [0.0, 0.0, anchor_z], 0.0, 0.0);
    let f = b.node(NodeKind::Vessel, [l, 0.0, fair_z], 0.0, 0.0);
    b.element(a, f, L, EA, W, CB, material);
    format!(
        "depth={depth} {material} W={W} EA={EA} CB={CB} L={L} anchor_z={anchor_z} \
         fairlead=({l}, 0, {fair_z})"
    )
}

/// Three lines at 120 degrees from Fix nodes on the seabed to a vessel, with a clump or a
/// buoy on each line for those families, and the vessel's offsets (one jump or a ramp)
/// appended to `offsets` [m]; the scene in words.
#[allow(non_snake_case)] // W, EA: the paper's symbols
fn spread(
    family: Family,
    r: &mut Rng,
    depth: f64,
    line: Line,
    b: &mut Builder,
    offsets: &mut Vec<[f64; 3]>,
) -> String {
    let (material, W, EA) = (line.material, line.weight, line.stiffness);
    let radius = depth * r.range(1.5, 4.0);
    let fair_r = r.range(5.0, 50.0);
    let draft = r.range(0.0, 20.0f64.min(0.1 * depth));
    let chord = (radius - fair_r).hypot(depth - draft);
    // Clumps hang only on lines with little slack; elsewhere up to 50 % slack.
    let slack = if family == Family::SpreadClump {
        1.1
    } else {
        1.5
    };
    let length = chord * r.range(1.02, slack);
    let heading = r.range(0.0, std::f64::consts::TAU);
    let offset = r.range(0.0, 0.3) * depth;
    let target = [offset * heading.cos(), offset * heading.sin(), 0.0];
    let ramp = match family {
        Family::SpreadJump => false,
        Family::SpreadRamp => true,
        _ => r.chance(0.5),
    };
    let steps = if ramp { 10 } else { 1 };
    for k in 1..=steps {
        let t = k as f64 / steps as f64;
        offsets.push(target.map(|x| x * t));
    }
    let (mut mass, mut volume, mut split) = (0.0, 0.0, 0.0);
    match family {
        Family::SpreadClump => {
            mass = r.range(1000.0, 20000.0);
            split = r.range(0.3, 0.7);
        }
        Family::SpreadBuoy => {
            volume = r.range(2.0, 20.0);
            mass = volume * r.range(50.0, 300.0);
            split = r.range(0.3, 0.7);
        }
        _ => {}
    }
    for k in 0..3 {
        let angle = k as f64 * std::f64::consts::TAU / 3.0;
        let (c, s) = (angle.cos(), angle.sin());
        let a = b.node(NodeKind::Fix, [radius * c, radius * s, -depth], 0.0, 0.0);
        let f = b.node(NodeKind::Vessel, [fair_r * c, fair_r * s, -draft], 0.0, 0.0);
        if split > 0.0 {
            // The Connect node's first guess: on the chord, split of the way up.
            let guess = [
                (radius + split * (fair_r - radius)) * c,
                (radius + split * (fair_r - radius)) * s,
                -depth + split * (depth - draft),
            ];
            let m = b.node(NodeKind::Connect, guess, mass, volume);
            b.element(a, m, split * length, EA, W, 0.0, material);
            b.element(m, f, (1.0 - split) * length, EA, W, 0.0, material);
        } else {
            b.element(a, f, length, EA, W, 0.0, material);
        }
    }
    format!(
        "depth={depth} {material} W={W} EA={EA} anchor_radius={radius} \
         fairlead_radius={fair_r} draft={draft} L={length} split={split} M={mass} \
         B={volume} offset=({}, {}) steps={steps}",
        target[0], target[1]
    )
}

/// A farm scene: a random `msqs farm` (1-3 x 1-3 platforms, at least 2; shared lines, buoys and
/// shared anchors at random; spacing drawn around the default), every body moved to its own
/// random pose (up to 15 m, 2 m heave, 3 deg roll and pitch, 8 deg yaw) in one jump or a ramp.
fn farm_scene(seed: u64, index: usize) -> Scene {
    use crate::tools::farm::{generate as farm, FarmSpec};
    let mut r = scene_rng(seed, index);
    let (rows, cols) = loop {
        let (a, b) = (1 + r.below(3), 1 + r.below(3));
        if a * b >= 2 {
            break (a, b);
        }
    };
    let mut spec = FarmSpec::new(rows, cols);
    spec.shared = r.chance(0.7);
    spec.buoys = spec.shared && r.chance(0.5);
    spec.shared_anchors = r.chance(0.3);
    spec.command = Some(format!("msqs stress --seed {seed} --only {index}"));
    if spec.buoys && farm(&spec).is_err() {
        // (With shared anchors too, shared lines run along x only: one column has none.)
        spec.buoys = false;
    }
    let default = farm(&spec).map(|f| f.summary.spacing);
    let scale = r.range(0.9, 1.05);
    spec.spacing = default.as_ref().ok().map(|s| s * scale);
    let built = farm(&spec).or_else(|_| {
        spec.spacing = None;
        farm(&spec)
    });
    let deck_text = built.expect("the default farm generates").deck;
    let parsed = crate::deck::parse(&deck_text).expect("a generated farm parses");
    let system = System::from_deck(&parsed.deck, &Default::default(), &mut Vec::new())
        .expect("a generated farm is a system");
    let steps = if r.chance(0.5) { 5 } else { 1 };
    let targets: Vec<[f64; 6]> = system
        .bodies
        .iter()
        .map(|_| {
            let d = 3f64.to_radians();
            [
                r.range(-15.0, 15.0),
                r.range(-15.0, 15.0),
                r.range(-2.0, 2.0),
                r.range(-d, d),
                r.range(-d, d),
                r.range(-8f64.to_radians(), 8f64.to_radians()),
            ]
        })
        .collect();
    let poses: Vec<Vec<Pose>> = (1..=steps)
        .map(|k| {
            let t = k as f64 / steps as f64;
            targets
                .iter()
                .map(|q| Pose {
                    translation: [q[0] * t, q[1] * t, q[2] * t],
                    rotation: [q[3] * t, q[4] * t, q[5] * t],
                })
                .collect()
        })
        .collect();
    let description = format!(
        "farm rows={rows} cols={cols} shared={} buoys={} shared_anchors={} spacing={:?} \
         steps={steps} poses={targets:?}",
        spec.shared, spec.buoys, spec.shared_anchors, spec.spacing
    );
    Scene {
        index,
        seed,
        family: Family::Farm,
        description,
        system,
        offsets: vec![[0.0; 3]; steps],
        poses,
    }
}
