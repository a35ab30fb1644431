//! Laying the farm out at its spacing: every platform copied to its place without the lines
//! its neighbours replace, then the shared lines (with their buoys) and shared anchors added
//! between neighbours, and what was made summed up.

use crate::deck::{self, Height, NodeKind, Value};
use crate::numfmt::Eng;

use super::error::FarmError;
use super::layout::Layout;
use super::out::{OutDeck, OutLine, OutNode};
use super::rest;
use super::written::{num, r6};
use super::{
    BodyInfo, Farm, GridAxis, LineKind, Link, Sizing, Summary, BUOY_LIFT_FRACTION,
    BUOY_MASS_FRACTION, EAST, NORTH, WEST,
};

/// How many lines and anchors of each kind the farm has.
#[derive(Default)]
struct Counts {
    anchor_lines: usize,
    shared_lines: usize,
    shared_anchors: usize,
    shared_anchor_lines: usize,
    buoys: usize,
}

impl Layout<'_> {
    /// Lays the farm out at `spacing` [m] and writes it.
    pub fn build(&self, spacing: f64, spacing_rule: String) -> Result<Farm, FarmError> {
        let (rows, cols) = (self.spec.rows, self.spec.cols);
        let mut out = OutDeck::default();
        let copied = self.copy_platforms(spacing, &mut out);
        let mut counts = Counts {
            anchor_lines: copied.iter().sum(),
            ..Counts::default()
        };
        let mut sizing = self.platform_sizing(&copied)?;
        for (link, axis) in self.link.into_iter().zip([GridAxis::X, GridAxis::Y]) {
            let pairs = self.pairs(axis, link);
            if pairs.is_empty() {
                continue;
            }
            let parts = match link {
                Link::SharedLine => self.add_shared_lines(axis, spacing, &pairs, &mut out)?,
                Link::SharedAnchor => self.add_shared_anchors(axis, spacing, &pairs, &mut out)?,
                Link::None => Vec::new(),
            };
            for mut part in parts {
                part.count = pairs.len();
                sizing.push(part);
            }
            match link {
                Link::SharedLine => {
                    counts.shared_lines += pairs.len();
                    if self.spec.buoys {
                        counts.buoys += pairs.len();
                    }
                }
                Link::SharedAnchor => {
                    counts.shared_anchors += pairs.len();
                    counts.shared_anchor_lines += 2 * pairs.len();
                }
                Link::None => {}
            }
        }
        if out.nodes.len() > deck::MAX_NODES || out.lines.len() > deck::MAX_LINES {
            return Err(FarmError::TooLarge {
                rows,
                cols,
                nodes: out.nodes.len(),
                lines: out.lines.len(),
            });
        }
        let summary = self.summary(spacing, spacing_rule, counts, sizing, &mut out)?;
        let deck = self.write(&summary, &out.nodes, &out.lines);
        Ok(Farm { deck, summary })
    }

    /// Whether the body at row `r`, column `c` has a neighbour in direction `d` that it is
    /// joined to (and so does not keep its line that way).
    fn joined(&self, r: usize, c: usize, d: usize) -> bool {
        let (rows, cols) = (self.spec.rows, self.spec.cols);
        match d {
            EAST => c + 1 < cols && self.link[0] != Link::None,
            WEST => c > 0 && self.link[0] != Link::None,
            NORTH => r + 1 < rows && self.link[1] != Link::None,
            _ => r > 0 && self.link[1] != Link::None,
        }
    }

    /// Every platform copied to its place, row by row, without the lines its neighbours
    /// replace; per platform line, how many times it was copied.
    fn copy_platforms(&self, spacing: f64, out: &mut OutDeck) -> Vec<usize> {
        let mut copied = vec![0usize; self.platform.deck.lines.len()];
        for r in 0..self.spec.rows {
            for c in 0..self.spec.cols {
                self.copy_platform(r, c, spacing, out, &mut copied);
            }
        }
        copied
    }

    /// The platform at row `r`, column `c`: its nodes that a kept line uses and its Vessel
    /// nodes, its kept lines, and its body.
    fn copy_platform(
        &self,
        r: usize,
        c: usize,
        spacing: f64,
        out: &mut OutDeck,
        copied: &mut [usize],
    ) {
        let pl = self.platform;
        let depth = self.depth();
        let reference = self.reference(r, c, spacing);
        let replaced: Vec<usize> = (0..4)
            .filter(|&d| self.joined(r, c, d))
            .map(|d| self.facing[d].unwrap())
            .collect();
        // A platform node is copied if a copied line uses it or it is a Vessel node.
        let mut used = vec![false; pl.deck.nodes.len()];
        for (i, line) in pl.deck.lines.iter().enumerate() {
            if !replaced.contains(&i) {
                used[line.anchor] = true;
                used[line.fairlead] = true;
            }
        }
        let mut map = vec![None; pl.deck.nodes.len()];
        let mut vessel_ids = Vec::new();
        for (k, node) in pl.deck.nodes.iter().enumerate() {
            if !(used[k] || node.kind == NodeKind::Vessel) {
                continue;
            }
            let p = pl.positions[k];
            let shift = |v: Value, base: f64, off: f64| match v {
                Value::Fixed(x) => Value::Fixed(r6(x + off)),
                Value::Iterated { .. } => Value::Iterated {
                    guess: Some(r6(base + off)),
                },
            };
            let z = match node.z {
                Height::Depth => Value::Fixed(-depth),
                Height::Value(v) => shift(v, p[2], 0.0),
            };
            let index = out.push_node(OutNode {
                kind: node.kind,
                xyz: [
                    shift(node.x, p[0], reference[0]),
                    shift(node.y, p[1], reference[1]),
                    z,
                ],
                mass: node.mass,
                volume: node.displaced_volume,
                force: [node.fx, node.fy, node.fz],
            });
            map[k] = Some(index);
            if node.kind == NodeKind::Vessel {
                vessel_ids.push(index + 1);
            }
        }
        for (i, line) in pl.deck.lines.iter().enumerate() {
            if replaced.contains(&i) {
                continue;
            }
            copied[i] += 1;
            out.lines.push(OutLine {
                line_type: line.line_type,
                length: line.unstretched_length,
                anchor: map[line.anchor].unwrap(),
                fairlead: map[line.fairlead].unwrap(),
                flags: line.flags.clone(),
            });
        }
        out.bodies.push(BodyInfo {
            id: r * self.spec.cols + c + 1,
            row: r,
            col: c,
            reference,
            nodes: vessel_ids,
        });
        out.node_maps.push(map);
    }

    /// The sizing of the platform lines as they are copied (the outside anchor lines).
    fn platform_sizing(&self, copied: &[usize]) -> Result<Vec<Sizing>, FarmError> {
        let pl = self.platform;
        let mut sizing = Vec::new();
        for (i, &count) in copied.iter().enumerate() {
            if count == 0 || pl.simple(i).is_none() {
                continue;
            }
            let (s, f) = pl.simple_at_rest(i)?;
            sizing.push(Sizing {
                count,
                H: f[0].hypot(f[1]),
                ..rest::sizing(
                    LineKind::Platform,
                    None,
                    pl.deck.lines[i].id,
                    &s,
                    f[0].hypot(f[1]),
                )
            });
        }
        Ok(sizing)
    }

    /// The pairs of neighbours (body indices, lower first) along `axis` joined by `link`.
    fn pairs(&self, axis: GridAxis, link: Link) -> Vec<(usize, usize)> {
        let (rows, cols) = (self.spec.rows, self.spec.cols);
        match (axis, link) {
            (_, Link::None) => Vec::new(),
            (GridAxis::X, _) => (0..rows)
                .flat_map(|r| (0..cols - 1).map(move |c| (r * cols + c, r * cols + c + 1)))
                .collect(),
            (GridAxis::Y, _) => (0..rows - 1)
                .flat_map(|r| (0..cols).map(move |c| (r * cols + c, (r + 1) * cols + c)))
                .collect(),
        }
    }

    /// The facing lines of `axis` (the lower body's, the upper body's) and their Vessel nodes.
    fn facing_pair(&self, axis: GridAxis) -> ((usize, usize), (usize, usize)) {
        let (da, db) = Self::directions(axis);
        let (ia, ib) = (self.facing[da].unwrap(), self.facing[db].unwrap());
        let pl = self.platform;
        ((ia, ib), (pl.vessel_of(ia), pl.vessel_of(ib)))
    }

    /// A shared line (with its buoy) between each pair along `axis`; the sizing of its parts.
    fn add_shared_lines(
        &self,
        axis: GridAxis,
        spacing: f64,
        pairs: &[(usize, usize)],
        out: &mut OutDeck,
    ) -> Result<Vec<Sizing>, FarmError> {
        let pl = self.platform;
        let ((ia, _), (va, vb)) = self.facing_pair(axis);
        let sized = self.size_shared(axis, spacing, self.spec.buoys)?;
        let line_type = pl.deck.lines[ia].line_type;
        let flags = &pl.deck.lines[ia].flags;
        let line = |length: f64, anchor: usize, fairlead: usize| OutLine {
            line_type,
            length: Value::Fixed(length),
            anchor,
            fairlead,
            flags: flags.clone(),
        };
        for &(a, b) in pairs {
            let na = out.node_maps[a][va].unwrap();
            let nb = out.node_maps[b][vb].unwrap();
            match &sized.buoy {
                None => out.lines.push(line(sized.parts[0].length, na, nb)),
                Some((info, offset)) => {
                    let pa = out.nodes[na].position();
                    let at = [r6(pa[0] + offset[0]), r6(pa[1] + offset[1]), info.z];
                    let buoy = out.push_node(OutNode {
                        kind: NodeKind::Connect,
                        xyz: at.map(|v| Value::Iterated { guess: Some(v) }),
                        mass: info.mass,
                        volume: info.volume,
                        force: [Value::Fixed(0.0); 3],
                    });
                    for (k, fair) in [na, nb].into_iter().enumerate() {
                        out.lines.push(line(sized.parts[k].length, buoy, fair));
                    }
                }
            }
        }
        Ok(sized.parts)
    }

    /// An anchor shared by each pair along `axis`, and the two lines to it; their sizing.
    fn add_shared_anchors(
        &self,
        axis: GridAxis,
        spacing: f64,
        pairs: &[(usize, usize)],
        out: &mut OutDeck,
    ) -> Result<Vec<Sizing>, FarmError> {
        let pl = self.platform;
        let ((ia, ib), (va, vb)) = self.facing_pair(axis);
        let sized = self.size_shared_anchor(axis, spacing)?;
        for &(a, b) in pairs {
            let anchor_at = self.shared_anchor_position(axis, out.bodies[a].reference, spacing);
            let anchor = out.push_node(OutNode {
                kind: NodeKind::Fix,
                xyz: anchor_at.map(Value::Fixed),
                mass: 0.0,
                volume: 0.0,
                force: [Value::Iterated { guess: None }; 3],
            });
            for (k, (body, v, i)) in [(a, va, ia), (b, vb, ib)].into_iter().enumerate() {
                out.lines.push(OutLine {
                    line_type: pl.deck.lines[i].line_type,
                    length: Value::Fixed(sized[k].length),
                    anchor,
                    fairlead: out.node_maps[body][v].unwrap(),
                    flags: pl.deck.lines[i].flags.clone(),
                });
            }
        }
        Ok(Vec::from(sized))
    }

    /// What the user should know about the farm: the platform's notes, anchors off the
    /// seabed, how the buoys are sized.
    fn notes(&self, out: &OutDeck) -> Vec<String> {
        let depth = self.depth();
        let mut notes = self.platform.notes.clone();
        let deepest = out
            .nodes
            .iter()
            .filter(|n| n.kind == NodeKind::Fix)
            .map(|n| n.position()[2])
            .fold(0.0, f64::min);
        if (deepest + depth).abs() > 1e-9 * depth {
            notes.push(format!(
                "the deepest anchor is at z = {} m, not at the seabed (z = -{} m): solve the \
                 deck with a water depth of {} m",
                Eng(deepest),
                Eng(depth),
                num(depth)
            ));
        }
        if self.spec.buoys {
            notes.push(format!(
                "each buoy's net lift is {} % of the submerged weight of a line as long as the \
                 span, its mass {} of the water it displaces",
                BUOY_LIFT_FRACTION * 100.0,
                BUOY_MASS_FRACTION
            ));
        }
        notes
    }

    /// The summary of the farm laid out in `out` (its bodies moved into it).
    fn summary(
        &self,
        spacing: f64,
        spacing_rule: String,
        counts: Counts,
        sizing: Vec<Sizing>,
        out: &mut OutDeck,
    ) -> Result<Summary, FarmError> {
        let pl = self.platform;
        let rest_known = !pl.has_connect
            && pl
                .deck
                .lines
                .iter()
                .all(|l| !l.unstretched_length.is_iterated());
        let balance = if rest_known {
            Some(self.balance(&out.nodes, &out.lines, &out.bodies)?)
        } else {
            None
        };
        Ok(Summary {
            rows: self.spec.rows,
            cols: self.spec.cols,
            platform: pl.description.clone(),
            spacing,
            spacing_rule,
            depth: self.depth(),
            rho: pl.env.rho,
            g: pl.env.g,
            link_x: self.link[0],
            link_y: self.link[1],
            anchor_lines: counts.anchor_lines,
            shared_lines: counts.shared_lines,
            shared_anchors: counts.shared_anchors,
            shared_anchor_lines: counts.shared_anchor_lines,
            buoys: counts.buoys,
            nodes: out.nodes.len(),
            vessel_nodes: out.count(NodeKind::Vessel),
            fix_nodes: out.count(NodeKind::Fix),
            connect_nodes: out.count(NodeKind::Connect),
            elements: out.lines.len(),
            notes: self.notes(out),
            bodies: std::mem::take(&mut out.bodies),
            sizing,
            balance,
        })
    }
}
