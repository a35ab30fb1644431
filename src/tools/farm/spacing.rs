//! The grid pitch: a given spacing checked against what the farm's lines need, or the default
//! one found (the anchor circles just apart, or the widest at which shared lines hang clear
//! of the seabed).

use crate::numfmt::Eng;

use super::error::{FarmError, Hint};
use super::layout::Layout;
use super::shared::SharedSized;
use super::written::r6;
use super::{GridAxis, LineKind, Link, DEFAULT_CLEARANCE_FRACTION, MIN_CLEARANCE_FRACTION};

impl Layout<'_> {
    /// The smallest clearance fraction (clearance / drop) of the shared lines at `spacing`.
    fn clearance_fraction(&self, spacing: f64, buoys: bool) -> Result<f64, FarmError> {
        let mut worst = f64::INFINITY;
        for axis in self.shared_axes() {
            let s = self.size_shared(axis, spacing, buoys)?;
            worst = worst.min(s.clearance / s.drop);
        }
        Ok(worst)
    }

    /// The largest spacing in [lo, hi] at which the shared lines keep `fraction` of the drop
    /// (bisection; `None` if not even at `lo`). A spacing at which they cannot be sized
    /// counts as one at which they do not.
    fn max_spacing_for(&self, fraction: f64, lo: f64, hi: f64, buoys: bool) -> Option<f64> {
        let ok = |s: f64| self.clearance_fraction(s, buoys).unwrap_or(-1.0) >= fraction;
        if !ok(lo) {
            return None;
        }
        if ok(hi) {
            return Some(hi);
        }
        let (mut a, mut b) = (lo, hi);
        while b - a > 0.01 {
            let m = 0.5 * (a + b);
            if ok(m) {
                a = m;
            } else {
                b = m;
            }
        }
        Some(a)
    }

    /// Twice the largest anchor radius, rounded up to 10 m: the anchor circles just apart.
    fn anchor_circles_spacing(&self) -> f64 {
        (2.0 * self.platform.anchor_radius() / 10.0).ceil() * 10.0
    }

    /// Whether some neighbours keep their own lines.
    fn unshared_axes(&self) -> bool {
        (self.spec.cols > 1 && self.link[0] == Link::None)
            || (self.spec.rows > 1 && self.link[1] == Link::None)
    }

    /// The spacing and how it was chosen.
    pub fn spacing(&self) -> Result<(f64, String), FarmError> {
        match self.spec.spacing {
            Some(s) => {
                let s = r6(s);
                self.check_given(s)?;
                Ok((s, "given".to_string()))
            }
            None => self.default_spacing(),
        }
    }

    /// A given spacing `s` [m], checked: own lines must not cross, facing fairleads must be
    /// apart, shared lines must hang clear of the seabed.
    fn check_given(&self, s: f64) -> Result<(), FarmError> {
        let too_small = |reason: String, hint: Option<Hint>| FarmError::Spacing {
            spacing: Some(s),
            reason,
            hint,
        };
        let min = 2.0 * self.platform.anchor_radius();
        if self.unshared_axes() && s < min {
            return Err(too_small(
                format!(
                    "neighbours that keep their own lines need at least twice the anchor \
                     radius, {} m, or their anchor lines would cross",
                    Eng(min)
                ),
                Some(Hint::ShareOrWiden),
            ));
        }
        let shared_axes = self.shared_axes();
        if shared_axes.is_empty() {
            return Ok(());
        }
        let lo = self.min_spacing();
        if s < lo {
            return Err(too_small(
                format!(
                    "the platforms' fairleads are {} m from their centres, so neighbours need \
                     at least {} m",
                    Eng(self.platform.fairlead_radius()),
                    Eng(lo)
                ),
                None,
            ));
        }
        for axis in shared_axes {
            let sized = self.size_shared(axis, s, self.spec.buoys)?;
            if sized.clearance < MIN_CLEARANCE_FRACTION * sized.drop {
                return Err(self.sag_error(axis, s, lo, &sized));
            }
        }
        Ok(())
    }

    /// The error for a shared line along `axis` that sags too close to the seabed at the
    /// given spacing `s` [m], with the largest spacing (from `lo` [m] up) that keeps it clear.
    fn sag_error(&self, axis: GridAxis, s: f64, lo: f64, sized: &SharedSized) -> FarmError {
        let min_clear = MIN_CLEARANCE_FRACTION * sized.drop;
        let worst = sized
            .parts
            .iter()
            .min_by(|a, b| a.clearance.partial_cmp(&b.clearance).unwrap())
            .unwrap();
        let max = self
            .max_spacing_for(MIN_CLEARANCE_FRACTION, lo, s, self.spec.buoys)
            .map(|m| {
                format!(
                    "the largest spacing that keeps it clear is {} m",
                    (m * 10.0).floor() / 10.0
                )
            })
            .unwrap_or_else(|| "no spacing keeps it clear".to_string());
        let clearance = worst.clearance.unwrap();
        FarmError::Spacing {
            spacing: Some(s),
            reason: format!(
                "{} along {} (span {} m, L {:.3} m, H {} N) sags {} m to z = {} m, {} m {} the \
                 seabed at z = -{} m; it must stay at least {} m clear ({} % of the {} m drop \
                 from the fairleads); {max}",
                if worst.kind == LineKind::BuoyHalf {
                    "a half of the shared line (from the buoy)"
                } else {
                    "the shared line"
                },
                axis.name(),
                Eng(worst.span),
                worst.length,
                Eng(worst.H),
                Eng(worst.sag.unwrap()),
                Eng(worst.lowest_z.unwrap()),
                Eng(clearance.abs()),
                if clearance < 0.0 { "below" } else { "above" },
                Eng(self.depth()),
                Eng(min_clear),
                MIN_CLEARANCE_FRACTION * 100.0,
                Eng(sized.drop),
            ),
            hint: (!self.spec.buoys).then_some(Hint::AddBuoys),
        }
    }

    /// The default spacing and how it was chosen (see [`super::generate`]).
    fn default_spacing(&self) -> Result<(f64, String), FarmError> {
        let none_spacing = self.anchor_circles_spacing();
        let circles_rule = || {
            format!(
                "default: twice the anchor radius ({} m), rounded up to 10 m",
                Eng(self.platform.anchor_radius())
            )
        };
        let shared_axes = self.shared_axes();
        if shared_axes.is_empty() {
            let rule = if self.unshared_axes() {
                circles_rule()
            } else {
                format!(
                    "{}, so that the shared anchors sit about where the platform's own would",
                    circles_rule()
                )
            };
            return Ok((none_spacing, rule));
        }
        let lo = self.min_spacing();
        let best = self.max_spacing_for(DEFAULT_CLEARANCE_FRACTION, lo, none_spacing, false);
        let s = best
            .map(|m| (m / 10.0).floor() * 10.0)
            .filter(|&m| m >= lo)
            .ok_or_else(|| FarmError::Spacing {
                spacing: None,
                reason: format!(
                    "no spacing lets a shared line hang clear of the seabed: even at {} m the \
                     shared line sags below {} % of the drop from the fairleads",
                    Eng(lo),
                    DEFAULT_CLEARANCE_FRACTION * 100.0
                ),
                hint: Some(Hint::GiveSpacing),
            })?;
        let rule = if best == Some(none_spacing) {
            circles_rule()
        } else {
            format!(
                "default: the largest multiple of 10 m at which a shared line without a buoy \
                 keeps its lowest point at least {} % of the drop from the fairleads above \
                 the seabed",
                DEFAULT_CLEARANCE_FRACTION * 100.0
            )
        };
        if self.spec.buoys {
            // The buoys must size at the default too.
            for axis in &shared_axes {
                self.size_shared(*axis, s, true)?;
            }
        }
        Ok((s, rule))
    }
}
