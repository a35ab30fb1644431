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

/// Every output's dependencies, in table order.
pub fn dependencies(
    system: &System,
    mode: InputMode,
    table: &[Variable],
) -> Vec<OutputDependencies> {
    let group = system.element_groups();
    let n_groups = system.elements.len();
    // Per group: its Vessel nodes and its elements.
    let mut group_vessels = vec![BTreeSet::new(); n_groups];
    let mut group_elements = vec![Vec::new(); n_groups];
    for (i, e) in system.elements.iter().enumerate() {
        group_elements[group[i]].push(i);
        for node in [e.anchor, e.fairlead] {
            if system.nodes[node].kind == NodeKind::Vessel {
                group_vessels[group[i]].insert(node);
            }
        }
    }
    // The groups that meet at each node.
    let mut node_groups = vec![BTreeSet::new(); system.nodes.len()];
    for (i, e) in system.elements.iter().enumerate() {
        node_groups[e.anchor].insert(group[i]);
        node_groups[e.fairlead].insert(group[i]);
    }
    let vessels = system.vessel_nodes();
    let all_groups: BTreeSet<usize> = group.iter().copied().collect();
    // The groups the seabed (the depth) enters: a line that may lie on it (its anchor there),
    // a node placed on it (e.g. at `depth`), a Connect node that may rest on it. A Connect node
    // whose net external load is not downward (M g - rho g B - FZ <= 0: a buoy) never rests
    // there: its lines pull it towards nodes at or above the seabed.
    let depth = system.environment.depth;
    let (rho, g) = (system.environment.rho, system.environment.g);
    let seabed_node = |k: usize| {
        let n = &system.nodes[k];
        if n.iterated[2] {
            let down = n.mass * g - rho * g * n.displaced_volume - n.force[2].unwrap_or(0.0);
            n.seabed_contact && down > 0.0
        } else {
            (n.position[2] + depth).abs() <= 1e-9 * depth
        }
    };
    let mut on_seabed = vec![false; n_groups];
    for (i, e) in system.elements.iter().enumerate() {
        if e.properties.anchor_on_seabed || seabed_node(e.anchor) || seabed_node(e.fairlead) {
            on_seabed[group[i]] = true;
        }
    }
    // The body of each Vessel node, and the groups at each body's nodes.
    let n_bodies = system.bodies.len();
    let mut owner = vec![usize::MAX; system.nodes.len()];
    let mut body_groups = vec![BTreeSet::new(); n_bodies];
    for (b, body) in system.bodies.iter().enumerate() {
        for &k in &body.nodes {
            owner[k] = b;
            body_groups[b].extend(node_groups[k].iter().copied());
        }
    }

    // Vessel node axes whose force is given: equations, so their load is constant.
    let mut given_force = vec![[false; 3]; system.nodes.len()];
    for eq in &system.equations {
        given_force[eq.node][eq.axis as usize] = true;
    }
    let mut element_count = vec![0usize; system.nodes.len()];
    for e in &system.elements {
        element_count[e.anchor] += 1;
        element_count[e.fairlead] += 1;
    }
    let alone_at_given_z = |node: usize| {
        system.nodes[node].kind == NodeKind::Vessel
            && given_force[node][2]
            && element_count[node] == 1
    };
    // A body's force along an axis is constant if each of its nodes' force is given.
    let all_given = |b: usize, axis: usize| {
        let nodes = &system.bodies[b].nodes;
        !nodes.is_empty() && nodes.iter().all(|&v| given_force[v][axis])
    };
    // Variable indices of each node's position inputs, each body's pose inputs and reference
    // point, the parameters.
    let mut node_inputs = vec![Vec::new(); system.nodes.len()];
    let mut pose_inputs = vec![Vec::new(); n_bodies];
    let mut environment = Vec::new();
    let mut depth_parameter = None;
    let mut reference = vec![Vec::new(); n_bodies];
    let mut length_parameter = vec![None; system.elements.len()];
    for (index, v) in table.iter().enumerate() {
        match v.binding {
            Binding::VesselPosition { node, .. } => node_inputs[node].push(index),
            Binding::Pose { dof } => pose_inputs[dof / 6].push(index),
            Binding::Depth => depth_parameter = Some(index),
            Binding::Rho | Binding::Gravity => environment.push(index),
            Binding::Reference { axis } => reference[axis / 3].push(index),
            // An iterated length's parameter is only the solve's initial guess.
            Binding::Length { element } if !system.elements[element].length_iterated => {
                length_parameter[element] = Some(index)
            }
            _ => {}
        }
    }

    // What a set of groups depends on.
    let of_groups = |groups: &BTreeSet<usize>| -> (Vec<usize>, Vec<usize>) {
        let mut inputs = BTreeSet::new();
        let mut parameters = BTreeSet::new();
        let mut bodies = BTreeSet::new();
        for &g in groups {
            for &node in &group_vessels[g] {
                match mode {
                    InputMode::Nodes => inputs.extend(node_inputs[node].iter().copied()),
                    InputMode::Pose => {
                        bodies.insert(owner[node]);
                    }
                }
            }
            for &e in &group_elements[g] {
                parameters.extend(length_parameter[e]);
            }
        }
        if !groups.is_empty() {
            parameters.extend(environment.iter().copied());
        }
        if groups.iter().any(|&g| on_seabed[g]) {
            parameters.extend(depth_parameter);
        }
        for &b in &bodies {
            inputs.extend(pose_inputs[b].iter().copied());
            parameters.extend(reference[b].iter().copied());
        }
        (
            inputs.into_iter().collect(),
            parameters.into_iter().collect(),
        )
    };
    let node_group = |node: usize| node_groups[node].clone();
    // The groups that body block (i, j) of the coupled stiffness depends on.
    let block_groups = |i: usize, j: usize| -> BTreeSet<usize> {
        if i == j {
            body_groups[i].clone()
        } else {
            body_groups[i]
                .intersection(&body_groups[j])
                .copied()
                .collect()
        }
    };
    // Many outputs share the groups of a body pair (36 stiffness entries, 6 loads).
    let mut by_pair: std::collections::HashMap<(usize, usize), (Vec<usize>, Vec<usize>)> =
        Default::default();
    let mut of_pair = |i: usize, j: usize| {
        by_pair
            .entry((i, j))
            .or_insert_with(|| of_groups(&block_groups(i, j)))
            .clone()
    };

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
            Some((row, _)) if row % 6 < 3 && all_given(row / 6, row % 6) => {
                (Vec::new(), Vec::new())
            }
            Some((row, col)) => of_pair(row / 6, col / 6),
            None => {
                let groups: BTreeSet<usize> = match v.binding {
                    Binding::VesselLoad { node, axis } if given_force[node][axis] => {
                        BTreeSet::new()
                    }
                    Binding::VesselLoad { node, .. } => node_group(node),
                    Binding::Line {
                        element,
                        quantity: LineQuantity::V,
                    } if alone_at_given_z(system.elements[element].fairlead) => BTreeSet::new(),
                    Binding::Line { element, .. } | Binding::SolvedLength { element } => {
                        BTreeSet::from([group[element]])
                    }
                    Binding::NodePosition { node, .. } => node_group(node),
                    Binding::Stiffness { row, .. } if given_force[vessels[row / 3]][row % 3] => {
                        BTreeSet::new()
                    }
                    Binding::Stiffness { row, col } => {
                        let (a, b) = (vessels[row / 3], vessels[col / 3]);
                        node_groups[a]
                            .intersection(&node_groups[b])
                            .copied()
                            .collect()
                    }
                    Binding::Ok | Binding::Iterations | Binding::Residual => all_groups.clone(),
                    _ => BTreeSet::new(),
                };
                of_groups(&groups)
            }
        };
        if matches!(
            v.binding,
            Binding::Ok | Binding::Iterations | Binding::Residual
        ) {
            // The solve as a whole: every input (also of a vessel node no element touches).
            inputs.extend(node_inputs.iter().flatten().copied());
            inputs.extend(pose_inputs.iter().flatten().copied());
            inputs.sort_unstable();
            inputs.dedup();
            // ... and every Real parameter, the guesses of iterated lengths too (the path).
            parameters = table
                .iter()
                .enumerate()
                .filter(|(_, v)| {
                    matches!(
                        v.binding,
                        Binding::Depth
                            | Binding::Rho
                            | Binding::Gravity
                            | Binding::Length { .. }
                            | Binding::Reference { .. }
                    )
                })
                .map(|(i, _)| i)
                .collect();
        }
        out.push(OutputDependencies {
            output: index,
            inputs,
            parameters,
        });
    }
    out
}
