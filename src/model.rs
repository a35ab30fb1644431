//! `System`: nodes, elements and environment in SI units, validated, with the list of unknowns
//! (every `#` position coordinate and every `#` unstretched length) and equations (the force
//! balance, paper Eq. 16, of every node axis whose external force is given).

use crate::catenary::LineProperties;
use crate::deck::{self, Deck, Height, NodeKind, Value};
use crate::vessel::{default_bodies, Body};

/// The water and gravity the system sits in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Environment {
    /// Water depth: the seabed is the plane z = -depth [m].
    pub depth: f64,
    /// Water density rho [kg/m^3].
    pub rho: f64,
    /// Gravity g [m/s^2].
    pub g: f64,
}

/// What the caller says about the environment; `None` takes the default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnvironmentSettings {
    /// Water depth [m]; default: the depth of the deepest Fix node.
    pub depth: Option<f64>,
    /// Water density [kg/m^3]; default 1025.
    pub rho: Option<f64>,
    /// Gravity [m/s^2]; default 9.81.
    pub g: Option<f64>,
}

/// A coordinate or force axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    X = 0,
    Y = 1,
    Z = 2,
}

impl Axis {
    /// X, Y, Z.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The axis letter.
    pub fn name(self) -> &'static str {
        ["X", "Y", "Z"][self as usize]
    }
}

/// One node of the system.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Deck number (1-based).
    pub id: usize,
    /// Fix, Connect or Vessel.
    pub kind: NodeKind,
    /// Position (x, y, z) [m]: the deck value, or the initial guess of an iterated coordinate.
    pub position: [f64; 3],
    /// Which coordinates are solved for (`#` in the deck).
    pub iterated: [bool; 3],
    /// Point mass M [kg].
    pub mass: f64,
    /// Displaced volume B [m^3].
    pub displaced_volume: f64,
    /// External force applied to the node per axis [N] (paper's sign: the force that keeps the
    /// node in equilibrium, Eq. 16); `None` = a reaction, reported after the solve.
    pub force: [Option<f64>; 3],
    /// Whether the node rests on the seabed when its lines and weight pull it down there
    /// (frictionless node-seabed contact, z >= -depth with a reaction R >= 0): a Connect node
    /// with a solved z, unless the deck's `no_node_contact` option turns it off.
    pub seabed_contact: bool,
}

/// One element (a homogeneous elastic catenary line) of the system.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Deck number (1-based).
    pub id: usize,
    /// Index of the anchor node (s = 0).
    pub anchor: usize,
    /// Index of the fairlead node (s = L).
    pub fairlead: usize,
    /// Line properties; `L` is the deck value or the initial guess if iterated.
    pub properties: LineProperties,
    /// The unstretched length is solved for (`#` in the deck).
    pub length_iterated: bool,
    /// The deck's `omit_contact` flag: no seabed contact for this line, even where its anchor
    /// node comes to rest on the seabed.
    pub omit_contact: bool,
    /// The deck's line type name.
    pub line_type: String,
}

/// One unknown of the outer solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unknown {
    /// A `#` node coordinate [m].
    Position { node: usize, axis: Axis },
    /// A `#` unstretched length [m].
    Length { element: usize },
}

/// One equation of the outer solve: the force balance of `node` along `axis` (Eq. 16).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Equation {
    pub node: usize,
    pub axis: Axis,
}

/// Settings of the outer solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Converged when every node's force residual is below this times the force scale (the
    /// largest line tension, node weight or given external force) [-].
    pub tolerance: f64,
    /// At most this many Newton iterations.
    pub max_iterations: usize,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            tolerance: 1e-10,
            max_iterations: 100,
        }
    }
}

/// A deck that cannot become a solvable system.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// An environment value is not a positive finite number.
    BadEnvironment { name: &'static str, value: f64 },
    /// The deck uses `depth` but no depth was given and none can be inferred.
    NoDepth,
    /// A node is below the seabed.
    BelowSeabed { node: usize, z: f64, depth: f64 },
    /// A line property is not usable (non-positive length or stiffness, ...).
    BadLine { element: usize, message: String },
    /// A node that is not Connect has a `#` coordinate, or other node misuse.
    BadNode { node: usize, message: String },
    /// Unknowns and equations differ in number.
    CountMismatch {
        unknowns: Vec<String>,
        equations: Vec<String>,
    },
}

use crate::numfmt::Eng;

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelError::BadEnvironment { name, value } => {
                write!(
                    f,
                    "{name} must be a positive finite number, got {}",
                    Eng(*value)
                )
            }
            ModelError::NoDepth => write!(
                f,
                "the deck puts nodes at `depth` but no water depth was given (use --depth)"
            ),
            ModelError::BelowSeabed { node, z, depth } => write!(
                f,
                "node {node} is at z = {} m, below the seabed at z = {} m",
                Eng(*z),
                Eng(-depth)
            ),
            ModelError::BadLine { element, message } => write!(f, "element {element}: {message}"),
            ModelError::BadNode { node, message } => write!(f, "node {node}: {message}"),
            ModelError::CountMismatch {
                unknowns,
                equations,
            } => write!(
                f,
                "the deck has {} unknowns but {} equations; they must be equal.\n  unknowns: \
                 {}\n  equations (force balance of node axes whose force is given): {}",
                unknowns.len(),
                equations.len(),
                if unknowns.is_empty() {
                    "none".to_string()
                } else {
                    unknowns.join(", ")
                },
                if equations.is_empty() {
                    "none".to_string()
                } else {
                    equations.join(", ")
                }
            ),
        }
    }
}

impl std::error::Error for ModelError {}

/// The whole mooring system.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    pub environment: Environment,
    pub nodes: Vec<Node>,
    pub elements: Vec<Element>,
    /// The outer solve's unknowns, in a fixed order.
    pub unknowns: Vec<Unknown>,
    /// The outer solve's equations, in a fixed order.
    pub equations: Vec<Equation>,
    pub settings: SolverSettings,
    /// The rigid bodies the Vessel nodes belong to (each Vessel node to exactly one), in deck
    /// order: the deck's BODIES, or one body (id 1, reference point at the origin) with all
    /// Vessel nodes; none without Vessel nodes.
    pub bodies: Vec<Body>,
}

/// Relative distance within which a node counts as lying on the seabed [-].
const ON_SEABED: f64 = 1e-9;

impl System {
    /// Builds the system from a parsed deck (MAP++ `repeat` copies expanded). `warnings`
    /// receives what the conversion decided on the user's behalf.
    pub fn from_deck(
        deck: &Deck,
        environment: &EnvironmentSettings,
        warnings: &mut Vec<String>,
    ) -> Result<System, ModelError> {
        let deck = deck.expand_repeats();
        let env = resolve_environment(&deck, environment)?;
        let mut nodes = Vec::with_capacity(deck.nodes.len());
        for n in &deck.nodes {
            nodes.push(convert_node(n, &env, warnings)?);
        }
        apply_no_node_contact(&deck.options, &mut nodes)?;
        let mut elements = Vec::with_capacity(deck.lines.len());
        for line in &deck.lines {
            elements.push(convert_line(&deck, line, &nodes, &env, warnings)?);
        }
        let (unknowns, equations) = unknowns_and_equations(&nodes, &elements);
        let bodies = if deck.bodies.is_empty() {
            default_bodies(
                (0..nodes.len())
                    .filter(|&i| nodes[i].kind == NodeKind::Vessel)
                    .collect(),
            )
        } else {
            deck.bodies
                .iter()
                .map(|b| Body {
                    id: b.id.clone(),
                    reference: b.reference,
                    nodes: b.nodes.clone(),
                })
                .collect()
        };
        let system = System {
            bodies,
            environment: env,
            nodes,
            elements,
            unknowns,
            equations,
            settings: settings_from(&deck.options, warnings),
        };
        system.check_counts()?;
        Ok(system)
    }

    /// Unknowns and equations must be as many.
    fn check_counts(&self) -> Result<(), ModelError> {
        if self.unknowns.len() == self.equations.len() {
            return Ok(());
        }
        Err(ModelError::CountMismatch {
            unknowns: self.unknowns.iter().map(|u| self.describe(*u)).collect(),
            equations: self
                .equations
                .iter()
                .map(|e| format!("node {} F{}", self.nodes[e.node].id, e.axis.name()))
                .collect(),
        })
    }

    /// An unknown in words, e.g. "node 2 X" or "element 3 L".
    pub fn describe(&self, unknown: Unknown) -> String {
        match unknown {
            Unknown::Position { node, axis } => {
                format!("node {} {}", self.nodes[node].id, axis.name())
            }
            Unknown::Length { element } => format!("element {} L", self.elements[element].id),
        }
    }

    /// Indices of the Vessel nodes, in deck order.
    pub fn vessel_nodes(&self) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&i| self.nodes[i].kind == NodeKind::Vessel)
            .collect()
    }
}

impl System {
    /// The element groups coupled through the nodes with unknowns or equations (Connect nodes,
    /// nodes with a given force): a group index per element. Elements of different groups
    /// share no outer unknown or equation, so neither moves the other's results.
    pub fn element_groups(&self) -> Vec<usize> {
        let n = self.elements.len();
        let mut sets = DisjointSets::new(n);
        let joint = |node: usize| {
            let n = &self.nodes[node];
            n.kind == NodeKind::Connect
                || n.iterated.iter().any(|&i| i)
                || n.force.iter().any(|f| f.is_some())
        };
        // The first element seen at each joint; every later one joins its group.
        let mut first_at = vec![None; self.nodes.len()];
        for (i, e) in self.elements.iter().enumerate() {
            for node in [e.anchor, e.fairlead] {
                if !joint(node) {
                    continue;
                }
                match first_at[node] {
                    None => first_at[node] = Some(i),
                    Some(j) => sets.union(i, j),
                }
            }
        }
        (0..n).map(|i| sets.find(i)).collect()
    }

    /// Per node, the index of the body it moves with (Vessel nodes only).
    pub fn node_bodies(&self) -> Vec<Option<usize>> {
        let mut owner = vec![None; self.nodes.len()];
        for (b, body) in self.bodies.iter().enumerate() {
            for &k in &body.nodes {
                owner[k] = Some(b);
            }
        }
        owner
    }

    /// For each body, the bodies it is coupled to (itself included), ascending: those whose
    /// lines are in one element group with its own ([`System::element_groups`]: joined
    /// through Connect nodes, nodes with a given force or iterated lengths' equations), a line
    /// between two bodies among them. From the deck's structure alone.
    pub fn body_coupling(&self) -> Vec<Vec<usize>> {
        use std::collections::{BTreeMap, BTreeSet};
        let owner = self.node_bodies();
        let group = self.element_groups();
        let mut by_group: BTreeMap<usize, BTreeSet<usize>> = Default::default();
        for (i, e) in self.elements.iter().enumerate() {
            for b in [owner[e.anchor], owner[e.fairlead]].into_iter().flatten() {
                by_group.entry(group[i]).or_default().insert(b);
            }
        }
        let mut coupled = vec![BTreeSet::new(); self.bodies.len()];
        for bodies in by_group.values() {
            for &a in bodies {
                coupled[a].extend(bodies.iter().copied());
            }
        }
        coupled
            .into_iter()
            .enumerate()
            .map(|(b, mut set)| {
                set.insert(b);
                set.into_iter().collect()
            })
            .collect()
    }
}

/// Disjoint sets of 0..n: union-find with path halving.
pub(crate) struct DisjointSets(Vec<usize>);

impl DisjointSets {
    /// Every index in a set of its own.
    pub(crate) fn new(n: usize) -> DisjointSets {
        DisjointSets((0..n).collect())
    }

    /// The representative of `a`'s set.
    pub(crate) fn find(&mut self, mut a: usize) -> usize {
        let parent = &mut self.0;
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }

    /// Joins the sets of `a` and `b`.
    pub(crate) fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra] = rb;
        }
    }
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The deck's `no_node_contact` option: no seabed contact for the nodes it names (for all
/// nodes if it names none).
fn apply_no_node_contact(
    options: &deck::SolverOptions,
    nodes: &mut [Node],
) -> Result<(), ModelError> {
    let Some((ids, line)) = &options.no_node_contact else {
        return Ok(());
    };
    for &id in ids {
        let Some(node) = nodes.iter_mut().find(|n| n.id == id) else {
            return Err(ModelError::BadNode {
                node: id,
                message: format!(
                    "`no_node_contact` (SOLVER OPTIONS, line {line}) names node {id}, which the \
                     deck does not have"
                ),
            });
        };
        node.seabed_contact = false;
    }
    if ids.is_empty() {
        nodes.iter_mut().for_each(|n| n.seabed_contact = false);
    }
    Ok(())
}

/// One deck line as an element: its line type's properties in SI units, its unstretched
/// length (or the guess of an iterated one) and whether it starts on the seabed.
#[allow(non_snake_case)] // L: the paper's unstretched length
fn convert_line(
    deck: &Deck,
    line: &deck::Line,
    nodes: &[Node],
    env: &Environment,
    warnings: &mut Vec<String>,
) -> Result<Element, ModelError> {
    let t = &deck.line_types[line.line_type];
    let (L, length_iterated) = match line.unstretched_length {
        Value::Fixed(L) => (L, false),
        Value::Iterated { guess: Some(L) } => (L, true),
        Value::Iterated { guess: None } => {
            // No guess: the chord between the deck positions, plus 1 %.
            let (a, b) = (&nodes[line.anchor].position, &nodes[line.fairlead].position);
            let chord = distance(a, b);
            warnings.push(format!(
                "element {}: no guess for the unstretched length; starting from 1.01 x the \
                 chord = {:.3} m",
                line.id,
                1.01 * chord
            ));
            (1.01 * chord, true)
        }
    };
    let anchor = &nodes[line.anchor];
    let omit_contact = line.has_flag("omit_contact");
    let on_seabed = !omit_contact
        && !anchor.iterated[2]
        && (anchor.position[2] + env.depth).abs() <= ON_SEABED * env.depth;
    let properties = LineProperties {
        L,
        EA: t.axial_stiffness(),
        W: t.weight_per_length(env.rho, env.g),
        CB: t.seabed_friction,
        anchor_on_seabed: on_seabed,
    };
    check_line(line.id, &properties)?;
    Ok(Element {
        id: line.id,
        anchor: line.anchor,
        fairlead: line.fairlead,
        properties,
        length_iterated,
        omit_contact,
        line_type: t.name.clone(),
    })
}

fn resolve_environment(
    deck: &Deck,
    settings: &EnvironmentSettings,
) -> Result<Environment, ModelError> {
    let deepest_fix = deck
        .nodes
        .iter()
        .filter(|n| n.kind == NodeKind::Fix)
        .filter_map(|n| match n.z {
            Height::Value(v) => v.number(),
            Height::Depth => None,
        })
        .fold(None, |m: Option<f64>, z| Some(m.map_or(z, |m| m.min(z))));
    let uses_depth_word = deck.nodes.iter().any(|n| n.z == Height::Depth);
    let depth = match settings.depth {
        Some(d) => d,
        None if uses_depth_word => return Err(ModelError::NoDepth),
        None => match deepest_fix {
            Some(z) if z < 0.0 => -z,
            _ => return Err(ModelError::NoDepth),
        },
    };
    let env = Environment {
        depth,
        rho: settings.rho.unwrap_or(1025.0),
        g: settings.g.unwrap_or(9.81),
    };
    for (name, value) in [
        ("water depth", env.depth),
        ("water density", env.rho),
        ("gravity", env.g),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(ModelError::BadEnvironment { name, value });
        }
    }
    Ok(env)
}

fn convert_node(
    n: &deck::Node,
    env: &Environment,
    warnings: &mut Vec<String>,
) -> Result<Node, ModelError> {
    let z = match n.z {
        Height::Value(v) => v,
        Height::Depth => Value::Fixed(-env.depth),
    };
    let coordinates = [n.x, n.y, z];
    let iterated = coordinates.map(|c| c.is_iterated());
    if n.kind != NodeKind::Connect && iterated.iter().any(|&i| i) {
        return Err(ModelError::BadNode {
            node: n.id,
            message: format!(
                "only Connect nodes can have solved (#) coordinates; this is a {:?} node",
                n.kind
            ),
        });
    }
    let position = initial_position(n.id, &coordinates, env, warnings);
    let force = given_forces(n, &iterated, warnings);
    if let Some(z) = z.number() {
        if z < -env.depth * (1.0 + ON_SEABED) {
            return Err(ModelError::BelowSeabed {
                node: n.id,
                z,
                depth: env.depth,
            });
        }
    }
    check_finite(n, &position, &force)?;
    Ok(Node {
        id: n.id,
        kind: n.kind,
        position,
        iterated,
        mass: n.mass,
        displaced_volume: n.displaced_volume,
        force,
        seabed_contact: n.kind == NodeKind::Connect && iterated[2],
    })
}

/// The deck position, or the guess of a solved coordinate: the deck's, else 0 for x and y
/// and half the depth down for z (with a warning).
fn initial_position(
    id: usize,
    coordinates: &[Value; 3],
    env: &Environment,
    warnings: &mut Vec<String>,
) -> [f64; 3] {
    let mut position = [0.0; 3];
    let mut missing_guess = false;
    for (k, c) in coordinates.iter().enumerate() {
        position[k] = match c.number() {
            Some(v) => v,
            None => {
                missing_guess = true;
                if k == 2 {
                    -env.depth / 2.0
                } else {
                    0.0
                }
            }
        };
    }
    if missing_guess {
        warnings.push(format!(
            "node {id}: no guess for a solved coordinate; starting from ({}, {}, {}) m",
            position[0], position[1], position[2]
        ));
    }
    position
}

/// The external force per axis: the deck's number, `None` for a reaction (`#`), 0 for a `#`
/// force on a solved coordinate (a free node, with a warning).
fn given_forces(
    n: &deck::Node,
    iterated: &[bool; 3],
    warnings: &mut Vec<String>,
) -> [Option<f64>; 3] {
    let forces = [n.fx, n.fy, n.fz];
    let mut force = [None; 3];
    for k in 0..3 {
        force[k] = match forces[k] {
            Value::Fixed(f) => Some(f),
            Value::Iterated { .. } if iterated[k] => {
                // A free coordinate cannot carry a reaction: the node is free along that axis
                // with no external force (the paper's Fig. 8 writes `#` for nodes 2 and 6).
                warnings.push(format!(
                    "node {}: {} and F{} are both `#`; a solved coordinate has no reaction, so \
                     F{} = 0 (a free node)",
                    n.id,
                    Axis::ALL[k].name(),
                    Axis::ALL[k].name(),
                    Axis::ALL[k].name()
                ));
                Some(0.0)
            }
            Value::Iterated { .. } => None,
        };
    }
    force
}

/// Position, given forces, mass and volume must be finite. The parser takes finite numbers
/// only, but a `repeat` copy (x cos a + y sin a) of values near f64::MAX can overflow.
fn check_finite(
    n: &deck::Node,
    position: &[f64; 3],
    force: &[Option<f64>; 3],
) -> Result<(), ModelError> {
    let given_forces = ["FX", "FY", "FZ"]
        .into_iter()
        .zip(*force)
        .filter_map(|(name, f)| f.map(|f| (name, f)));
    for (name, value) in ["X", "Y", "Z"]
        .into_iter()
        .zip(*position)
        .chain(given_forces)
    {
        if !value.is_finite() {
            return Err(ModelError::BadNode {
                node: n.id,
                message: format!(
                    "{name} must be finite, got {value} (a `repeat` copy of a value near \
                     1.8e308 overflows)"
                ),
            });
        }
    }
    for (name, value) in [("M", n.mass), ("B", n.displaced_volume)] {
        if !value.is_finite() {
            return Err(ModelError::BadNode {
                node: n.id,
                message: format!("{name} must be finite, got {value}"),
            });
        }
    }
    Ok(())
}

fn check_line(id: usize, p: &LineProperties) -> Result<(), ModelError> {
    let bad = |message: String| {
        Err(ModelError::BadLine {
            element: id,
            message,
        })
    };
    if !(p.L.is_finite() && p.L > 0.0) {
        return bad(format!(
            "unstretched length must be positive, got {} m",
            Eng(p.L)
        ));
    }
    if !(p.EA.is_finite() && p.EA > 0.0) {
        return bad(format!(
            "axial stiffness EA must be positive, got {} N",
            Eng(p.EA)
        ));
    }
    if !p.W.is_finite() {
        return bad(format!("weight per length is not finite: {} N/m", Eng(p.W)));
    }
    if !(p.CB.is_finite() && p.CB >= 0.0) {
        return bad(format!("seabed friction must be >= 0, got {}", Eng(p.CB)));
    }
    Ok(())
}

fn unknowns_and_equations(nodes: &[Node], elements: &[Element]) -> (Vec<Unknown>, Vec<Equation>) {
    let mut unknowns = Vec::new();
    let mut equations = Vec::new();
    for (node, n) in nodes.iter().enumerate() {
        for axis in Axis::ALL {
            if n.iterated[axis as usize] {
                unknowns.push(Unknown::Position { node, axis });
            }
            if n.force[axis as usize].is_some() {
                equations.push(Equation { node, axis });
            }
        }
    }
    for (element, e) in elements.iter().enumerate() {
        if e.length_iterated {
            unknowns.push(Unknown::Length { element });
        }
    }
    (unknowns, equations)
}

fn settings_from(options: &deck::SolverOptions, warnings: &mut Vec<String>) -> SolverSettings {
    let mut settings = SolverSettings::default();
    if let Some(n) = options.outer_max_iterations {
        settings.max_iterations = n.max(1);
    }
    if let Some(rtol) = options.outer_relative_tolerance {
        if rtol < settings.tolerance && rtol > 0.0 {
            settings.tolerance = rtol;
        } else {
            warnings.push(format!(
                "relative tolerance {rtol:e} from the deck is looser than msqs's {:e} (relative \
                 to the force scale); keeping {:e}",
                settings.tolerance, settings.tolerance
            ));
        }
    }
    if let Some(atol) = options.outer_tolerance {
        warnings.push(format!(
            "absolute force tolerance {atol:e} N from the deck: msqs judges convergence \
             relative to the force scale ({:e}; see --tolerance)",
            settings.tolerance
        ));
    }
    settings
}
