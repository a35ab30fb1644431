//! The stress generator: seeded random mooring scenes in families (slack, suspended, taut,
//! near-taut, vertical, near-vertical, buoyant, friction, 3-line spreads under vessel offsets,
//! spreads with clump weights or buoys), each solved by [`Equilibrium`] and then checked
//! independently of the solver: every element's spans recomputed from its returned (H, V) by
//! the catenary equations (or the closed forms of the vertical and slack regimes) against the
//! node positions, every node's force balance recomputed from the element end forces, node
//! weights and given forces, no node below the seabed, every number finite. Connect nodes have
//! node-seabed contact: for a node reported resting on the seabed the check asks z = -depth,
//! R >= 0 and its vertical balance with R (frictionless), and checks each line that starts at
//! it with its anchor on the seabed. A scene is rejected only with independent evidence that
//! the model has no equilibrium ([`no_equilibrium`]).
//!
//! A scene is fully determined by (seed, index): [`generate`] rebuilds it.
#![allow(non_snake_case)]

use std::time::Instant;

use crate::catenary::{self, LineProperties, Regime};
use crate::deck::NodeKind;
use crate::equilibrium::{Equilibrium, Solution};
use crate::model::{Axis, Element, Environment, Equation, Node, SolverSettings, System, Unknown};

/// Span residual (relative to the element's unstretched length) above which a scene fails [-].
pub const SPAN_TOLERANCE: f64 = 1e-9;
/// Force residual (relative to the scene's force scale) above which a scene fails [-].
pub const FORCE_TOLERANCE: f64 = 1e-9;
/// How far (relative to the depth) a node may be below the seabed, or a resting node off it,
/// before a scene fails [-].
pub const SEABED_TOLERANCE: f64 = 1e-9;

/// SplitMix64: a tiny, fast, deterministic generator (Steele, Lea and Flood 2014).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// Log-uniform in [a, b), a, b > 0.
    pub fn log_range(&mut self, a: f64, b: f64) -> f64 {
        self.range(a.ln(), b.ln()).exp()
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    /// Uniform index in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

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
/// has index `FARM_INDEX_BASE + k` (so that adding the farms kept every earlier scene's
/// index).
pub const FARM_INDEX_BASE: usize = 1_000_000_000;

/// The families that share the index cycle below [`FARM_INDEX_BASE`].
const CYCLE: usize = 12;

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

/// A line material with its W [N/m] and EA [N] ranges.
#[derive(Debug, Clone, Copy)]
struct Material {
    name: &'static str,
    W: (f64, f64),
    EA: (f64, f64),
}

const MATERIALS: [Material; 3] = [
    Material {
        name: "chain",
        W: (100.0, 1500.0),
        EA: (1e8, 1e10),
    },
    Material {
        name: "wire",
        W: (30.0, 500.0),
        EA: (1e8, 2e9),
    },
    Material {
        name: "polyester",
        W: (5.0, 100.0),
        EA: (5e7, 5e8),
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
    pub poses: Vec<Vec<crate::vessel::Pose>>,
}

/// The per-scene generator state, derived from (seed, index).
fn scene_rng(seed: u64, index: usize) -> Rng {
    let mut r = Rng::new(seed ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    r.next_u64();
    Rng::new(r.next_u64())
}

fn pick_material(r: &mut Rng) -> (&'static str, f64, f64) {
    let m = MATERIALS[r.below(MATERIALS.len())];
    (
        m.name,
        r.log_range(m.W.0, m.W.1),
        r.log_range(m.EA.0, m.EA.1),
    )
}

struct Builder {
    depth: f64,
    nodes: Vec<Node>,
    elements: Vec<Element>,
}

impl Builder {
    fn new(depth: f64) -> Builder {
        Builder {
            depth,
            nodes: Vec::new(),
            elements: Vec::new(),
        }
    }

    fn node(&mut self, kind: NodeKind, position: [f64; 3], mass: f64, volume: f64) -> usize {
        let free = kind == NodeKind::Connect;
        self.nodes.push(Node {
            id: self.nodes.len() + 1,
            kind,
            position,
            iterated: [free; 3],
            mass,
            displaced_volume: volume,
            force: if free { [Some(0.0); 3] } else { [None; 3] },
            seabed_contact: free,
        });
        self.nodes.len() - 1
    }

    #[allow(clippy::too_many_arguments)]
    fn element(
        &mut self,
        anchor: usize,
        fairlead: usize,
        L: f64,
        EA: f64,
        W: f64,
        CB: f64,
        name: &str,
    ) {
        let on_seabed = self.nodes[anchor].kind != NodeKind::Connect
            && self.nodes[anchor].position[2] == -self.depth;
        self.elements.push(Element {
            id: self.elements.len() + 1,
            anchor,
            fairlead,
            properties: LineProperties {
                L,
                EA,
                W,
                CB,
                anchor_on_seabed: on_seabed,
            },
            length_iterated: false,
            omit_contact: false,
            line_type: name.to_string(),
        });
    }

    fn build(self) -> System {
        let mut unknowns = Vec::new();
        let mut equations = Vec::new();
        for (node, n) in self.nodes.iter().enumerate() {
            for axis in Axis::ALL {
                if n.iterated[axis as usize] {
                    unknowns.push(Unknown::Position { node, axis });
                }
                if n.force[axis as usize].is_some() {
                    equations.push(Equation { node, axis });
                }
            }
        }
        let vessels = (0..self.nodes.len())
            .filter(|&i| self.nodes[i].kind == crate::deck::NodeKind::Vessel)
            .collect();
        System {
            environment: Environment {
                depth: self.depth,
                rho: 1025.0,
                g: 9.81,
            },
            bodies: crate::body::default_bodies(vessels),
            nodes: self.nodes,
            elements: self.elements,
            unknowns,
            equations,
            settings: SolverSettings::default(),
        }
    }
}

/// Builds scene `index` of the run with `seed`.
pub fn generate(seed: u64, index: usize) -> Scene {
    if index >= FARM_INDEX_BASE {
        return farm_scene(seed, index);
    }
    let family = Family::ALL[index % CYCLE];
    let mut r = scene_rng(seed, index);
    let depth = r.log_range(50.0, 1000.0);
    let (material, mut W, EA) = pick_material(&mut r);
    let mut b = Builder::new(depth);
    let mut offsets = vec![[0.0; 3]];
    let description;
    match family {
        Family::Slack
        | Family::Suspended
        | Family::Taut
        | Family::NearTaut
        | Family::Vertical
        | Family::NearVertical
        | Family::Buoyant
        | Family::Friction => {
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
            description = format!(
                "depth={depth} {material} W={W} EA={EA} CB={CB} L={L} anchor_z={anchor_z} \
                 fairlead=({l}, 0, {fair_z})"
            );
        }
        Family::Farm => unreachable!("farm scenes have indices from FARM_INDEX_BASE"),
        Family::SpreadJump | Family::SpreadRamp | Family::SpreadClump | Family::SpreadBuoy => {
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
            description = format!(
                "depth={depth} {material} W={W} EA={EA} anchor_radius={radius} \
                 fairlead_radius={fair_r} draft={draft} L={length} split={split} M={mass} \
                 B={volume} offset=({}, {}) steps={steps}",
                target[0], target[1]
            );
        }
    }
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

/// A farm scene: a random `msqs farm` (1-3 x 1-3 platforms, at least 2; shared lines, buoys and
/// shared anchors at random; spacing drawn around the default), every body moved to its own
/// random pose (up to 15 m, 2 m heave, 3 deg roll and pitch, 8 deg yaw) in one jump or a ramp.
fn farm_scene(seed: u64, index: usize) -> Scene {
    use crate::farm::{generate as farm, FarmSpec};
    use crate::vessel::Pose;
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

/// What the independent check found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Check {
    /// Largest span mismatch over the elements, relative to the unstretched length [-].
    pub span_residual: f64,
    /// Largest force mismatch (node balance, anchor forces), relative to the force scale [-].
    pub force_residual: f64,
    /// Everything that is wrong, in words (empty: verified).
    pub problems: Vec<String>,
}

impl Check {
    /// Whether the solution verifies.
    pub fn verified(&self) -> bool {
        self.problems.is_empty()
    }
}

/// `x <= tolerance`, false for NaN.
fn within(x: f64, tolerance: f64) -> bool {
    x <= tolerance
}

/// Checks `solution` against `system` without the solver: spans from (H, V) by the catenary
/// equations against the positions, node force balance, seabed, finiteness.
#[allow(clippy::needless_range_loop)]
pub fn check(system: &System, solution: &Solution) -> Check {
    let mut c = Check::default();
    let env = system.environment;
    let n = system.nodes.len();
    if solution.positions.len() != n
        || solution.elements.len() != system.elements.len()
        || solution.node_forces.len() != n
        || solution.seabed_reactions.len() != n
    {
        c.problems
            .push("solution has the wrong number of nodes or elements".into());
        return c;
    }
    let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
    for (i, node) in system.nodes.iter().enumerate() {
        let p = solution.positions[i];
        if !finite(&p) || !finite(&solution.node_forces[i]) {
            c.problems
                .push(format!("node {}: non-finite position or force", node.id));
            return c;
        }
        if p[2] < -env.depth * (1.0 + SEABED_TOLERANCE) {
            c.problems.push(format!(
                "node {} is below the seabed: z = {} m",
                node.id, p[2]
            ));
        }
        if let Some(R) = solution.seabed_reactions[i] {
            // Resting on the seabed: at it, pushed up by it, never pulled down.
            if !node.seabed_contact {
                c.problems.push(format!(
                    "node {} has a seabed reaction but no seabed contact",
                    node.id
                ));
            }
            if !(R.is_finite() && R >= 0.0) {
                c.problems
                    .push(format!("node {}: seabed reaction R = {R} < 0", node.id));
            }
            if !within((p[2] + env.depth).abs(), SEABED_TOLERANCE * env.depth) {
                c.problems.push(format!(
                    "node {} rests on the seabed but z = {} m, depth {} m",
                    node.id, p[2], env.depth
                ));
            }
        }
        for k in 0..3 {
            if !node.iterated[k] && p[k] != node.position[k] && node.kind != NodeKind::Vessel {
                c.problems
                    .push(format!("node {}: a fixed coordinate moved", node.id));
            }
        }
    }
    let mut line = vec![[0.0f64; 3]; n];
    let mut scale = f64::MIN_POSITIVE;
    let mut anchor_errors = Vec::new();
    for (e, st) in system.elements.iter().zip(&solution.elements) {
        let s = &st.solution;
        if !finite(&[s.H, s.V, s.HA, s.VA, s.LB, st.L, st.l, st.h]) {
            c.problems
                .push(format!("element {}: non-finite result", e.id));
            return c;
        }
        if !e.length_iterated && st.L != e.properties.L {
            c.problems
                .push(format!("element {}: length changed to {}", e.id, st.L));
        }
        let (ra, rf) = (solution.positions[e.anchor], solution.positions[e.fairlead]);
        let (dx, dy, h) = (rf[0] - ra[0], rf[1] - ra[1], rf[2] - ra[2]);
        let l = dx.hypot(dy);
        // Seabed contact: from a fixed anchor on the seabed (the system's flag), or from a
        // Connect anchor node with seabed contact that is at (or on) the seabed in this
        // solution, unless the line omits contact.
        let anchor = &system.nodes[e.anchor];
        let anchor_rests = anchor.seabed_contact && !e.omit_contact && ra[2] <= -env.depth;
        let p = LineProperties {
            L: st.L,
            anchor_on_seabed: e.properties.anchor_on_seabed || anchor_rests,
            ..e.properties
        };
        let (L, W, EA) = (p.L, p.W, p.EA);
        let mut problem = |m: String| c.problems.push(format!("element {}: {m}", e.id));
        if s.H < 0.0 {
            problem(format!("negative H = {}", s.H));
        }
        // Expected spans, anchor forces and seabed length from (H, V) alone.
        let on_seabed_V = |V: f64| V / W; // hanging length of a line whose rest is on the seabed
        let (lc, hc, HA, VA, LB) = match s.regime {
            Regime::FullySuspended
            | Regime::SeabedContact
            | Regime::SeabedFrictionAnchorTensioned
            | Regime::SeabedFrictionAnchorSlack => {
                if s.H <= 0.0 {
                    problem(format!("{:?} with H = {}", s.regime, s.H));
                    (l, h, s.HA, s.VA, s.LB)
                } else {
                    let sp = catenary::spans(s.H, s.V, &p);
                    if p.contact_possible() && s.V < W * L {
                        if s.V < 0.0 {
                            problem(format!("V = {} < 0 on the seabed", s.V));
                        }
                        let LB = L - s.V / W;
                        let HA = if p.CB > 0.0 {
                            (s.H - p.CB * W * LB).max(0.0)
                        } else {
                            s.H
                        };
                        (sp.l, sp.h, HA, 0.0, LB)
                    } else {
                        (sp.l, sp.h, s.H, s.V - W * L, 0.0)
                    }
                }
            }
            Regime::SlackLimit | Regime::VerticalOnSeabed => {
                let Lh = on_seabed_V(s.V);
                if s.H != 0.0 || !p.contact_possible() || !(0.0..=L).contains(&Lh) {
                    problem(format!("{:?} with H = {}, V = {}", s.regime, s.H, s.V));
                }
                // Slack: the fairlead must be within reach of the hanging part's foot.
                if l > (L - Lh) + SPAN_TOLERANCE * L {
                    problem(format!("slack with l = {l} > L - L_h = {}", L - Lh));
                }
                let lc = if s.regime == Regime::VerticalOnSeabed {
                    0.0
                } else {
                    l
                };
                (lc, Lh + W * Lh * Lh / (2.0 * EA), 0.0, 0.0, L - Lh)
            }
            Regime::VerticalTaut | Regime::VerticalFolded => {
                // Tension T(s) = VA + W s along a vertical line: dz/ds = sign(T) + T/EA.
                let VA = s.V - W * L;
                let sum = s.V.abs() + VA.abs();
                let fold = if sum > 0.0 { (s.V + VA) / sum } else { 0.0 };
                if s.H != 0.0 {
                    problem(format!("vertical with H = {}", s.H));
                }
                if p.contact_possible() && VA < -FORCE_TOLERANCE * s.V.abs() {
                    problem(format!(
                        "vertical line pulls its seabed anchor down: VA = {VA}"
                    ));
                }
                (0.0, L * fold + L * (s.V + VA) / (2.0 * EA), 0.0, VA, 0.0)
            }
            Regime::WeightlessSlack => {
                if W != 0.0 || l.hypot(h) > L * (1.0 + SPAN_TOLERANCE) {
                    problem("weightless slack but W != 0 or chord > L".into());
                }
                (l, h, 0.0, 0.0, 0.0)
            }
        };
        let span = [
            (lc - l).abs(),
            (hc - h).abs(),
            (st.l - l).abs(),
            (st.h - h).abs(),
            (s.LB - LB).abs(),
        ]
        .into_iter()
        .fold(0.0f64, f64::max)
            / L;
        if !within(span, SPAN_TOLERANCE) {
            problem(format!(
                "span residual {span:e} of L ({:?}: l = {l}, h = {h} from the positions; \
                 H = {}, V = {} give l = {lc}, h = {hc})",
                s.regime, s.H, s.V
            ));
        }
        c.span_residual = c.span_residual.max(span);
        let element_scale = s.H.hypot(s.V).max(s.HA.hypot(s.VA)).max(W.abs() * L);
        scale = scale.max(element_scale);
        anchor_errors.push((e.id, (s.HA - HA).abs().max((s.VA - VA).abs())));
        // End forces from the geometric direction (not the solver's).
        let (ex, ey) = if l > 0.0 {
            (dx / l, dy / l)
        } else {
            (1.0, 0.0)
        };
        let ff = [-s.H * ex, -s.H * ey, -s.V];
        let fa = [s.HA * ex, s.HA * ey, s.VA];
        for k in 0..3 {
            line[e.fairlead][k] += ff[k];
            line[e.anchor][k] += fa[k];
        }
    }
    let mut balance = Vec::new();
    for (i, node) in system.nodes.iter().enumerate() {
        let weight = -node.mass * env.g + env.rho * env.g * node.displaced_volume;
        scale = scale.max(weight.abs());
        for k in 0..3 {
            let external = match node.force[k] {
                Some(f) => {
                    scale = scale.max(f.abs());
                    if solution.node_forces[i][k] != f {
                        c.problems.push(format!(
                            "node {}: reported F{} = {} but {f} was given",
                            node.id,
                            Axis::ALL[k].name(),
                            solution.node_forces[i][k]
                        ));
                    }
                    f
                }
                None => solution.node_forces[i][k],
            };
            // Frictionless contact: the seabed pushes a resting node up, and only up.
            let w = if k == 2 {
                weight + solution.seabed_reactions[i].unwrap_or(0.0)
            } else {
                0.0
            };
            balance.push((node.id, k, line[i][k] + external + w));
        }
    }
    for (id, err) in anchor_errors {
        let r = err / scale;
        c.force_residual = c.force_residual.max(r);
        if !within(r, FORCE_TOLERANCE) {
            c.problems.push(format!(
                "element {id}: anchor force off by {r:e} of the force scale"
            ));
        }
    }
    for (id, k, err) in balance {
        let r = err.abs() / scale;
        c.force_residual = c.force_residual.max(r);
        if !within(r, FORCE_TOLERANCE) {
            c.problems.push(format!(
                "node {id}: F{} force balance off by {r:e} of the force scale {scale:e} N",
                Axis::ALL[k].name()
            ));
        }
    }
    c
}

/// How a scene ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Solved and checked.
    Verified,
    /// No equilibrium exists; the reason in words.
    Rejected(String),
    /// The solver failed where a solution should exist, or returned one that does not verify.
    Failed(String),
}

/// One scene's result.
#[derive(Debug, Clone)]
pub struct SceneResult {
    pub index: usize,
    pub family: Family,
    pub description: String,
    pub outcome: Outcome,
    /// Whether a node rested on the seabed in at least one of the solves.
    pub on_seabed: bool,
    /// Largest span residual over the solves [-].
    pub span_residual: f64,
    /// Largest force residual over the solves [-].
    pub force_residual: f64,
    /// Mean wall time per solve [s].
    pub solve_time: f64,
    /// Per solve, a one-line account (for `--only`).
    pub log: Vec<String>,
}

/// `system` with the Connect nodes `pinned` held at `height` above the seabed (z = -depth +
/// height): their z no longer iterated, their vertical balance dropped and their seabed contact
/// off, so the vertical force that holds each one there becomes a reaction. A line that
/// starts at a pinned node hangs free (no seabed contact), as it does in the model from a
/// node at any height above the seabed.
fn pin_nodes(system: &System, pinned: &[usize], height: f64) -> System {
    let depth = system.environment.depth;
    let mut sys = system.clone();
    for &k in pinned {
        sys.nodes[k].iterated[2] = false;
        sys.nodes[k].position[2] = -depth + height;
        sys.nodes[k].force[2] = None;
        sys.nodes[k].seabed_contact = false;
        sys.unknowns.retain(|u| {
            *u != Unknown::Position {
                node: k,
                axis: Axis::Z,
            }
        });
        sys.equations
            .retain(|q| !(q.node == k && q.axis == Axis::Z));
    }
    sys
}

/// The vessel positions set and `system` solved; the solution must verify.
fn solve_checked(
    system: &System,
    vessel_positions: &[(usize, [f64; 3])],
    what: &str,
) -> Result<Solution, String> {
    let mut eq = Equilibrium::new(system.clone());
    for &(v, p) in vessel_positions {
        eq.set_position(v, p).map_err(|e| e.to_string())?;
    }
    let s = eq
        .solve()
        .map_err(|e| format!("{what} did not solve either: {e}"))?;
    let c = check(system, &s);
    if !c.verified() {
        return Err(format!(
            "{what}'s solution does not verify: {}",
            c.problems.join("; ")
        ));
    }
    Ok(s)
}

/// The lowest point [m] of a suspended element given its anchor's height `za` [m] and its
/// solved (H, V_A), from the elastic catenary (Eq. 3b along the line from the anchor): the
/// anchor itself unless the line leaves it downwards (V_A < 0), else where the tension turns
/// horizontal, s* = min(-V_A / W, L) from the anchor.
fn lowest_point(za: f64, H: f64, VA: f64, W: f64, EA: f64, L: f64) -> f64 {
    if !(VA < 0.0 && W > 0.0 && H > 0.0) {
        return za;
    }
    let s = (-VA / W).min(L);
    let v = VA + W * s;
    za + H / W * ((1.0 + (v / H).powi(2)).sqrt() - (1.0 + (VA / H).powi(2)).sqrt())
        + (VA * s + 0.5 * W * s * s) / EA
}

/// One height of [`vertical_support_scan`], per Connect node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    /// The node's index.
    pub node: usize,
    /// The vertical force that holds the node at the height [N] (positive: it must be held
    /// up; its lines and weight pull it down).
    pub force: f64,
    /// The lowest point of the lines that start at the node (the node's own height if none
    /// leaves it downwards), relative to the seabed [m] (negative: a line sags through it).
    pub lowest: f64,
}

/// The vertical force that would hold each Connect node at each of `heights` above the
/// seabed [m] (ascending), at the given vessel positions: every Connect node pinned at that
/// height (see [`pin_nodes`]) and the rest solved, each height warm-started from the last
/// one solved, each solution verified by [`check`]. Per height, one [`Support`] per Connect
/// node in node order, or why that height's solve failed or did not verify. A node with its
/// z free settles off the seabed where this force is zero, so a node whose force is positive
/// at every height from the seabed to the fairleads has no equilibrium off the seabed:
/// wherever it is, its lines and weight pull it down. (The lines of different Connect nodes
/// meet only at fixed nodes in the spread families, so each node's column stands alone.)
pub fn vertical_support_scan(
    system: &System,
    vessel_positions: &[(usize, [f64; 3])],
    heights: &[f64],
) -> Vec<Result<Vec<Support>, String>> {
    let depth = system.environment.depth;
    let connect: Vec<usize> = (0..system.nodes.len())
        .filter(|&k| system.nodes[k].kind == NodeKind::Connect && system.nodes[k].iterated[2])
        .collect();
    let mut start = system.clone();
    heights
        .iter()
        .map(|&height| {
            let sys = pin_nodes(&start, &connect, height);
            let s = solve_checked(&sys, vessel_positions, &format!("the scan at {height} m"))?;
            for &k in &connect {
                start.nodes[k].position = s.positions[k];
            }
            Ok(connect
                .iter()
                .map(|&k| {
                    let lowest = system
                        .elements
                        .iter()
                        .zip(&s.elements)
                        .filter(|(e, _)| e.anchor == k)
                        .map(|(e, st)| {
                            let p = &e.properties;
                            let za = s.positions[k][2];
                            lowest_point(za, st.solution.H, st.solution.VA, p.W, p.EA, st.L)
                        })
                        .fold(s.positions[k][2], f64::min);
                    Support {
                        node: k,
                        force: s.node_forces[k][2],
                        lowest: lowest + depth,
                    }
                })
                .collect())
        })
        .collect()
}

/// The heights of the independent scan of a failed solve: from 1e-6 m above the seabed,
/// doubling, up to just below the fairleads (`top` above the seabed) [m].
fn scan_heights(top: f64) -> Vec<f64> {
    let mut heights = Vec::new();
    let mut h = 1e-6;
    while h < top {
        heights.push(h);
        h *= 2.0;
    }
    heights.push(top * (1.0 - 1e-6));
    heights
}

/// Why the model has no equilibrium at the given vessel positions, found without the main
/// solve, or `Err` with why that could not be shown. The one case the model cannot represent:
/// a net-buoyant Connect node (a buoy) cannot rest on the seabed (on the seabed the lines at
/// it lie flat or pull it up, never down, so its lift would need a negative reaction), and
/// off the seabed, at every height the scan tries ([`vertical_support_scan`], up to the
/// fairleads), it is pulled down because a line that starts at it sags through the seabed.
/// Physically that line would touch down between its two suspended ends; one catenary
/// element with seabed contact only from its anchor cannot.
pub fn no_equilibrium(
    system: &System,
    vessel_positions: &[(usize, [f64; 3])],
) -> Result<String, String> {
    let env = system.environment;
    let fairlead = vessel_positions
        .iter()
        .map(|(_, p)| p[2])
        .fold(f64::INFINITY, f64::min);
    let top = env.depth + fairlead;
    if top.is_nan() || top <= 0.0 {
        return Err("no fairlead above the seabed to scan up to".into());
    }
    let heights = scan_heights(top);
    let mut rows = Vec::new();
    for (row, h) in vertical_support_scan(system, vessel_positions, &heights)
        .into_iter()
        .zip(&heights)
    {
        rows.push(row.map_err(|e| format!("the height scan failed at {h} m: {e}"))?);
    }
    let mut words = Vec::new();
    for j in 0..rows[0].len() {
        let k = rows[0][j].node;
        let node = &system.nodes[k];
        let lift = env.rho * env.g * node.displaced_volume - node.mass * env.g;
        let pulled_down = rows.iter().all(|row| row[j].force > 0.0);
        let sags = rows[0][j].lowest < 0.0;
        if lift > 0.0 && pulled_down && sags {
            words.push(format!(
                "node {} (net lift {:.4e} N) cannot rest on the seabed and is pulled down at \
                 every height from {:e} m to {:.4e} m above it ({:.4e} N at {:e} m, where a \
                 line from it sags {:.4e} m through the seabed)",
                node.id, lift, heights[0], top, rows[0][j].force, heights[0], -rows[0][j].lowest
            ));
        }
    }
    if words.is_empty() {
        return Err(format!(
            "the height scan finds no buoy without an equilibrium: {:?}",
            rows.iter()
                .zip(&heights)
                .map(|(row, h)| (h, row.iter().map(|s| s.force).collect::<Vec<_>>()))
                .collect::<Vec<_>>()
        ));
    }
    Ok(format!(
        "the model has no equilibrium: {}; one element cannot touch down between two \
         suspended ends",
        words.join(", ")
    ))
}

/// Solves `scene` at each of its offsets and checks every solution.
pub fn run_scene(scene: &Scene) -> SceneResult {
    let system = &scene.system;
    let vessels = system.vessel_nodes();
    let mut eq = Equilibrium::new(system.clone());
    let mut result = SceneResult {
        index: scene.index,
        family: scene.family,
        description: scene.description.clone(),
        outcome: Outcome::Verified,
        on_seabed: false,
        span_residual: 0.0,
        force_residual: 0.0,
        solve_time: 0.0,
        log: Vec::new(),
    };
    let mut time = 0.0;
    let mut solves = 0;
    for (step, offset) in scene.offsets.iter().enumerate() {
        let mut positions = Vec::new();
        if let Some(poses) = scene.poses.get(step) {
            crate::body::place_bodies(&mut eq, poses).expect("finite poses");
            positions.extend(vessels.iter().map(|&v| (v, eq.positions()[v])));
        }
        for &v in vessels.iter().filter(|_| scene.poses.is_empty()) {
            let p = system.nodes[v].position;
            let moved = [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
            eq.set_position(v, moved).expect("finite position");
            positions.push((v, moved));
        }
        let t0 = Instant::now();
        let solved = eq.solve();
        time += t0.elapsed().as_secs_f64();
        solves += 1;
        let solution = match solved {
            Ok(s) => s,
            Err(e) => {
                result.log.push(format!("step {step}: solver error: {e}"));
                // A rejection needs independent evidence that the model has no equilibrium.
                result.outcome = match no_equilibrium(system, &positions) {
                    Ok(reason) => Outcome::Rejected(format!("step {step}: {reason} (solver: {e})")),
                    Err(why) => Outcome::Failed(format!("step {step}: solver error: {e} ({why})")),
                };
                break;
            }
        };
        let resting: Vec<String> = solution
            .seabed_reactions
            .iter()
            .zip(&system.nodes)
            .filter_map(|(r, n)| r.map(|r| format!("node {} R={r:.6e}", n.id)))
            .collect();
        result.on_seabed |= !resting.is_empty();
        let c = check(system, &solution);
        let regimes: Vec<String> = solution
            .elements
            .iter()
            .map(|s| {
                format!(
                    "{}(H={:.6e}, V={:.6e})",
                    s.solution.regime.id(),
                    s.solution.H,
                    s.solution.V
                )
            })
            .collect();
        result.log.push(format!(
            "step {step}: offset {offset:?}, {} outer iterations, span residual {:.3e}, force \
             residual {:.3e}; {}{}",
            solution.iterations,
            c.span_residual,
            c.force_residual,
            regimes.join(" "),
            if resting.is_empty() {
                String::new()
            } else {
                format!("; on the seabed: {}", resting.join(", "))
            }
        ));
        result.span_residual = result.span_residual.max(c.span_residual);
        result.force_residual = result.force_residual.max(c.force_residual);
        if !c.verified() {
            result.outcome = Outcome::Failed(format!("step {step}: {}", c.problems.join("; ")));
            break;
        }
    }
    result.solve_time = time / solves.max(1) as f64;
    result
}

/// The table row of one family.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilySummary {
    pub family: Family,
    pub count: usize,
    pub verified: usize,
    /// Verified scenes with a node resting on the seabed in at least one solve.
    pub on_seabed: usize,
    pub rejected: usize,
    pub failed: usize,
    pub median_span_residual: f64,
    pub max_span_residual: f64,
    pub median_force_residual: f64,
    pub max_force_residual: f64,
    /// Median over the scenes of the mean time per solve [s].
    pub median_solve_time: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Summarises results per family (families without scenes are left out).
pub fn summarise(results: &[SceneResult]) -> Vec<FamilySummary> {
    Family::ALL
        .iter()
        .filter_map(|&family| {
            let rs: Vec<&SceneResult> = results.iter().filter(|r| r.family == family).collect();
            if rs.is_empty() {
                return None;
            }
            let count_of = |f: fn(&Outcome) -> bool| rs.iter().filter(|r| f(&r.outcome)).count();
            let solved: Vec<&&SceneResult> = rs
                .iter()
                .filter(|r| !matches!(r.outcome, Outcome::Rejected(_)))
                .collect();
            let spans: Vec<f64> = solved.iter().map(|r| r.span_residual).collect();
            let forces: Vec<f64> = solved.iter().map(|r| r.force_residual).collect();
            Some(FamilySummary {
                family,
                count: rs.len(),
                verified: count_of(|o| *o == Outcome::Verified),
                on_seabed: rs
                    .iter()
                    .filter(|r| r.on_seabed && r.outcome == Outcome::Verified)
                    .count(),
                rejected: count_of(|o| matches!(o, Outcome::Rejected(_))),
                failed: count_of(|o| matches!(o, Outcome::Failed(_))),
                max_span_residual: spans.iter().copied().fold(0.0, f64::max),
                median_span_residual: median(spans),
                max_force_residual: forces.iter().copied().fold(0.0, f64::max),
                median_force_residual: median(forces),
                median_solve_time: median(rs.iter().map(|r| r.solve_time).collect()),
            })
        })
        .collect()
}

/// Generates, solves and checks scenes 0..count of the run with `seed`.
/// With them, `count.div_ceil(12)` farm scenes (one family's share), indices from
/// [`FARM_INDEX_BASE`].
pub fn run(seed: u64, count: usize) -> Vec<SceneResult> {
    scene_indices(count)
        .map(|i| run_scene(&generate(seed, i)))
        .collect()
}

/// The scene indices of a run of `count`: 0..count, then the farms.
pub fn scene_indices(count: usize) -> impl Iterator<Item = usize> {
    (0..count).chain(FARM_INDEX_BASE..FARM_INDEX_BASE + count.div_ceil(CYCLE))
}
