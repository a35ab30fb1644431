//! The farm deck's nodes and lines in deck order, as they are laid out and before they are
//! written as text.

use crate::deck::{NodeKind, Value};

use super::BodyInfo;

/// A node of the farm deck.
pub(super) struct OutNode {
    pub kind: NodeKind,
    pub xyz: [Value; 3],
    /// Mass [kg] and displaced volume [m^3].
    pub mass: f64,
    pub volume: f64,
    /// External force, as the deck gives it [N].
    pub force: [Value; 3],
}

impl OutNode {
    /// Its position as written (guesses for `#` coordinates) [m].
    pub fn position(&self) -> [f64; 3] {
        self.xyz.map(|v| v.number().unwrap_or(0.0))
    }
}

/// A line of the farm deck.
pub(super) struct OutLine {
    /// Index into the platform deck's line types.
    pub line_type: usize,
    /// Unstretched length [m].
    pub length: Value,
    /// 0-based node indices.
    pub anchor: usize,
    pub fairlead: usize,
    pub flags: Vec<String>,
}

/// The farm deck as it is laid out.
#[derive(Default)]
pub(super) struct OutDeck {
    pub nodes: Vec<OutNode>,
    pub lines: Vec<OutLine>,
    pub bodies: Vec<BodyInfo>,
    /// Per body, the farm index of each platform node (`None`: not copied).
    pub node_maps: Vec<Vec<Option<usize>>>,
}

impl OutDeck {
    /// Adds `node`; its index.
    pub fn push_node(&mut self, node: OutNode) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    /// The nodes of one kind.
    pub fn count(&self, kind: NodeKind) -> usize {
        self.nodes.iter().filter(|n| n.kind == kind).count()
    }
}
