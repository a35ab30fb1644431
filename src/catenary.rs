//! One elastic catenary element's equations, and nothing else (paper Eqs. 1-10).
//!
//! Frame and signs (paper Fig. 2): the element runs from its anchor (s = 0) to its fairlead
//! (s = L). `l` >= 0 is the horizontal span and `h` the signed vertical span (fairlead height
//! above the anchor, negative when the fairlead is below it). `H` >= 0 is the horizontal force
//! the line applies to the fairlead (towards the anchor); `V` is the vertical force the line
//! applies to the fairlead, positive downwards. At the anchor, `HA` pulls towards the fairlead
//! and `VA` > 0 pulls the anchor up. All forces in N, lengths in m, `W` in N/m (submerged
//! weight; negative for a buoyant line), `EA` in N.
//!
//! The suspended equations (Eqs. 3a, 3b) are written as divided differences of the forces, so
//! they hold without a division by `W`: for heavy, weightless (W = 0) and buoyant (W < 0) lines
//! alike, and without cancellation when `H` is tiny (near-vertical lines) or large (flat lines).
#![allow(non_snake_case)]

/// The properties of one element that its equations need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineProperties {
    /// Unstretched length L [m].
    pub L: f64,
    /// Axial stiffness EA [N].
    pub EA: f64,
    /// Submerged weight per unit length W [N/m]; negative for a buoyant line.
    pub W: f64,
    /// Seabed friction coefficient C_B [-]; used only when the anchor is on the seabed.
    pub CB: f64,
    /// Whether the anchor lies on the seabed, so that the line can rest on it (Eqs. 6-10).
    pub anchor_on_seabed: bool,
}

impl LineProperties {
    /// Whether part of the line can rest on the seabed: the anchor is on it and the line sinks.
    pub fn contact_possible(&self) -> bool {
        self.anchor_on_seabed && self.W > 0.0
    }
}

/// How the element hangs at its solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Regime {
    /// Suspended between its ends, off the seabed (Eqs. 3a, 3b).
    FullySuspended,
    /// Part of the line rests on the seabed, no friction (Eqs. 8a, 8b with C_B = 0).
    SeabedContact,
    /// On the seabed with friction, the whole seabed part in tension: H_A > 0 (Eq. 9, mu = 0).
    SeabedFrictionAnchorTensioned,
    /// On the seabed with friction, a friction-free zone near the anchor: gamma > 0, H_A = 0.
    SeabedFrictionAnchorSlack,
    /// l = 0, the line is straight and vertical, in tension over its whole length.
    VerticalTaut,
    /// l = 0, the anchor is off the seabed and the line hangs in a fold below the higher end.
    VerticalFolded,
    /// l = 0, the anchor is on the seabed: the line hangs vertically, the rest lies on the seabed.
    VerticalOnSeabed,
    /// l > 0, but the line is longer than it can hang: the limit H = 0, V = the weight of the
    /// hanging part; the rest lies slack on the seabed in no defined shape.
    SlackLimit,
    /// A weightless line (W = 0) whose chord is no longer than L: no tension at all.
    WeightlessSlack,
}

impl Regime {
    /// Every regime, in a fixed order (its index is its code in saved FMU states).
    pub const ALL: [Regime; 9] = [
        Regime::FullySuspended,
        Regime::SeabedContact,
        Regime::SeabedFrictionAnchorTensioned,
        Regime::SeabedFrictionAnchorSlack,
        Regime::VerticalTaut,
        Regime::VerticalFolded,
        Regime::VerticalOnSeabed,
        Regime::SlackLimit,
        Regime::WeightlessSlack,
    ];

    /// A short description in words.
    pub fn describe(self) -> &'static str {
        match self {
            Regime::FullySuspended => "fully suspended",
            Regime::SeabedContact => "seabed contact",
            Regime::SeabedFrictionAnchorTensioned => {
                "seabed contact, friction, anchor tension > 0 (whole seabed length in tension)"
            }
            Regime::SeabedFrictionAnchorSlack => {
                "seabed contact, friction, anchor tension = 0 (friction-free zone gamma > 0)"
            }
            Regime::VerticalTaut => "vertical taut",
            Regime::VerticalFolded => "vertical, folded (hangs below the higher end)",
            Regime::VerticalOnSeabed => "vertical, rest of line on seabed",
            Regime::SlackLimit => "slack limit: longer than it can hang (H = 0)",
            Regime::WeightlessSlack => "weightless and slack (chord <= L)",
        }
    }

    /// A stable identifier for machine-readable output.
    pub fn id(self) -> &'static str {
        match self {
            Regime::FullySuspended => "suspended",
            Regime::SeabedContact => "seabed_contact",
            Regime::SeabedFrictionAnchorTensioned => "seabed_friction_anchor_tensioned",
            Regime::SeabedFrictionAnchorSlack => "seabed_friction_anchor_slack",
            Regime::VerticalTaut => "vertical_taut",
            Regime::VerticalFolded => "vertical_folded",
            Regime::VerticalOnSeabed => "vertical_on_seabed",
            Regime::SlackLimit => "slack_limit",
            Regime::WeightlessSlack => "weightless_slack",
        }
    }
}

impl std::fmt::Display for Regime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.describe())
    }
}

/// The spans produced by fairlead forces (H, V), and their flexibility
/// [[dl/dH, dl/dV], [dh/dH, dh/dV]] [m/N].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spans {
    /// Horizontal span l [m].
    pub l: f64,
    /// Vertical span h [m].
    pub h: f64,
    /// Flexibility matrix [m/N].
    pub flexibility: [[f64; 2]; 2],
}

/// Below this |x|, asinh(x) and asinh(x)/x are summed from their Taylor series: five terms,
/// the first term left out is below 2e-17 relative there.
const ASINH_SERIES: f64 = 0.03;

/// asinh(x)/x - 1 = x^2 c(x^2) for |x| < [`ASINH_SERIES`]: c(t) = -1/6 + 3t/40 - 5t^2/112 +
/// 35t^3/1152.
#[inline]
fn asinh_series_tail(t: f64) -> f64 {
    -1.0 / 6.0 + t * (3.0 / 40.0 + t * (-5.0 / 112.0 + t * (35.0 / 1152.0)))
}

/// ln(1 + y) for y >= ASINH_SERIES (so that 1 + y > 1): ln(u) y / (u - 1), u = 1 + y rounded,
/// corrects the rounding of u (Goldberg 1991, Theorem 4); std's ln_1p is several times slower.
#[inline]
fn ln_1p_away_from_zero(y: f64) -> f64 {
    let u = 1.0 + y;
    u.ln() * (y / (u - 1.0))
}

/// asinh(x), accurate to about 2 ulps for every x without std's hypot or ln_1p (this is the
/// hot path of every element evaluation): the Taylor series for small |x|; ln(1 + y) with
/// y = |x| + x^2 / (1 + sqrt(1 + x^2)) for moderate |x|; for larger |x|, ln(u) of
/// u = |x| + sqrt(1 + x^2), plus the rounding error of that sum divided by u.
#[inline]
fn asinh(x: f64) -> f64 {
    let a = x.abs();
    let r = if a < ASINH_SERIES {
        let t = a * a;
        a + a * (t * asinh_series_tail(t))
    } else if a < 0.75 {
        ln_1p_away_from_zero(a + a * a / (1.0 + (1.0 + a * a).sqrt()))
    } else if a < 1e150 {
        let s = (1.0 + a * a).sqrt();
        let u = a + s;
        // Fast2Sum: s >= a, so a - (u - s) is exactly the rounding error of u.
        u.ln() + (a - (u - s)) / u
    } else {
        (2.0 * a).ln()
    };
    r.copysign(x)
}

/// sqrt(a^2 + b^2) for forces (far from overflow; std's hypot is several times slower).
#[inline]
pub(crate) fn magnitude(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// sqrt(a^2 + b^2) for any a, b: as [`magnitude`] where the squares can neither overflow nor
/// lose digits to underflow (within 1 ulp of hypot there), std's hypot (several times slower)
/// otherwise.
#[inline]
pub(crate) fn norm(a: f64, b: f64) -> f64 {
    let s = a * a + b * b;
    if s > 1e-290 && s < 1e290 {
        s.sqrt()
    } else {
        a.hypot(b)
    }
}

/// asinh(x)/x, equal to 1 at x = 0.
#[inline]
fn asinh_over(x: f64) -> f64 {
    if x.abs() < ASINH_SERIES {
        let t = x * x;
        1.0 + t * asinh_series_tail(t)
    } else {
        asinh(x) / x
    }
}

/// psi(x) = asinh(x) - x / sqrt(1 + x^2) at x = V/H >= 0, by its series for small x where the
/// two terms cancel. `asinh_x` = asinh(x) and `x_over_root` = x / sqrt(1 + x^2), already at
/// hand in the caller.
#[inline]
fn psi(V: f64, H: f64, asinh_x: f64, x_over_root: f64) -> f64 {
    if V < 1e-2 * H {
        let x = V / H;
        let x2 = x * x;
        x * x2 * (1.0 / 3.0 - x2 * (3.0 / 10.0 - x2 * (15.0 / 56.0)))
    } else {
        asinh_x - x_over_root
    }
}

/// Divided difference of psi over [b, a] (dimensionless arguments, both below 1e-2), by series.
fn psi_divided_difference(a: f64, b: f64) -> f64 {
    {
        // psi = x^3/3 - 3x^5/10 + 15x^7/56 + O(x^9); (a^n - b^n)/(a - b) summed exactly.
        let d3 = a * a + a * b + b * b;
        let (a2, b2) = (a * a, b * b);
        let d5 = a2 * a2 + a2 * b2 + b2 * b2 + a * b * (a2 + b2);
        let d7 = a2 * a2 * a2
            + b2 * b2 * b2
            + a * b * (a2 * a2 + b2 * b2)
            + a2 * b2 * (a2 + b2)
            + a * b * a2 * b2;
        d3 / 3.0 - 3.0 * d5 / 10.0 + 15.0 * d7 / 56.0
    }
}

/// The divided differences over x in [VA, V] of asinh(x/H) and of x/sqrt(H^2 + x^2), i.e.
/// G = (asinh(V/H) - asinh(VA/H)) / (V - VA) and P = (V/Tf - VA/Ta) / (V - VA) [1/N], for
/// H > 0, `Tf` = |(H, V)|, `Ta` = |(H, VA)|. Written so that nothing cancels: when V and VA
/// have the same sign, asinh(v) - asinh(va) = asinh(D) with D = (V^2 - VA^2)/(V Ta + VA Tf).
#[inline]
fn divided_differences(H: f64, V: f64, VA: f64, Tf: f64, Ta: f64) -> (f64, f64) {
    if V.abs().max(VA.abs()) < 1e-8 * H {
        // A nearly straight, nearly horizontal line: with x = V/H, asinh(x) = x (1 - x^2/6 ..)
        // and x/sqrt(1 + x^2) = x (1 - x^2/2 ..), so both are 1/H to rounding; the formulas
        // below would underflow (V/H, V Ta) and cancel to nothing for |V|, |VA| << H.
        return (1.0 / H, 1.0 / H);
    }
    // Signs compared one by one: the product V VA underflows to 0 for |V|, |VA| < 1e-154 and
    // would send two nearly equal forces to the cancelling difference below.
    if (V > 0.0 && VA > 0.0) || (V < 0.0 && VA < 0.0) {
        let q = (V + VA) / (V * Ta + VA * Tf);
        (asinh_over((V - VA) * q) * q, q * H * (H / (Tf * Ta)))
    } else if V != VA {
        // Opposite signs (or one zero): the two terms add, nothing cancels.
        let r = 1.0 / (V - VA);
        ((asinh(V / H) - asinh(VA / H)) * r, (V / Tf - VA / Ta) * r)
    } else {
        (1.0 / H, 1.0 / H)
    }
}

/// A line's properties with the constants that every evaluation of its equations needs,
/// computed once per element solve instead of once per evaluation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Prepared {
    L: f64,
    CB: f64,
    /// The line can rest on the seabed ([`LineProperties::contact_possible`]).
    contact: bool,
    /// W L [N].
    WL: f64,
    /// L / EA [m/N].
    L_over_EA: f64,
    /// 1 / EA [1/N].
    inv_EA: f64,
    /// 1 / W [m/N] (used only when the line can rest on the seabed, W > 0).
    inv_W: f64,
    /// C_B W [N/m].
    cbw: f64,
    /// 1 / (C_B W) [m/N] (used only when C_B > 0).
    inv_cbw: f64,
}

impl Prepared {
    #[inline]
    pub(crate) fn new(p: &LineProperties) -> Prepared {
        let cbw = p.CB * p.W;
        Prepared {
            L: p.L,
            CB: p.CB,
            contact: p.contact_possible(),
            WL: p.W * p.L,
            L_over_EA: p.L / p.EA,
            inv_EA: 1.0 / p.EA,
            inv_W: 1.0 / p.W,
            cbw,
            inv_cbw: 1.0 / cbw,
        }
    }

    /// [`spans`].
    #[inline]
    pub(crate) fn spans(&self, H: f64, V: f64) -> Spans {
        if self.contact && V < self.WL {
            self.seabed_contact(H, V)
        } else {
            self.suspended(H, V)
        }
    }

    /// [`suspended`].
    #[inline]
    fn suspended(&self, H: f64, V: f64) -> Spans {
        let L = self.L;
        let VA = V - self.WL; // Eq. 2b
        let Tf = magnitude(H, V);
        let Ta = magnitude(H, VA);
        let (G, P) = divided_differences(H, V, VA, Tf, Ta);
        let Vsum = V + VA;
        // Eq. 3a: l = (H/W)[asinh(V/H) - asinh(VA/H)] + H L/EA, with W = (V - VA)/L.
        let l = H * L * G + H * self.L_over_EA;
        // Eq. 3b: h = (Tf - Ta)/W + (V L - W L^2/2)/EA, with Tf - Ta = (V - VA)(V + VA)/(Tf + Ta).
        let chord_part = L * Vsum / (Tf + Ta);
        let h = chord_part + 0.5 * Vsum * self.L_over_EA;
        // G - P cancels for a flat line (|V|, |V_A| << H): take it from psi's series there.
        let G_minus_P = if V.abs() < 1e-2 * H && VA.abs() < 1e-2 * H {
            psi_divided_difference(V / H, VA / H) / H
        } else {
            G - P
        };
        let dl_dH = L * G_minus_P + self.L_over_EA;
        // -H L (V + VA) / (Tf Ta (Tf + Ta)); H / (Tf Ta) is shared with P.
        let dl_dV = -chord_part * (H / (Tf * Ta));
        let dh_dV = L * P + self.L_over_EA;
        Spans {
            l,
            h,
            flexibility: [[dl_dH, dl_dV], [dl_dV, dh_dV]],
        }
    }

    /// The seabed friction term of Eq. 8a and its derivatives (d/dH, d/dV), for a line with
    /// `LB` = L - V/W on the seabed. Eq. 9 decides whether a friction-free zone exists.
    #[inline]
    fn friction_term(&self, H: f64, LB: f64) -> (f64, f64, f64) {
        if self.CB <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let gamma = LB - H * self.inv_cbw; // Eq. 7: gamma = L_B - H/(C_B W)
        if gamma > 0.0 {
            // mu = gamma: (C_B W / 2EA)(gamma^2 - LB^2) = -H (gamma + LB) / (2 EA)
            (
                -0.5 * H * (gamma + LB) * self.inv_EA,
                -gamma * self.inv_EA,
                H * self.inv_EA * self.inv_W,
            )
        } else {
            // mu = 0: the whole seabed part is in tension.
            (
                -0.5 * self.cbw * LB * LB * self.inv_EA,
                0.0,
                self.CB * LB * self.inv_EA,
            )
        }
    }

    /// [`seabed_contact`].
    #[inline]
    fn seabed_contact(&self, H: f64, V: f64) -> Spans {
        let inv_W = self.inv_W;
        let LB = self.L - V * inv_W;
        let Tf = magnitude(H, V);
        let (friction, dfriction_dH, dfriction_dV) = self.friction_term(H, LB);
        // asinh(V/H); for V >= H/2 as ln((V + Tf)/H) plus the rounding error of V + Tf over
        // it (Fast2Sum: Tf >= V), a shorter chain of operations, as accurate (3 ulps).
        let asinh_x = if V >= 0.5 * H {
            let w = V + Tf;
            (w / H).ln() + (V - (w - Tf)) / w
        } else {
            asinh(V / H)
        };
        // Eq. 8a
        let l = LB + H * asinh_x * inv_W + H * self.L_over_EA + friction;
        // Eq. 8b, with sqrt(1 + (V/H)^2) - 1 = V^2 / (H (Tf + H)): the suspended part rises
        // V a, a = V / (W (Tf + H)).
        let a = V * inv_W / (Tf + H);
        let h = V * a + 0.5 * V * V * inv_W * self.inv_EA;
        let sin = V / Tf; // x / sqrt(1 + x^2)
        let rise = -sin * a; // d/dH of the suspended part's height
        let dl_dH = psi(V, H, asinh_x, sin) * inv_W + self.L_over_EA + dfriction_dH;
        let dl_dV = rise + dfriction_dV;
        let dh_dV = sin * inv_W + V * inv_W * self.inv_EA;
        Spans {
            l,
            h,
            flexibility: [[dl_dH, dl_dV], [rise, dh_dV]],
        }
    }
}

/// Eqs. 3a and 3b: the spans of a fully suspended element with fairlead forces (H, V), H > 0,
/// and their flexibility (analytic; symmetric).
pub fn suspended(H: f64, V: f64, p: &LineProperties) -> Spans {
    Prepared::new(p).suspended(H, V)
}

/// Eqs. 8a and 8b: the spans of an element resting on the seabed over L_B = L - V/W, with
/// fairlead forces H > 0 and 0 <= V <= W L, and their flexibility (not symmetric with friction).
pub fn seabed_contact(H: f64, V: f64, p: &LineProperties) -> Spans {
    Prepared::new(p).seabed_contact(H, V)
}

/// The spans for fairlead forces (H, V), choosing Eqs. 8 when the line would rest on the seabed
/// (its anchor is on the seabed, W > 0 and V < W L) and Eqs. 3 otherwise. The two agree, with
/// their first derivatives, at touchdown (V = W L).
pub fn spans(H: f64, V: f64, p: &LineProperties) -> Spans {
    Prepared::new(p).spans(H, V)
}

/// The length of a vertical line hanging from a fairlead `h` above the seabed with no
/// horizontal force: L_h + W L_h^2 / (2 EA) = h [m] (Eq. 8b at H = 0, V = W L_h).
pub fn hanging_length(h: f64, W: f64, EA: f64) -> f64 {
    // 2 (W h / EA), not 2 W h / EA: the same number (doubling is exact), but 2 W cannot
    // overflow to infinity and make 0 x inf = NaN at h = 0 (W near f64::MAX).
    2.0 * h / (1.0 + (1.0 + 2.0 * (W * h / EA)).sqrt())
}

/// One point of the line's profile in the element frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProfilePoint {
    /// Unstretched arc length from the anchor s [m].
    pub s: f64,
    /// Horizontal distance from the anchor x(s) [m].
    pub x: f64,
    /// Height above the anchor z(s) [m].
    pub z: f64,
    /// Effective tension T_e(s) [N].
    pub T: f64,
}

/// The profile at arc length `s` in [0, L] of an element with fairlead forces (H, V) in
/// `regime`; `l` is the element's horizontal span (used only for the slack-limit shape).
pub fn profile_point(
    H: f64,
    V: f64,
    regime: Regime,
    p: &LineProperties,
    l: f64,
    s: f64,
) -> ProfilePoint {
    let s = s.clamp(0.0, p.L);
    let W = p.W;
    match regime {
        Regime::SeabedContact
        | Regime::SeabedFrictionAnchorTensioned
        | Regime::SeabedFrictionAnchorSlack => seabed_profile(H, V, p, s),
        Regime::VerticalOnSeabed | Regime::SlackLimit => {
            // The hanging part is vertical at x = l; the rest lies on the seabed without
            // tension, laid out evenly between the anchor and the fairlead's foot.
            let LB = p.L - V / W;
            if s <= LB {
                let x = if LB > 0.0 { l * s / LB } else { 0.0 };
                ProfilePoint {
                    s,
                    x,
                    z: 0.0,
                    T: 0.0,
                }
            } else {
                let u = s - LB; // hanging length below s
                let Ts = W * u;
                ProfilePoint {
                    s,
                    x: l,
                    z: u + W * u * u / (2.0 * p.EA),
                    T: Ts,
                }
            }
        }
        Regime::WeightlessSlack => ProfilePoint {
            s,
            x: l * s / p.L,
            z: 0.0,
            T: 0.0,
        },
        _ => suspended_profile(H, V, p, s),
    }
}

/// Eqs. 1a, 1b and 4 (also their H -> 0 limit for vertical lines).
fn suspended_profile(H: f64, V: f64, p: &LineProperties, s: f64) -> ProfilePoint {
    let VA = V - p.W * p.L;
    let Vs = VA + p.W * s;
    let Ts = magnitude(H, Vs);
    let Ta = magnitude(H, VA);
    let stretch_z = (VA * s + p.W * s * s / 2.0) / p.EA;
    if H > 0.0 {
        let (G, _) = divided_differences(H, Vs, VA, Ts, Ta);
        ProfilePoint {
            s,
            x: H * s * G + H * s / p.EA,
            z: s * (Vs + VA) / (Ts + Ta) + stretch_z,
            T: Ts,
        }
    } else {
        let direction = if Ts + Ta > 0.0 {
            (Vs + VA) / (Ts + Ta)
        } else {
            0.0
        };
        ProfilePoint {
            s,
            x: 0.0,
            z: s * direction + stretch_z,
            T: Ts,
        }
    }
}

/// Eqs. 6a, 6b and 10.
fn seabed_profile(H: f64, V: f64, p: &LineProperties, s: f64) -> ProfilePoint {
    let W = p.W;
    let EA = p.EA;
    let LB = p.L - V / W;
    let cbw = p.CB * W;
    let (gamma, lambda) = if cbw > 0.0 {
        let gamma = LB - H / cbw;
        (gamma, gamma.max(0.0)) // Eq. 7
    } else {
        (f64::NEG_INFINITY, 0.0)
    };
    if s <= LB {
        // On the seabed: stretched by the tension that friction leaves (Eq. 6a, first rows).
        let stretch = if cbw <= 0.0 {
            H * s / EA
        } else if s <= gamma {
            0.0
        } else {
            cbw / (2.0 * EA) * (s * s - 2.0 * s * gamma + gamma * lambda)
        };
        let T = if cbw > 0.0 {
            (H + cbw * (s - LB)).max(0.0)
        } else {
            H
        };
        ProfilePoint {
            s,
            x: s + stretch,
            z: 0.0,
            T,
        }
    } else {
        let u = s - LB;
        let Ts = magnitude(H, W * u);
        let friction = if cbw > 0.0 {
            cbw / (2.0 * EA) * (lambda * gamma - LB * LB)
        } else {
            0.0
        };
        ProfilePoint {
            s,
            x: LB + H / W * asinh(W * u / H) + H * s / EA + friction,
            z: W * u * u / (Ts + H) + W * u * u / (2.0 * EA),
            T: Ts,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_flexibility(H: f64, V: f64, p: &LineProperties) -> [[f64; 2]; 2] {
        let (dH, dV) = (1e-6 * H, 1e-6 * V.abs().max(H));
        let a = spans(H + dH, V, p);
        let b = spans(H - dH, V, p);
        let c = spans(H, V + dV, p);
        let d = spans(H, V - dV, p);
        [
            [(a.l - b.l) / (2.0 * dH), (c.l - d.l) / (2.0 * dV)],
            [(a.h - b.h) / (2.0 * dH), (c.h - d.h) / (2.0 * dV)],
        ]
    }

    fn assert_close(a: [[f64; 2]; 2], b: [[f64; 2]; 2], tol: f64) {
        let norm = b.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
        let diff = a
            .iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        assert!(diff <= tol * norm, "{a:?} vs {b:?}: {}", diff / norm);
    }

    #[test]
    fn flexibility_matches_finite_differences_in_each_regime() {
        let base = LineProperties {
            L: 900.0,
            EA: 2e9,
            W: 800.0,
            CB: 0.0,
            anchor_on_seabed: true,
        };
        let cases = [
            (2e5, 8e5, base),                                  // suspended
            (2e5, 3e5, base),                                  // contact, CB = 0
            (1e5, 3e5, LineProperties { CB: 1.0, ..base }),    // friction-free zone
            (2e6, 3e5, LineProperties { CB: 0.1, ..base }),    // whole seabed in tension
            (2e4, -3e4, LineProperties { W: -100.0, ..base }), // buoyant
            (2e4, 1e3, LineProperties { W: 0.0, ..base }),     // weightless
            (
                1e-3,
                5e5,
                LineProperties {
                    anchor_on_seabed: false,
                    ..base
                },
            ), // near vertical
            (
                1e7,
                1e3,
                LineProperties {
                    anchor_on_seabed: false,
                    W: 1.0,
                    ..base
                },
            ), // flat
        ];
        for (H, V, p) in cases {
            assert_close(spans(H, V, &p).flexibility, fd_flexibility(H, V, &p), 1e-6);
        }
    }

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    #[test]
    fn asinh_is_accurate_on_every_branch() {
        // std's asinh is within about 2 ulps of the exact value; ours (series, ln(1 + y)
        // corrected, ln(u) corrected, ln(2x)) within about 3 ulps.
        let mut xs = vec![
            0.0, 5e-324, 1e-300, 1e-20, 1e-8, 0.3, 2.0, 1e8, 1e149, 1e151, 1e300,
        ];
        for edge in [ASINH_SERIES, 0.75, 1e150] {
            for k in -4..=4 {
                xs.push(edge * (1.0 + k as f64 * f64::EPSILON));
                xs.push(edge * (1.0 + k as f64 * 1e-3));
            }
        }
        for k in 0..4000 {
            xs.push(10f64.powf(-6.0 + 12.0 * k as f64 / 4000.0));
        }
        for &x in &xs {
            for x in [x, -x] {
                let (ours, reference) = (asinh(x), x.asinh());
                assert!(
                    ulps(ours, reference) <= 4.0,
                    "asinh({x:e}) = {ours:e} vs {reference:e}"
                );
                if x != 0.0 && x.abs() < 1e300 {
                    let over = asinh_over(x);
                    let reference = x.asinh() / x;
                    assert!(
                        ulps(over, reference) <= 5.0,
                        "asinh_over({x:e}) = {over:e} vs {reference:e}"
                    );
                }
            }
        }
        assert_eq!(asinh(0.0), 0.0);
        assert_eq!(asinh_over(0.0), 1.0);
        assert!(asinh(f64::INFINITY).is_infinite() && asinh(f64::NAN).is_nan());
    }

    #[test]
    fn seabed_contact_asinh_forms_agree() {
        // Eq. 8a's asinh(V/H) is taken as ln((V + Tf)/H) for V >= H/2: both sides of that switch
        // agree with asinh(V/H) to rounding.
        let p = LineProperties {
            L: 902.2,
            EA: 384.243e6,
            W: 698.0945,
            CB: 0.0,
            anchor_on_seabed: true,
        };
        let H = 7.4e5;
        for V in [
            0.5 * H * (1.0 - 1e-15),
            0.5 * H,
            0.5 * H * (1.0 + 1e-15),
            0.727 * H,
            0.9 * H,
        ] {
            let a = seabed_contact(H, V, &p);
            let LB = p.L - V / p.W;
            let l = LB + H * (V / H).asinh() / p.W + H * p.L / p.EA;
            assert!(
                (a.l - l).abs() <= 1e-12 * p.L,
                "V/H = {}: {} vs {l}",
                V / H,
                a.l
            );
        }
    }

    #[test]
    fn norm_is_hypot_to_an_ulp() {
        for (a, b) in [
            (3.0, 4.0),
            (1e-200, 1e-200),
            (1e200, 1e200),
            (0.0, 0.0),
            (7e5, -5e5),
            (1e-160, 0.0),
            (-1e160, 1e150),
        ] {
            let (n, h) = (norm(a, b), f64::hypot(a, b));
            assert!(ulps(n, h) <= 1.0 || n == h, "{a:e}, {b:e}: {n:e} vs {h:e}");
        }
        assert!(norm(f64::INFINITY, f64::NAN).is_infinite());
    }

    #[test]
    fn suspended_and_contact_agree_at_touchdown() {
        let p = LineProperties {
            L: 902.2,
            EA: 384.243e6,
            W: 698.0945,
            CB: 0.5,
            anchor_on_seabed: true,
        };
        let (H, V) = (7e5, p.W * p.L);
        let a = suspended(H, V, &p);
        let b = seabed_contact(H, V, &p);
        assert!((a.l - b.l).abs() < 1e-9 && (a.h - b.h).abs() < 1e-9);
        assert_close(a.flexibility, b.flexibility, 1e-9);
    }

    #[test]
    fn profile_ends_at_the_spans() {
        let p = LineProperties {
            L: 902.2,
            EA: 384.243e6,
            W: 698.0945,
            CB: 1.0,
            anchor_on_seabed: true,
        };
        for (H, V) in [(7e5, 5e5), (1e5, 2e5), (1e6, 7e5)] {
            let sp = spans(H, V, &p);
            let regime = if V < p.W * p.L {
                Regime::SeabedFrictionAnchorSlack // any contact regime uses Eqs. 6
            } else {
                Regime::FullySuspended
            };
            let end = profile_point(H, V, regime, &p, sp.l, p.L);
            assert!((end.x - sp.l).abs() < 1e-9 * p.L, "{} vs {}", end.x, sp.l);
            assert!((end.z - sp.h).abs() < 1e-9 * p.L, "{} vs {}", end.z, sp.h);
            assert!((end.T - H.hypot(V)).abs() < 1e-9 * H.hypot(V));
        }
    }
}
