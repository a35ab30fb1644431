//! How far the farm's bodies are from balance at rest: every line's element solve at the
//! positions as written, summed per body, next to the lone platform's.

use crate::catenary::LineProperties;
use crate::deck::NodeKind;

use super::error::FarmError;
use super::layout::Layout;
use super::out::{OutLine, OutNode};
use super::rest::at_rest;
use super::{Balance, BodyInfo};

impl Layout<'_> {
    /// Each body's load at rest from its lines' element solves (positions as written).
    pub fn balance(
        &self,
        nodes: &[OutNode],
        lines: &[OutLine],
        bodies: &[BodyInfo],
    ) -> Result<Balance, FarmError> {
        let forces = self.node_forces(nodes, lines)?;
        let load = |ids: &[usize], reference: [f64; 3]| {
            let mut l = [0.0; 3];
            for &id in ids {
                let f = forces[id - 1];
                l[0] += f[0];
                l[1] += f[1];
                l[2] += f[2];
            }
            let mut mz = 0.0;
            for &id in ids {
                let f = forces[id - 1];
                let p = nodes[id - 1].position();
                mz += (p[0] - reference[0]) * f[1] - (p[1] - reference[1]) * f[0];
            }
            (l[0].hypot(l[1]), mz, l[2])
        };
        let mut b = Balance {
            max_horizontal: 0.0,
            max_yaw: 0.0,
            platform_horizontal: 0.0,
            platform_yaw: 0.0,
            min_vertical: f64::INFINITY,
            max_vertical: f64::NEG_INFINITY,
            platform_vertical: 0.0,
        };
        for body in bodies {
            let (h, mz, fz) = load(&body.nodes, body.reference);
            b.max_horizontal = b.max_horizontal.max(h);
            b.max_yaw = b.max_yaw.max(mz.abs());
            b.min_vertical = b.min_vertical.min(fz);
            b.max_vertical = b.max_vertical.max(fz);
        }
        let (f, mz) = self.lone_platform_load()?;
        b.platform_horizontal = f[0].hypot(f[1]);
        b.platform_yaw = mz.abs();
        b.platform_vertical = f[2];
        Ok(b)
    }

    /// The lines' force on every node of the farm deck [N].
    fn node_forces(
        &self,
        nodes: &[OutNode],
        lines: &[OutLine],
    ) -> Result<Vec<[f64; 3]>, FarmError> {
        let pl = self.platform;
        let depth = self.depth();
        let mut forces = vec![[0.0; 3]; nodes.len()];
        for line in lines {
            let t = &pl.deck.line_types[line.line_type];
            let (a, f) = (
                nodes[line.anchor].position(),
                nodes[line.fairlead].position(),
            );
            let anchor_fixed = nodes[line.anchor].kind != NodeKind::Connect;
            let p = LineProperties {
                L: line.length.number().unwrap_or(0.0),
                EA: t.axial_stiffness(),
                W: t.weight_per_length(pl.env.rho, pl.env.g),
                CB: t.seabed_friction,
                anchor_on_seabed: anchor_fixed
                    && !line.flags.iter().any(|f| f == "omit_contact")
                    && (a[2] + depth).abs() <= 1e-9 * depth,
            };
            let s = at_rest(a, f, &p)?;
            let (ff, fa) = (s.fairlead_force(), s.anchor_force());
            for k in 0..3 {
                forces[line.fairlead][k] += ff[k];
                forces[line.anchor][k] += fa[k];
            }
        }
        Ok(forces)
    }

    /// The lone platform's load at rest: the force [N] and the yaw moment about its
    /// reference point [N m].
    fn lone_platform_load(&self) -> Result<([f64; 3], f64), FarmError> {
        let pl = self.platform;
        let mut f = [0.0; 3];
        let mut mz = 0.0;
        for (i, line) in pl.deck.lines.iter().enumerate() {
            let s = at_rest(
                pl.positions[line.anchor],
                pl.positions[line.fairlead],
                &pl.props[i],
            )?;
            for (node, force) in [
                (line.fairlead, s.fairlead_force()),
                (line.anchor, s.anchor_force()),
            ] {
                if pl.deck.nodes[node].kind == NodeKind::Vessel {
                    let p = pl.positions[node];
                    for k in 0..3 {
                        f[k] += force[k];
                    }
                    mz += p[0] * force[1] - p[1] * force[0];
                }
            }
        }
        Ok((f, mz))
    }
}
