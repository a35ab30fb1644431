//! Sizing the lines that join neighbours: a shared line from fairlead to fairlead (with or
//! without a midspan buoy) and the two lines to a shared anchor, each to the horizontal
//! tension at rest of the platform line it replaces.

use crate::catenary::LineProperties;
use crate::element::ElementSolution;
use crate::numfmt::Eng;

use super::error::FarmError;
use super::layout::Layout;
use super::rest::{at_rest, lowest_z, size_length, sizing};
use super::written::r6;
use super::{
    Buoy, GridAxis, LineKind, Sizing, BUOY_LIFT_FRACTION, BUOY_MASS_FRACTION,
    MIN_CLEARANCE_FRACTION,
};

/// A shared line's (or pair of halves') rest state.
pub(super) struct SharedSized {
    /// Without a buoy: one element; with: the two halves (to the A and the B fairlead).
    pub parts: Vec<Sizing>,
    /// The buoy's plan position relative to fairlead A, and its z.
    pub buoy: Option<(Buoy, [f64; 2])>,
    /// The lowest clearance above the seabed [m] and the drop it is measured against.
    pub clearance: f64,
    pub drop: f64,
}

/// The two ends of a shared line along `axis` and what it is sized for.
struct SharedEnds {
    axis: GridAxis,
    /// The fairleads of the lower (A) and upper (B) body [m].
    pa: [f64; 3],
    pb: [f64; 3],
    /// The platform lines the line replaces (their deck ids).
    ids: (usize, usize),
    /// The horizontal tension to size for [N].
    target: f64,
    props: LineProperties,
    /// The fairlead-to-fairlead span [m] and the drop from the lower fairlead to
    /// the seabed [m].
    l: f64,
    drop: f64,
    /// The line in words, for messages.
    what: String,
}

/// A midspan buoy sized for a shared line of span `l` [m] and weight `W` [N/m] in water of
/// density `rho` [kg/m^3] under gravity `g` [m/s^2]: net lift [`BUOY_LIFT_FRACTION`] of the
/// span's line weight, volume rounded up to 0.1 m^3, mass [`BUOY_MASS_FRACTION`] rho B.
#[allow(non_snake_case)] // W: the paper's submerged weight per length
fn buoy_for(l: f64, W: f64, rho: f64, g: f64) -> (f64, f64, f64) {
    let wanted = BUOY_LIFT_FRACTION * W.max(0.0) * l;
    let volume = (wanted / ((1.0 - BUOY_MASS_FRACTION) * rho * g) * 10.0).ceil() / 10.0;
    let mass = (BUOY_MASS_FRACTION * rho * volume).round();
    let lift = g * (rho * volume - mass);
    (volume, mass, lift)
}

impl Layout<'_> {
    /// Sizes the shared line along `axis` at `spacing` (with a buoy if `buoy`).
    pub fn size_shared(
        &self,
        axis: GridAxis,
        spacing: f64,
        buoy: bool,
    ) -> Result<SharedSized, FarmError> {
        let pl = self.platform;
        let (ia, ib, pa, pb) = self.facing_fairleads(axis, spacing);
        let (ha, hb) = (
            pl.vessel_horizontal_tension(ia)?,
            pl.vessel_horizontal_tension(ib)?,
        );
        let (id_a, id_b) = (pl.deck.lines[ia].id, pl.deck.lines[ib].id);
        if (ha - hb).abs() > 1e-3 * ha.max(hb) {
            return Err(FarmError::Platform(format!(
                "the facing platform lines {id_a} and {id_b} pull with different horizontal \
                 tensions at rest (H = {} N and {} N): one shared line along {} cannot \
                 balance both",
                Eng(ha),
                Eng(hb),
                axis.name()
            )));
        }
        let l = (pb[0] - pa[0]).hypot(pb[1] - pa[1]);
        let ends = SharedEnds {
            axis,
            pa,
            pb,
            ids: (id_a, id_b),
            target: 0.5 * (ha + hb),
            props: LineProperties {
                anchor_on_seabed: false,
                ..pl.props[ia]
            },
            l,
            drop: pa[2].min(pb[2]) + self.depth(),
            what: format!(
                "the shared line along {} (spacing {} m, fairlead span {} m)",
                axis.name(),
                Eng(spacing),
                Eng(l)
            ),
        };
        if pb[0] - pa[0] < 0.0 || pb[1] - pa[1] < 0.0 || l <= 0.0 {
            return Err(FarmError::Spacing {
                spacing: Some(spacing),
                reason: format!(
                    "the facing fairleads of neighbours along {} pass each other (the \
                     platform's fairleads are {} m from its centre)",
                    axis.name(),
                    Eng(pl.fairlead_radius())
                ),
                hint: None,
            });
        }
        if buoy {
            self.size_buoyed(&ends)
        } else {
            self.size_plain(&ends)
        }
    }

    /// One element from fairlead to fairlead.
    #[allow(non_snake_case)] // L: the paper's unstretched length
    fn size_plain(&self, e: &SharedEnds) -> Result<SharedSized, FarmError> {
        let depth = self.depth();
        let (pa, pb) = (e.pa, e.pb);
        let (L, _) = size_length(e.l, pb[2] - pa[2], &e.props, e.target, &e.what)?;
        let p = LineProperties { L, ..e.props };
        let s = at_rest(pa, pb, &p)?;
        let low = lowest_z(pa[2], &s, &p);
        let sized = Sizing {
            fairlead_tension: s
                .solution
                .fairlead_tension()
                .max(s.solution.anchor_tension()),
            lowest_z: Some(low),
            sag: Some(pa[2].min(pb[2]) - low),
            clearance: Some(low + depth),
            ..sizing(LineKind::Shared, Some(e.axis), e.ids.0, &s, e.target)
        };
        Ok(SharedSized {
            parts: vec![sized],
            buoy: None,
            clearance: low + depth,
            drop: e.drop,
        })
    }

    /// Two halves from a midspan buoy to the fairleads: the buoy sized for the span, its
    /// depth found so that each half sized for the target pulls it down by half its lift.
    #[allow(non_snake_case)] // L: the paper's unstretched length
    fn size_buoyed(&self, e: &SharedEnds) -> Result<SharedSized, FarmError> {
        let depth = self.depth();
        let (pa, pb) = (e.pa, e.pb);
        if (pa[2] - pb[2]).abs() > 1e-9 * depth {
            return Err(FarmError::Buoys(format!(
                "the facing fairleads along {} are at different depths (z = {} m and {} m); a \
                 midspan buoy needs them level",
                e.axis.name(),
                Eng(pa[2]),
                Eng(pb[2])
            )));
        }
        let env = self.platform.env;
        let (volume, mass, lift) = buoy_for(e.l, e.props.W, env.rho, env.g);
        if lift <= 0.0 {
            return Err(FarmError::Buoys(format!(
                "{} has no weight for a buoy to lift",
                e.what
            )));
        }
        let half = r6(0.5 * e.l);
        let z_f = pa[2];
        let z_b = self.buoy_depth(e, half, lift)?;
        let (L, _) = self.size_half(e, half, z_f - z_b)?;
        let p = LineProperties { L, ..e.props };
        let buoy_pos = match e.axis {
            GridAxis::X => [r6(pa[0] + half), pa[1], z_b],
            GridAxis::Y => [pa[0], r6(pa[1] + half), z_b],
        };
        let info = Buoy {
            volume,
            mass,
            net_lift: lift,
            z: z_b,
        };
        let mut parts = Vec::new();
        let mut clearance = f64::INFINITY;
        for (fair, line_id) in [(pa, e.ids.0), (pb, e.ids.1)] {
            let s = at_rest(buoy_pos, fair, &p)?;
            let low = lowest_z(z_b, &s, &p);
            clearance = clearance.min(low + depth);
            parts.push(Sizing {
                lowest_z: Some(low),
                sag: Some(z_f.min(z_b) - low),
                clearance: Some(low + depth),
                buoy: Some(info),
                ..sizing(LineKind::BuoyHalf, Some(e.axis), line_id, &s, e.target)
            });
        }
        Ok(SharedSized {
            parts,
            buoy: Some((info, [buoy_pos[0] - pa[0], buoy_pos[1] - pa[1]])),
            clearance,
            drop: e.drop,
        })
    }

    /// A half of span `half` [m] from the buoy (its anchor end) up `h` [m] to a fairlead,
    /// sized for the target tension.
    fn size_half(
        &self,
        e: &SharedEnds,
        half: f64,
        h: f64,
    ) -> Result<(f64, ElementSolution), FarmError> {
        size_length(
            half,
            h,
            &e.props,
            e.target,
            &format!("{}, half from the buoy", e.what),
        )
    }

    /// The buoy's z [m], as written: where the halves sized for the target pull it down by
    /// lift / 2 [N] (VA = -lift / 2; VA rises with the height h of the fairleads above it),
    /// at least [`MIN_CLEARANCE_FRACTION`] of the drop above the seabed; bisection on h.
    #[allow(non_snake_case)] // VA: the paper's vertical anchor force
    fn buoy_depth(&self, e: &SharedEnds, half: f64, lift: f64) -> Result<f64, FarmError> {
        let depth = self.depth();
        let z_f = e.pa[2];
        let want_VA = -0.5 * lift;
        let min_clear = MIN_CLEARANCE_FRACTION * e.drop;
        let (mut h_lo, mut h_hi) = (z_f + 1.0, z_f + depth - min_clear);
        let va_lo = self.size_half(e, half, h_lo)?.1.VA;
        let va_hi = self.size_half(e, half, h_hi)?.1.VA;
        if va_lo > want_VA {
            return Err(FarmError::Buoys(format!(
                "{}: a buoy of net lift {} N would float up to the surface",
                e.what,
                Eng(lift)
            )));
        }
        if va_hi < want_VA {
            return Err(FarmError::Buoys(format!(
                "{}: a buoy of net lift {} N would sink to within {} m of the seabed",
                e.what,
                Eng(lift),
                Eng(min_clear)
            )));
        }
        for _ in 0..100 {
            let mid = 0.5 * (h_lo + h_hi);
            if h_hi - h_lo < 1e-9 * depth || mid <= h_lo || mid >= h_hi {
                break;
            }
            if self.size_half(e, half, mid)?.1.VA < want_VA {
                h_lo = mid;
            } else {
                h_hi = mid;
            }
        }
        Ok(r6(z_f - 0.5 * (h_lo + h_hi)))
    }

    /// Sizes the two lines to the anchor shared along `axis` at `spacing`.
    #[allow(non_snake_case)] // L: the paper's unstretched length
    pub fn size_shared_anchor(
        &self,
        axis: GridAxis,
        spacing: f64,
    ) -> Result<[Sizing; 2], FarmError> {
        let pl = self.platform;
        let (ia, ib, pa, pb) = self.facing_fairleads(axis, spacing);
        let ref_a = self.reference(0, 0, spacing);
        let anchor = self.shared_anchor_position(axis, ref_a, spacing);
        let mut out = Vec::new();
        for (i, fair, sign) in [(ia, pa, 1.0), (ib, pb, -1.0)] {
            let target = pl.vessel_horizontal_tension(i)?;
            let props = LineProperties {
                anchor_on_seabed: true,
                ..pl.props[i]
            };
            // The fairlead must lie on its own side of the anchor.
            let along = match axis {
                GridAxis::X => anchor[0] - fair[0],
                GridAxis::Y => anchor[1] - fair[1],
            };
            if along * sign <= 0.0 {
                return Err(FarmError::Spacing {
                    spacing: Some(spacing),
                    reason: format!(
                        "the anchor shared along {} (midway, {} m from each platform's \
                         centre) would lie inside the fairleads ({} m from the centre)",
                        axis.name(),
                        Eng(0.5 * spacing),
                        Eng(pl.fairlead_radius())
                    ),
                    hint: None,
                });
            }
            let l = (anchor[0] - fair[0]).hypot(anchor[1] - fair[1]);
            let what = format!(
                "the line to the anchor shared along {} (spacing {} m, span {} m)",
                axis.name(),
                Eng(spacing),
                Eng(l)
            );
            let (L, _) = size_length(l, fair[2] - anchor[2], &props, target, &what)?;
            let s = at_rest(anchor, fair, &LineProperties { L, ..props })?;
            out.push(sizing(
                LineKind::SharedAnchor,
                Some(axis),
                pl.deck.lines[i].id,
                &s,
                target,
            ));
        }
        let b = out.pop().unwrap();
        let a = out.pop().unwrap();
        Ok([a, b])
    }
}
