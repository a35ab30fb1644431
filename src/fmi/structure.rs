//! The FMU's ModelStructure: which inputs (and, at initialization, which parameters) each
//! output depends on, from the node graph.
//!
//! The outer solve couples elements only through the nodes with unknowns or equations (Connect
//! nodes: their positions, and the iterated lengths of the elements there, are solved
//! together; a Vessel node whose force the deck gives: the lengths there are solved for it);
//! any other node is prescribed and separates what meets there. So the elements fall into
//! groups, the connected components of the graph whose edges are elements and whose joints are
//! those nodes (the same structure as `body::coupling`); an element's results depend on the
//! vessel positions of its group's Vessel nodes, on its group's unstretched lengths and on the
//! environment (rho, g; the depth where the seabed enters), and on nothing else. A vessel node's load is the sum over the
//! elements attached to it, so it depends on each of their groups; K_nodes[a, b] = -dF_a/dx_b
//! is structurally zero unless a group holds both a and b. With pose inputs a Vessel node moves
//! with the six pose coordinates (and the reference point) of its body, so a group depends on
//! those of the bodies its Vessel nodes belong to; body i's load on the groups at its nodes
//! (the bodies coupled to it), and block (i, j) of the coupled body stiffness on the groups
//! that hold nodes of both (all groups at body i's nodes for i = j), as K_nodes. `solver.*`
//! describe the whole solve and depend on everything. A Vessel node axis whose external force the deck
//! gives (the paper's Fig. 4: FZ = 500000 at the fairleads, with `#` lengths to satisfy it) is
//! an equation of the solve: its load is that force whatever the inputs, so it and its row of
//! K_nodes depend on nothing; so does V of an element that is alone at such a node (its V is
//! that force), and a body's force along an axis where every one of its nodes' force is given
//! (and that row of its blocks of the body stiffness).
//!
//! The depth enters a group only through the seabed: a line whose anchor lies on it, a node
//! placed on it, a Connect node that may rest on it (not a buoy: a node whose net external
//! load is not downward is pulled off the seabed by its lines); rho and g enter every group.
//!
//! Independence is exact in the equations; numerically, groups are solved in one Newton
//! iteration, so an output can move by rounding (far below the solver tolerance) when another
//! group's input changes.

use std::collections::BTreeSet;

use super::variables::{Binding, Causality, InputMode, LineQuantity, Variable};
use crate::deck::NodeKind;
use crate::model::System;

/// The dependencies of one output: variable indices (0-based, into the variable table).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputDependencies {
    /// The output's variable index.
    pub output: usize,
    /// The inputs it depends on at communication points (ModelStructure/Outputs).
    pub inputs: Vec<usize>,
    /// The parameters it depends on as well at initialization (ModelStructure/InitialUnknowns
    /// lists inputs and these).
    pub parameters: Vec<usize>,
}

/// The node graph of a system: its groups of elements and what meets where.
struct Graph<'a> {
    system: &'a System,
    /// The group of each element.
    group: Vec<usize>,
    /// Per group: its Vessel nodes and its elements.
    group_vessels: Vec<BTreeSet<usize>>,
    group_elements: Vec<Vec<usize>>,
    /// The groups that meet at each node.
    node_groups: Vec<BTreeSet<usize>>,
    /// The groups the seabed (the depth) enters.
    on_seabed: Vec<bool>,
    /// The body of each Vessel node (usize::MAX for other nodes), and the groups at each
    /// body's nodes.
    owner: Vec<usize>,
    body_groups: Vec<BTreeSet<usize>>,
    /// Node axes whose force is given: equations, so a Vessel node's load there is constant.
    given_force: Vec<[bool; 3]>,
    /// The number of elements at each node.
    element_count: Vec<usize>,
    /// The Vessel nodes, in deck order (the rows and columns of K_nodes by three).
    vessels: Vec<usize>,
}

impl<'a> Graph<'a> {
    fn new(system: &'a System) -> Graph<'a> {
        let group = system.element_groups();
        let n_groups = system.elements.len();
        let mut group_vessels = vec![BTreeSet::new(); n_groups];
        let mut group_elements = vec![Vec::new(); n_groups];
        let mut node_groups = vec![BTreeSet::new(); system.nodes.len()];
        let mut element_count = vec![0usize; system.nodes.len()];
        for (i, e) in system.elements.iter().enumerate() {
            group_elements[group[i]].push(i);
            for node in [e.anchor, e.fairlead] {
                if system.nodes[node].kind == NodeKind::Vessel {
                    group_vessels[group[i]].insert(node);
                }
                node_groups[node].insert(group[i]);
                element_count[node] += 1;
            }
        }
        let mut on_seabed = vec![false; n_groups];
        for (i, e) in system.elements.iter().enumerate() {
            if e.properties.anchor_on_seabed
                || seabed_node(system, e.anchor)
                || seabed_node(system, e.fairlead)
            {
                on_seabed[group[i]] = true;
            }
        }
        let mut owner = vec![usize::MAX; system.nodes.len()];
        let mut body_groups = vec![BTreeSet::new(); system.bodies.len()];
        for (b, body) in system.bodies.iter().enumerate() {
            for &k in &body.nodes {
                owner[k] = b;
                body_groups[b].extend(node_groups[k].iter().copied());
            }
        }
        let mut given_force = vec![[false; 3]; system.nodes.len()];
        for eq in &system.equations {
            given_force[eq.node][eq.axis as usize] = true;
        }
        Graph {
            system,
            group,
            group_vessels,
            group_elements,
            node_groups,
            on_seabed,
            owner,
            body_groups,
            given_force,
            element_count,
            vessels: system.vessel_nodes(),
        }
    }

    /// A Vessel node with one element whose vertical force is given: that element's V is it.
    fn alone_at_given_z(&self, node: usize) -> bool {
        self.system.nodes[node].kind == NodeKind::Vessel
            && self.given_force[node][2]
            && self.element_count[node] == 1
    }

    /// A body's force along an axis is constant if each of its nodes' force is given.
    fn all_given(&self, b: usize, axis: usize) -> bool {
        let nodes = &self.system.bodies[b].nodes;
        !nodes.is_empty() && nodes.iter().all(|&v| self.given_force[v][axis])
    }

    /// The groups that body block (i, j) of the coupled stiffness depends on.
    fn block_groups(&self, i: usize, j: usize) -> BTreeSet<usize> {
        if i == j {
            self.body_groups[i].clone()
        } else {
            self.body_groups[i]
                .intersection(&self.body_groups[j])
                .copied()
                .collect()
        }
    }

    /// The groups an output that is not a body's (load or stiffness block) depends on.
    fn groups_of(&self, binding: Binding) -> BTreeSet<usize> {
        let vessels = &self.vessels;
        match binding {
            Binding::VesselLoad { node, axis } if self.given_force[node][axis] => BTreeSet::new(),
            Binding::VesselLoad { node, .. } => self.node_groups[node].clone(),
            Binding::Line {
                element,
                quantity: LineQuantity::V,
            } if self.alone_at_given_z(self.system.elements[element].fairlead) => BTreeSet::new(),
            Binding::Line { element, .. } | Binding::SolvedLength { element } => {
                BTreeSet::from([self.group[element]])
            }
            Binding::NodePosition { node, .. } => self.node_groups[node].clone(),
            Binding::Stiffness { row, .. } if self.given_force[vessels[row / 3]][row % 3] => {
                BTreeSet::new()
            }
            Binding::Stiffness { row, col } => {
                let (a, b) = (vessels[row / 3], vessels[col / 3]);
                self.node_groups[a]
                    .intersection(&self.node_groups[b])
                    .copied()
                    .collect()
            }
            Binding::Ok | Binding::Iterations | Binding::Residual => {
                self.group.iter().copied().collect()
            }
            _ => BTreeSet::new(),
        }
    }
}

/// Whether node `k` may touch the seabed: placed on it (e.g. at `depth`), or a Connect node
/// that may rest on it. A Connect node whose net external load is not downward
/// (M g - rho g B - FZ <= 0: a buoy) never rests there: its lines pull it towards nodes at or
/// above the seabed.
fn seabed_node(system: &System, k: usize) -> bool {
    let env = &system.environment;
    let n = &system.nodes[k];
    if n.iterated[2] {
        let down =
            n.mass * env.g - env.rho * env.g * n.displaced_volume - n.force[2].unwrap_or(0.0);
        n.seabed_contact && down > 0.0
    } else {
        (n.position[2] + env.depth).abs() <= 1e-9 * env.depth
    }
}

/// The variable indices of the knowns: each node's position inputs, each body's pose inputs
/// and reference point, the parameters.
struct Knowns {
    node_inputs: Vec<Vec<usize>>,
    pose_inputs: Vec<Vec<usize>>,
    environment: Vec<usize>,
    depth: Option<usize>,
    reference: Vec<Vec<usize>>,
    /// The length parameter of each element that is not iterated (an iterated length's
    /// parameter is only the solve's initial guess).
    length: Vec<Option<usize>>,
    /// Every Real parameter, the guesses of iterated lengths too.
    real_parameters: Vec<usize>,
}

impl Knowns {
    fn new(system: &System, table: &[Variable]) -> Knowns {
        let n_bodies = system.bodies.len();
        let mut k = Knowns {
            node_inputs: vec![Vec::new(); system.nodes.len()],
            pose_inputs: vec![Vec::new(); n_bodies],
            environment: Vec::new(),
            depth: None,
            reference: vec![Vec::new(); n_bodies],
            length: vec![None; system.elements.len()],
            real_parameters: Vec::new(),
        };
        for (index, v) in table.iter().enumerate() {
            match v.binding {
                Binding::VesselPosition { node, .. } => k.node_inputs[node].push(index),
                Binding::Pose { dof } => k.pose_inputs[dof / 6].push(index),
                Binding::Depth => k.depth = Some(index),
                Binding::Rho | Binding::Gravity => k.environment.push(index),
                Binding::Reference { axis } => k.reference[axis / 3].push(index),
                Binding::Length { element } if !system.elements[element].length_iterated => {
                    k.length[element] = Some(index)
                }
                _ => {}
            }
            if matches!(
                v.binding,
                Binding::Depth
                    | Binding::Rho
                    | Binding::Gravity
                    | Binding::Length { .. }
                    | Binding::Reference { .. }
            ) {
                k.real_parameters.push(index);
            }
        }
        k
    }
}

/// What a set of groups depends on: (inputs, parameters).
fn of_groups(
    graph: &Graph,
    knowns: &Knowns,
    mode: InputMode,
    groups: &BTreeSet<usize>,
) -> (Vec<usize>, Vec<usize>) {
    let mut inputs = BTreeSet::new();
    let mut parameters = BTreeSet::new();
    let mut bodies = BTreeSet::new();
    for &g in groups {
        for &node in &graph.group_vessels[g] {
            match mode {
                InputMode::Nodes => inputs.extend(knowns.node_inputs[node].iter().copied()),
                InputMode::Pose => {
                    bodies.insert(graph.owner[node]);
                }
            }
        }
        for &e in &graph.group_elements[g] {
            parameters.extend(knowns.length[e]);
        }
    }
    if !groups.is_empty() {
        parameters.extend(knowns.environment.iter().copied());
    }
    if groups.iter().any(|&g| graph.on_seabed[g]) {
        parameters.extend(knowns.depth);
    }
    for &b in &bodies {
        inputs.extend(knowns.pose_inputs[b].iter().copied());
        parameters.extend(knowns.reference[b].iter().copied());
    }
    (
        inputs.into_iter().collect(),
        parameters.into_iter().collect(),
    )
}

/// Every output's dependencies, in table order.
pub fn dependencies(
    system: &System,
    mode: InputMode,
    table: &[Variable],
) -> Vec<OutputDependencies> {
    let graph = Graph::new(system);
    let knowns = Knowns::new(system, table);
    // Many outputs share the groups of a body pair (36 stiffness entries, 6 loads).
    let mut by_pair: std::collections::HashMap<(usize, usize), (Vec<usize>, Vec<usize>)> =
        Default::default();
    let mut out = Vec::new();
    for (index, v) in table.iter().enumerate() {
        if v.causality != Causality::Output {
            continue;
        }
        let pair = match (mode, v.binding) {
            (InputMode::Pose, Binding::Stiffness { row, col }) => Some((row, col)),
            (_, Binding::BodyLoad { dof }) => Some((dof, dof)),
            _ => None,
        };
        let (mut inputs, mut parameters) = match pair {
            Some((row, _)) if row % 6 < 3 && graph.all_given(row / 6, row % 6) => {
                (Vec::new(), Vec::new())
            }
            Some((row, col)) => {
                let (i, j) = (row / 6, col / 6);
                by_pair
                    .entry((i, j))
                    .or_insert_with(|| of_groups(&graph, &knowns, mode, &graph.block_groups(i, j)))
                    .clone()
            }
            None => of_groups(&graph, &knowns, mode, &graph.groups_of(v.binding)),
        };
        if matches!(
            v.binding,
            Binding::Ok | Binding::Iterations | Binding::Residual
        ) {
            // The solve as a whole: every input (also of a vessel node no element touches)
            // and every Real parameter, the guesses of iterated lengths too (the path).
            inputs.extend(knowns.node_inputs.iter().flatten().copied());
            inputs.extend(knowns.pose_inputs.iter().flatten().copied());
            inputs.sort_unstable();
            inputs.dedup();
            parameters = knowns.real_parameters.clone();
        }
        out.push(OutputDependencies {
            output: index,
            inputs,
            parameters,
        });
    }
    out
}
