//! A system built node by node and element by element, without a deck: every Connect node
//! free in x, y and z with zero given force and seabed contact, every other node fixed.

use crate::catenary::LineProperties;
use crate::deck::NodeKind;
use crate::model::{Axis, Element, Environment, Equation, Node, SolverSettings, System, Unknown};

/// The system of a scene, as it is built.
pub(super) struct Builder {
    depth: f64,
    nodes: Vec<Node>,
    elements: Vec<Element>,
}

impl Builder {
    /// An empty system in water `depth` [m] deep.
    pub fn new(depth: f64) -> Builder {
        Builder {
            depth,
            nodes: Vec::new(),
            elements: Vec::new(),
        }
    }

    /// Adds a node at `position` [m] of `mass` [kg] and displaced `volume` [m^3]; its index.
    pub fn node(&mut self, kind: NodeKind, position: [f64; 3], mass: f64, volume: f64) -> usize {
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

    /// Adds an element from node `anchor` to node `fairlead` (indices) of length L [m],
    /// stiffness EA [N], weight W [N/m] and seabed friction CB; its anchor is on the seabed
    /// when it is a fixed node at z = -depth.
    #[allow(clippy::too_many_arguments, non_snake_case)] // L, EA, W, CB: the paper's symbols
    pub fn element(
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

    /// The system, with its unknowns and equations listed.
    pub fn build(self) -> System {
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
            .filter(|&i| self.nodes[i].kind == NodeKind::Vessel)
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
