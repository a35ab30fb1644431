//! The FMU's ModelStructure: which inputs (and, at initialization, which parameters) each
//! output depends on, from the node graph.
//!
//! The outer solve couples elements only through Connect nodes (their positions, and the
//! iterated lengths of the elements there, are solved together); a Fix or Vessel node is
//! prescribed and separates what meets there. So the elements fall into groups, the connected
//! components of the graph whose edges are elements and whose joints are Connect nodes; an
//! element's results depend on the vessel positions of its group's Vessel nodes, on its
//! group's unstretched lengths and on the environment (depth, rho, g), and on nothing else.
//! A vessel node's load is the sum over the elements attached to it, so it depends on each of
//! their groups; K_nodes[a, b] = -dF_a/dx_b is structurally zero unless a group holds both a
//! and b. With pose inputs every vessel node moves with every pose coordinate, so a group with
//! a Vessel node depends on all six (and on the reference point). `solver.*` describe the
//! whole solve and depend on everything. A Vessel node axis whose external force the deck
//! gives (the paper's Fig. 4: FZ = 500000 at the fairleads, with `#` lengths to satisfy it) is
//! an equation of the solve: its load is that force whatever the inputs, so it and its row of
//! K_nodes depend on nothing; so does V of an element that is alone at such a node (its V is
//! that force), and the platform force along an axis where every vessel node's force is given
//! (and that row of K_body).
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

/// The element groups coupled through Connect nodes: group index per element.
pub fn element_groups(system: &System) -> Vec<usize> {
    let n = system.elements.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    // The first element seen at each Connect node; every later one joins its group.
    let mut first_at = vec![None; system.nodes.len()];
    for (i, e) in system.elements.iter().enumerate() {
        for node in [e.anchor, e.fairlead] {
            if system.nodes[node].kind != NodeKind::Connect {
                continue;
            }
            match first_at[node] {
                None => first_at[node] = Some(i),
                Some(j) => {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a] = b;
                }
            }
        }
    }
    (0..n).map(|i| root(&mut parent, i)).collect()
}

/// Every output's dependencies, in table order.
pub fn dependencies(
    system: &System,
    mode: InputMode,
    table: &[Variable],
) -> Vec<OutputDependencies> {
    let group = element_groups(system);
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
    let vessel_groups: BTreeSet<usize> = vessels
        .iter()
        .flat_map(|&v| node_groups[v].iter().copied())
        .collect();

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
    // The platform's force along an axis is constant if every vessel node's force is given.
    let all_given =
        |axis: usize| !vessels.is_empty() && vessels.iter().all(|&v| given_force[v][axis]);
    // Variable indices of each node's position inputs, the pose inputs, the parameters.
    let mut node_inputs = vec![Vec::new(); system.nodes.len()];
    let mut pose_inputs = Vec::new();
    let mut environment = Vec::new();
    let mut reference = Vec::new();
    let mut length_parameter = vec![None; system.elements.len()];
    for (index, v) in table.iter().enumerate() {
        match v.binding {
            Binding::VesselPosition { node, .. } => node_inputs[node].push(index),
            Binding::Pose { .. } => pose_inputs.push(index),
            Binding::Depth | Binding::Rho | Binding::Gravity => environment.push(index),
            Binding::Reference { .. } => reference.push(index),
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
        let mut moves = false;
        for &g in groups {
            for &node in &group_vessels[g] {
                moves = true;
                inputs.extend(node_inputs[node].iter().copied());
            }
            for &e in &group_elements[g] {
                parameters.extend(length_parameter[e]);
            }
        }
        if !groups.is_empty() {
            parameters.extend(environment.iter().copied());
        }
        if moves && mode == InputMode::Pose {
            inputs.extend(pose_inputs.iter().copied());
            parameters.extend(reference.iter().copied());
        }
        (
            inputs.into_iter().collect(),
            parameters.into_iter().collect(),
        )
    };
    let node_group = |node: usize| node_groups[node].clone();

    let mut out = Vec::new();
    for (index, v) in table.iter().enumerate() {
        if v.causality != Causality::Output {
            continue;
        }
        let groups: BTreeSet<usize> = match v.binding {
            Binding::VesselLoad { node, axis } if given_force[node][axis] => BTreeSet::new(),
            Binding::VesselLoad { node, .. } => node_group(node),
            Binding::Line {
                element,
                quantity: LineQuantity::V,
            } if alone_at_given_z(system.elements[element].fairlead) => BTreeSet::new(),
            Binding::Line { element, .. } | Binding::SolvedLength { element } => {
                BTreeSet::from([group[element]])
            }
            Binding::NodePosition { node, .. } => node_group(node),
            Binding::Stiffness { row, col } => match mode {
                InputMode::Nodes if given_force[vessels[row / 3]][row % 3] => BTreeSet::new(),
                InputMode::Nodes => {
                    let (a, b) = (vessels[row / 3], vessels[col / 3]);
                    node_groups[a]
                        .intersection(&node_groups[b])
                        .copied()
                        .collect()
                }
                InputMode::Pose if row < 3 && all_given(row) => BTreeSet::new(),
                InputMode::Pose => vessel_groups.clone(),
            },
            Binding::BodyLoad { dof } if dof < 3 && all_given(dof) => BTreeSet::new(),
            Binding::BodyLoad { .. } => vessel_groups.clone(),
            Binding::Ok | Binding::Iterations | Binding::Residual => all_groups.clone(),
            _ => BTreeSet::new(),
        };
        let (mut inputs, mut parameters) = of_groups(&groups);
        if matches!(
            v.binding,
            Binding::Ok | Binding::Iterations | Binding::Residual
        ) {
            // The solve as a whole: every input (also of a vessel node no element touches).
            inputs.extend(node_inputs.iter().flatten().copied());
            inputs.extend(pose_inputs.iter().copied());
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
