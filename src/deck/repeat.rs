//! MAP++'s `repeat A B ...`: copies of the whole pattern, rotated about the z axis.

use super::types::{Deck, Value};

impl Deck {
    /// The deck with every `repeat` angle applied: for each angle a [deg], in order, a copy of
    /// every node and line, rotated about the global z axis. Copies keep the kind, M, B, z
    /// (fixed, iterated or `depth`), line type, length and flags; ids continue the numbering
    /// (original nodes 1..n, first copy n+1..2n, ...), and copied lines join the copied
    /// nodes, and a copied Vessel node belongs to its original's body (BODIES). The result has
    /// no repeat angles left, so expanding it again changes nothing.
    ///
    /// Sense of rotation: MAP++'s (`expand_node_position_z` in mapinit.c),
    /// x' = x·cos a + y·sin a, y' = −x·sin a + y·cos a, i.e. clockwise seen from above, so
    /// that line k here is MAP++'s line k. For `repeat 240 120` the copy at 240° lands at
    /// azimuth +120°. The same rotation turns fixed (FX, FY) and iterated guesses.
    ///
    /// MAP++ rounds the copied coordinates to 1e-4 m (it prints them into a new deck line);
    /// msqs does not round, so its copies are exact rotations.
    ///
    /// An (X, Y) or (FX, FY) pair rotates only when both are fixed or both iterated; an
    /// iterated pair keeps its guesses only when both have one. [`super::parse`] rejects a
    /// deck with `repeat` and a mixed pair; a hand-built deck's mixed pair is copied
    /// unrotated.
    pub fn expand_repeats(&self) -> Deck {
        let mut out = self.clone();
        out.options.repeat_angles_deg.clear();
        let n = self.nodes.len();
        for (k, angle) in self.options.repeat_angles_deg.iter().enumerate() {
            let (sin, cos) = angle.to_radians().sin_cos();
            let offset = (k + 1) * n;
            for node in &self.nodes {
                let mut copy = node.clone();
                copy.id = out.nodes.len() + 1;
                (copy.x, copy.y) = rotate(node.x, node.y, cos, sin);
                (copy.fx, copy.fy) = rotate(node.fx, node.fy, cos, sin);
                out.nodes.push(copy);
            }
            for line in &self.lines {
                let mut copy = line.clone();
                copy.id = out.lines.len() + 1;
                copy.anchor = line.anchor + offset;
                copy.fairlead = line.fairlead + offset;
                out.lines.push(copy);
            }
            // A copy of a Vessel node moves with its original's body.
            for (body, original) in out.bodies.iter_mut().zip(&self.bodies) {
                body.nodes
                    .extend(original.nodes.iter().map(|&node| node + offset));
            }
        }
        out
    }
}

/// MAP++'s rotation of a horizontal pair (clockwise by the angle whose cos and sin are given).
fn rotate(x: Value, y: Value, cos: f64, sin: f64) -> (Value, Value) {
    let turn = |x: f64, y: f64| (x * cos + y * sin, -x * sin + y * cos);
    match (x, y) {
        (Value::Fixed(x), Value::Fixed(y)) => {
            let (x, y) = turn(x, y);
            (Value::Fixed(x), Value::Fixed(y))
        }
        (Value::Iterated { guess: Some(x) }, Value::Iterated { guess: Some(y) }) => {
            let (x, y) = turn(x, y);
            (
                Value::Iterated { guess: Some(x) },
                Value::Iterated { guess: Some(y) },
            )
        }
        (Value::Iterated { .. }, Value::Iterated { .. }) => (
            Value::Iterated { guess: None },
            Value::Iterated { guess: None },
        ),
        mixed => mixed,
    }
}
