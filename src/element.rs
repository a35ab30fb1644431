//! The inner solve of one element: spans (l, h) -> fairlead and anchor forces, the length on
//! the seabed, the regime, and the fairlead stiffness. Newton on Eqs. 3 / 8 with the analytic
//! Jacobian, globalised by a backtracking line search, warm-startable; closed forms where the
//! equations degenerate (l = 0, a line lying flat on the seabed, a weightless line, the slack
//! limit).
#![allow(non_snake_case)]

use crate::catenary::{self, hanging_length, LineProperties, Regime};

/// Settings of the element's Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementOptions {
    /// Convergence: the Newton correction must be below this, relative to the forces
    /// (|dH| <= tol H and |dV| <= tol max(|V|, |V_A|, H)) [-]. That last correction is then
    /// applied, so the returned forces are off by about its square (Newton converges
    /// quadratically): the default 1e-9 gives forces exact to rounding.
    pub tolerance: f64,
    /// At most this many Newton iterations (each one evaluation of Eqs. 3 or 8).
    pub max_iterations: usize,
}

impl Default for ElementOptions {
    fn default() -> Self {
        ElementOptions {
            tolerance: 1e-9,
            max_iterations: 100,
        }
    }
}

/// What went wrong in one element. Every variant names the numbers that say why.
#[derive(Debug, Clone, PartialEq)]
pub enum ElementError {
    /// An input is NaN or infinite.
    NonFinite { name: &'static str, value: f64 },
    /// An input that must be positive is not (unstretched length, axial stiffness).
    NotPositive { name: &'static str, value: f64 },
    /// The horizontal span is negative.
    NegativeHorizontalSpan { l: f64 },
    /// The seabed friction coefficient is negative.
    NegativeFriction { CB: f64 },
    /// The anchor is on the seabed and the fairlead is below it.
    FairleadBelowSeabed { h: f64 },
    /// A bad tolerance or iteration count.
    BadOptions {
        tolerance: f64,
        max_iterations: usize,
    },
    /// The inputs are finite but the forces or the stiffness overflow double precision.
    Overflow { name: &'static str, value: f64 },
    /// Newton did not converge.
    NoConvergence {
        iterations: usize,
        /// The last Newton correction relative to the forces [-].
        residual: f64,
        /// The last iterate [N].
        H: f64,
        V: f64,
        l: f64,
        h: f64,
        L: f64,
    },
}

use crate::numfmt::Eng;

impl std::fmt::Display for ElementError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ElementError::NonFinite { name, value } => {
                write!(f, "{name} must be a finite number, got {}", Eng(*value))
            }
            ElementError::NotPositive { name, value } => {
                write!(f, "{name} must be positive, got {}", Eng(*value))
            }
            ElementError::NegativeHorizontalSpan { l } => {
                write!(f, "horizontal span l must be >= 0, got {} m", Eng(*l))
            }
            ElementError::NegativeFriction { CB } => {
                write!(
                    f,
                    "seabed friction coefficient CB must be >= 0, got {}",
                    Eng(*CB)
                )
            }
            ElementError::FairleadBelowSeabed { h } => write!(
                f,
                "the anchor is on the seabed but the fairlead is {} m below it",
                Eng(-h)
            ),
            ElementError::BadOptions {
                tolerance,
                max_iterations,
            } => write!(
                f,
                "solver options: tolerance must be in (0, 1) and iterations >= 1, got \
                 tolerance {}, {max_iterations} iterations",
                Eng(*tolerance)
            ),
            ElementError::Overflow { name, value } => write!(
                f,
                "the inputs give {name} = {}: the solution overflows double precision",
                Eng(*value)
            ),
            ElementError::NoConvergence {
                iterations,
                residual,
                H,
                V,
                l,
                h,
                L,
            } => write!(
                f,
                "element did not converge after {iterations} iterations: scaled residual \
                 {} at H = {H:.6e} N, V = {V:.6e} N (l = {} m, h = {} m, L = {} m)",
                Eng(*residual),
                Eng(*l),
                Eng(*h),
                Eng(*L)
            ),
        }
    }
}

impl std::error::Error for ElementError {}

/// One element's solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementSolution {
    /// Horizontal fairlead force H [N] (line pulls the fairlead towards the anchor).
    pub H: f64,
    /// Vertical fairlead force V [N] (positive: the line pulls the fairlead down).
    pub V: f64,
    /// Horizontal anchor force H_A [N] (line pulls the anchor towards the fairlead).
    pub HA: f64,
    /// Vertical anchor force V_A [N] (positive: the line pulls the anchor up).
    pub VA: f64,
    /// Unstretched length resting on the seabed L_B [m].
    pub LB: f64,
    /// How the line hangs.
    pub regime: Regime,
    /// Fairlead stiffness [[dH/dl, dH/dh], [dV/dl, dV/dh]] with the anchor fixed [N/m].
    /// Where the derivative does not exist it is the one-sided limit documented on
    /// [`solve`]; entries are infinite only for a line lying flat on the seabed (dV/dh).
    pub stiffness: [[f64; 2]; 2],
    /// Newton iterations (0 for closed forms).
    pub iterations: usize,
    /// The last Newton correction relative to the forces [-] (0 for closed forms).
    pub residual: f64,
}

impl ElementSolution {
    /// Fairlead tension T_fair = sqrt(H^2 + V^2) [N].
    pub fn fairlead_tension(&self) -> f64 {
        catenary::norm(self.H, self.V)
    }

    /// Anchor tension T_anch = sqrt(H_A^2 + V_A^2) [N].
    pub fn anchor_tension(&self) -> f64 {
        catenary::norm(self.HA, self.VA)
    }
}

/// The spans and properties of one element, validated.
fn validate(
    l: f64,
    h: f64,
    p: &LineProperties,
    options: &ElementOptions,
) -> Result<(), ElementError> {
    for (name, value) in [
        ("horizontal span l", l),
        ("vertical span h", h),
        ("unstretched length L", p.L),
        ("axial stiffness EA", p.EA),
        ("weight per length W", p.W),
        ("seabed friction CB", p.CB),
    ] {
        if !value.is_finite() {
            return Err(ElementError::NonFinite { name, value });
        }
    }
    if p.L <= 0.0 {
        return Err(ElementError::NotPositive {
            name: "unstretched length L",
            value: p.L,
        });
    }
    if p.EA <= 0.0 {
        return Err(ElementError::NotPositive {
            name: "axial stiffness EA",
            value: p.EA,
        });
    }
    if l < 0.0 {
        return Err(ElementError::NegativeHorizontalSpan { l });
    }
    if p.CB < 0.0 {
        return Err(ElementError::NegativeFriction { CB: p.CB });
    }
    if p.anchor_on_seabed && h < 0.0 {
        return Err(ElementError::FairleadBelowSeabed { h });
    }
    if !(options.tolerance > 0.0 && options.tolerance < 1.0) || options.max_iterations == 0 {
        return Err(ElementError::BadOptions {
            tolerance: options.tolerance,
            max_iterations: options.max_iterations,
        });
    }
    Ok(())
}

/// Solves one element for spans `l` >= 0 and `h` (signed), from `guess` = the (H, V) of a
/// previous solution if given.
///
/// Where the stiffness has no two-sided derivative, the one returned is:
/// - l = 0: the limit l -> 0+ (dH/dl = 1/(L G0 + L/EA) for a taut vertical line, 0 for a
///   folded one or one resting on the seabed; dH/dh = dV/dl = 0);
/// - the slack limit: the slack side (dH/dl = dH/dh = dV/dl = 0, dV/dh from the hanging part);
/// - a weightless line at chord = L: the slack side (zero);
/// - touchdown and gamma = 0: the stiffness is continuous there (Eqs. 3 and 8 agree to first
///   order), so both sides agree.
pub fn solve(
    l: f64,
    h: f64,
    p: &LineProperties,
    guess: Option<(f64, f64)>,
    options: &ElementOptions,
) -> Result<ElementSolution, ElementError> {
    validate(l, h, p, options)?;
    if p.W == 0.0 {
        return representable(weightless(l, h, p));
    }
    if l == 0.0 {
        return representable(vertical(h, p));
    }
    if p.contact_possible() {
        let Lh = hanging_length(h, p.W, p.EA);
        if l <= p.L - Lh {
            return representable(slack_limit(Lh, p));
        }
        if h == 0.0 {
            return representable(flat_on_seabed(l, p));
        }
    }
    let start = match guess {
        Some((H, V)) if H.is_finite() && V.is_finite() && H > 0.0 => (H, V),
        _ => initial_guess(l, h, p),
    };
    newton(l, h, p, start, options)
}

/// A solution whose forces or stiffness overflow double precision is an error, never a
/// result. The one infinity allowed is the documented dV/dh of a line lying flat on the seabed.
fn representable(s: ElementSolution) -> Result<ElementSolution, ElementError> {
    for (name, value) in [
        ("H", s.H),
        ("V", s.V),
        ("HA", s.HA),
        ("VA", s.VA),
        ("LB", s.LB),
    ] {
        if !value.is_finite() {
            return Err(ElementError::Overflow { name, value });
        }
    }
    let flat = s.V == 0.0
        && matches!(
            s.regime,
            Regime::SeabedContact
                | Regime::SeabedFrictionAnchorTensioned
                | Regime::SeabedFrictionAnchorSlack
        );
    let [[k_ll, k_lh], [k_hl, k_hh]] = s.stiffness;
    for (name, value) in [
        ("stiffness dH/dl", k_ll),
        ("stiffness dH/dh", k_lh),
        ("stiffness dV/dl", k_hl),
        ("stiffness dV/dh", k_hh),
    ] {
        let allowed = flat && name == "stiffness dV/dh" && value == f64::INFINITY;
        if !value.is_finite() && !allowed {
            return Err(ElementError::Overflow { name, value });
        }
    }
    Ok(s)
}

/// Builds a solution from converged fairlead forces, classifying the regime.
fn finish(
    H: f64,
    V: f64,
    p: &LineProperties,
    stiffness: [[f64; 2]; 2],
    iterations: usize,
    residual: f64,
) -> ElementSolution {
    let WL = p.W * p.L;
    if p.contact_possible() && V < WL {
        let LB = p.L - V / p.W;
        let (regime, HA) = if p.CB > 0.0 {
            let HA = H - p.CB * p.W * LB; // Eq. 10 at s = 0
            if HA > 0.0 {
                (Regime::SeabedFrictionAnchorTensioned, HA)
            } else {
                (Regime::SeabedFrictionAnchorSlack, 0.0)
            }
        } else {
            (Regime::SeabedContact, H)
        };
        ElementSolution {
            H,
            V,
            HA,
            VA: 0.0,
            LB,
            regime,
            stiffness,
            iterations,
            residual,
        }
    } else {
        ElementSolution {
            H,
            V,
            HA: H,      // Eq. 2a
            VA: V - WL, // Eq. 2b
            LB: 0.0,
            regime: Regime::FullySuspended,
            stiffness,
            iterations,
            residual,
        }
    }
}

/// Inverse of a 2x2 matrix; `None` if it is singular or its inverse is not representable.
/// When the determinant over- or underflows (the flexibility of a very soft line has entries
/// ~ L/EA, up to 1e300 and more) the matrix is scaled by its largest entry first: unscaled, an
/// infinite determinant makes the inverse exactly zero, a zero Newton step, which would pass
/// for convergence at any forces.
fn invert(m: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let adjugate = |a: [[f64; 2]; 2]| [[a[1][1], -a[0][1]], [-a[1][0], a[0][0]]];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let r = 1.0 / det;
    let inverse = if det.is_normal() && r.is_normal() {
        adjugate(m).map(|row| row.map(|x| x * r))
    } else {
        let s = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        let a = m.map(|row| row.map(|x| x / s));
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        adjugate(a).map(|row| row.map(|x| x / det / s))
    };
    let usable = inverse.iter().flatten().all(|x| x.is_finite())
        && inverse.iter().flatten().any(|&x| x != 0.0);
    usable.then_some(inverse)
}

/// The largest Newton correction (relative to the forces) that counts as rounding noise:
/// a larger one means the iterate is not yet near a solution, whatever the rounding level.
const NOISE_CAP: f64 = 1e-2;

/// Damped Newton on (H, V): each step solves the flexibility system, keeps H > 0 (and V > 0
/// when the line can rest on the seabed), and backtracks until the span error shrinks.
fn newton(
    l: f64,
    h: f64,
    p: &LineProperties,
    start: (f64, f64),
    options: &ElementOptions,
) -> Result<ElementSolution, ElementError> {
    let (mut H, mut V) = start;
    if p.contact_possible() && V <= 0.0 {
        V = initial_guess(l, h, p).1;
    }
    let line = catenary::Prepared::new(p);
    let mut sp = line.spans(H, V);
    let mut residual = f64::INFINITY;
    let rounding_floor = 8.0 * f64::EPSILON * (l + h.abs() + p.L); // [m]
    let mut iterations = 0;
    for iteration in 1..=options.max_iterations {
        iterations = iteration;
        let (rl, rh) = (sp.l - l, sp.h - h);
        let Some(K) = invert(sp.flexibility) else {
            break;
        };
        let dH = -(K[0][0] * rl + K[0][1] * rh);
        let dV = -(K[1][0] * rl + K[1][1] * rh);
        // max(|V|, |V_A|, H), V_A the anchor's vertical force: 0 for a line resting on the
        // seabed, whose V - W L (the weight of the part on the seabed) may dwarf V and H.
        let WL = p.W * p.L;
        let VA = if p.contact_possible() && V < WL {
            0.0
        } else {
            V - WL
        };
        let force_scale = V.abs().max(VA.abs()).max(H);
        residual = (dH.abs() / H).max(dV.abs() / force_scale);
        if !residual.is_finite() {
            break;
        }
        // Converged when the correction is below tolerance, or below the rounding level: the
        // spans carry rounding errors of a few ulps, which the stiffness turns into force
        // errors; an ill-conditioned line (stiff and nearly straight) cannot be defined better.
        // That level is only meaningful near a solution: far from one (a correction of 1 % of
        // the forces or more) the iterate's stiffness and force scale say nothing about it.
        let kmax = K.iter().flatten().fold(0.0f64, |m, k| m.max(k.abs()));
        let noise = (rounding_floor * kmax / force_scale).min(NOISE_CAP);
        if residual <= options.tolerance.max(noise) {
            // The last correction is applied unless it leaves the domain: H > 0, and V > 0
            // where the line may rest on the seabed (Eqs. 8 need 0 < V <= W L; a negative V
            // would put more than L on the seabed).
            let (H1, V1) = (H + dH, V + dV);
            let inside = H1 > 0.0 && !(p.contact_possible() && V1 <= 0.0);
            let (H, V) = if inside { (H1, V1) } else { (H, V) };
            return representable(finish(H, V, p, K, iteration, residual));
        }
        // Keep H > 0 (at most a tenfold decrease per step), and V > 0 where the line may
        // rest on the seabed (Eqs. 8 need 0 < V <= W L).
        let mut alpha: f64 = 1.0;
        if dH < -0.9 * H {
            alpha = alpha.min(-0.9 * H / dH);
        }
        if p.contact_possible() && dV < -0.9 * V {
            alpha = alpha.min(-0.9 * V / dV);
        }
        // Deuflhard's natural monotonicity test: the trial's span error, mapped through this
        // iterate's stiffness K, must be a smaller correction than this one. Unlike the span
        // error itself it is invariant to how l and h are scaled, which keeps steps long on
        // ill-conditioned (stiff, nearly straight) lines.
        let (sH, sV) = (1.0 / H, 1.0 / force_scale);
        let merit = (dH * sH).powi(2) + (dV * sV).powi(2);
        let mut accepted = false;
        for _ in 0..40 {
            let (Ht, Vt) = (H + alpha * dH, V + alpha * dV);
            let trial = line.spans(Ht, Vt);
            let (tl, th) = (trial.l - l, trial.h - h);
            let tH = K[0][0] * tl + K[0][1] * th;
            let tV = K[1][0] * tl + K[1][1] * th;
            let trial_merit = (tH * sH).powi(2) + (tV * sV).powi(2);
            if trial_merit.is_finite() && trial_merit <= (1.0 - alpha / 2.0).powi(2) * merit {
                H = Ht;
                V = Vt;
                sp = trial;
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    Err(ElementError::NoConvergence {
        iterations,
        residual,
        H,
        V,
        l,
        h,
        L: p.L,
    })
}

/// A starting point for Newton. Suspended lines: the catenary-parameter estimate used by MAP++
/// and MoorPy (Peyrot and Goulois), raised to the elastic-bar tension for taut lines. Lines that
/// rest on the seabed: the inextensible touchdown catenary, whose parameter a = H/W is estimated
/// from the slack in the line.
fn initial_guess(l: f64, h: f64, p: &LineProperties) -> (f64, f64) {
    let (L, W) = (p.L, p.W);
    let chord = l.hypot(h);
    if p.contact_possible() && chord < L {
        // Touchdown (V_A = 0) of an inextensible line: a = (L^2 - h^2)/(2h), and the
        // horizontal span there is a acosh(1 + h/a). Shorter spans rest on the seabed.
        let a_touchdown = (L * L - h * h) / (2.0 * h);
        let l_touchdown = a_touchdown * acosh_1p(h / a_touchdown);
        if l < l_touchdown {
            let Lh = hanging_length(h, W, p.EA);
            let margin = (l - (L - Lh)).max(1e-12 * L); // how far from the slack limit
            let a = if margin < 0.5 * h {
                // Near the slack limit a is small: sqrt(h^2 + 2ah) - a acosh(1 + h/a)
                // ~ h - a (ln(2h/a) - 1) = L - l.
                margin / ((2.0 * h / margin).ln() - 1.0).max(1.0)
            } else {
                flat_contact_parameter(h, L - l, W * L / p.EA)
            };
            let H = W * a;
            let V = (W * (h * h + 2.0 * a * h).sqrt()).min(W * L);
            return (H, V);
        }
    }
    if chord >= 0.8 * L {
        return taut_guess(l, h, chord, p);
    }
    let lambda = (3.0 * ((L * L - h * h) / (l * l) - 1.0)).sqrt();
    let H = (W * l / (2.0 * lambda)).abs();
    let V = W / 2.0 * (h / lambda.tanh() + L);
    (H.max(1e-300), V)
}

/// The catenary parameter a = H/W of a flat line resting on the seabed: for a >> h the
/// suspended part's length exceeds its span by (h/3) sqrt(2h/a), which must equal the slack
/// L - l plus the stretch a W L/EA. With u = sqrt(a): c1/u - slack - c2 u^2 = 0, decreasing and
/// concave in u, so Newton from the upper bound min(c1/slack, (c1/c2)^(1/3)) converges
/// monotonically.
fn flat_contact_parameter(h: f64, slack: f64, stretch_per_a: f64) -> f64 {
    let c1 = h / 3.0 * (2.0 * h).sqrt();
    let c2 = stretch_per_a;
    let mut u = (c1 / slack).min((c1 / c2).cbrt());
    for _ in 0..12 {
        let g = c1 / u - slack - c2 * u * u;
        let dg = -c1 / (u * u) - 2.0 * c2 * u;
        let step = -g / dg;
        u += step;
        if step.abs() <= 1e-6 * u {
            break;
        }
    }
    u * u
}

/// A nearly straight line: its mean tension T along the chord balances elastic stretch against
/// the shortening by a shallow (parabolic) sag, chord = L (1 + T/EA) - (W L cos)^2 L / (24 T^2),
/// i.e. the cubic (L/EA) T^3 + (L - chord) T^2 - k = 0. Newton from below the root converges
/// monotonically (the cubic over T^2 is concave and increasing in T).
fn taut_guess(l: f64, h: f64, chord: f64, p: &LineProperties) -> (f64, f64) {
    let (L, W) = (p.L, p.W);
    let (cos, sin) = (l / chord, h / chord);
    let a = L / p.EA;
    let b = L - chord;
    let k = (W * L * cos).powi(2) * L / 24.0;
    let mut T = if k == 0.0 {
        (-b / a).max(0.0)
    } else if b > 0.0 {
        // At the root a T^3 or b T^2 is at least k/2, so this is a lower bound.
        (k / (2.0 * b)).sqrt().min((k / (2.0 * a)).cbrt())
    } else {
        (k / a).cbrt().max(-b / a)
    };
    if k > 0.0 {
        for _ in 0..12 {
            let g = a * T + b - k / (T * T); // (cubic) / T^2
            let dg = a + 2.0 * k / (T * T * T);
            let step = -g / dg;
            T += step;
            if step.abs() <= 1e-6 * T {
                break;
            }
        }
    }
    let H = T * cos;
    let V = T * sin + W * L / 2.0;
    (H.max(1e-300 * (1.0 + V.abs())), V)
}

/// acosh(1 + x) = ln(1 + x + sqrt(x (2 + x))), without losing digits for small x.
fn acosh_1p(x: f64) -> f64 {
    (x + (x * (2.0 + x)).sqrt()).ln_1p()
}

/// A weightless line (W = 0): a straight elastic bar along the chord if the chord exceeds L,
/// otherwise slack with no tension.
fn weightless(l: f64, h: f64, p: &LineProperties) -> ElementSolution {
    let chord = l.hypot(h);
    if chord <= p.L {
        return ElementSolution {
            H: 0.0,
            V: 0.0,
            HA: 0.0,
            VA: 0.0,
            LB: 0.0,
            regime: Regime::WeightlessSlack,
            stiffness: [[0.0; 2]; 2],
            iterations: 0,
            residual: 0.0,
        };
    }
    let T = p.EA * (chord - p.L) / p.L;
    let (c, s) = (l / chord, h / chord);
    // d(T e)/dx = (dT/dchord) e e^T + (T/chord)(I - e e^T), dT/dchord = EA/L.
    let axial = p.EA / p.L;
    let geometric = T / chord;
    let k = |a: f64, b: f64, same: bool| {
        axial * a * b + geometric * (if same { 1.0 } else { 0.0 } - a * b)
    };
    ElementSolution {
        H: T * c,
        V: T * s,
        HA: T * c,
        VA: T * s,
        LB: 0.0,
        regime: if l == 0.0 {
            Regime::VerticalTaut
        } else {
            Regime::FullySuspended
        },
        stiffness: [
            [k(c, c, true), k(c, s, false)],
            [k(s, c, false), k(s, s, true)],
        ],
        iterations: 0,
        residual: 0.0,
    }
}

/// dH/dl of a vertical line (H = 0) in tension along its whole length, as the limit l -> 0+:
/// 1 / (L G0 + L/EA), G0 = ln(|V|/|V_A|) / (|V| - |V_A|) the H -> 0 limit of Eq. 3a's
/// divided difference.
fn vertical_lateral_stiffness(V: f64, VA: f64, p: &LineProperties) -> f64 {
    let (a, b) = (V.abs(), VA.abs());
    let G0 = if a == b {
        1.0 / a
    } else {
        ((a - b) / b).ln_1p() / (a - b)
    };
    1.0 / (p.L * G0 + p.L / p.EA)
}

/// l = 0 exactly: H = 0 and the vertical force follows in closed form. With the anchor on the
/// seabed the line either hangs taut or hangs with the rest on the seabed; otherwise it hangs
/// straight (up or down) or in a fold: h = L (V + V_A)/(|V| + |V_A|) + L (V + V_A)/(2 EA).
fn vertical(h: f64, p: &LineProperties) -> ElementSolution {
    let (L, W, EA) = (p.L, p.W, p.EA);
    let taut = |sign: f64| EA * (h - sign * L) / L + W * L / 2.0;
    let solution = |V: f64, VA: f64, LB: f64, regime: Regime, stiffness| ElementSolution {
        H: 0.0,
        V,
        HA: 0.0,
        VA,
        LB,
        regime,
        stiffness,
        iterations: 0,
        residual: 0.0,
    };
    if p.contact_possible() {
        let Lh = hanging_length(h, W, EA);
        if L >= Lh {
            let dV_dh = W / (1.0 + W * Lh / EA);
            return solution(
                W * Lh,
                0.0,
                L - Lh,
                Regime::VerticalOnSeabed,
                [[0.0, 0.0], [0.0, dV_dh]],
            );
        }
        let V = taut(1.0);
        let VA = V - W * L;
        let k = vertical_lateral_stiffness(V, VA, p);
        return solution(V, VA, 0.0, Regime::VerticalTaut, [[k, 0.0], [0.0, EA / L]]);
    }
    let w = W.abs();
    let fold_reach = L * (1.0 + w * L / (2.0 * EA));
    if h.abs() <= fold_reach {
        let k = 1.0 + w * L / (2.0 * EA);
        let V = (W * L + h * w / k) / 2.0;
        return solution(
            V,
            V - W * L,
            0.0,
            Regime::VerticalFolded,
            [[0.0, 0.0], [0.0, w / (2.0 * k)]],
        );
    }
    let V = taut(h.signum());
    let VA = V - W * L;
    let k = vertical_lateral_stiffness(V, VA, p);
    solution(V, VA, 0.0, Regime::VerticalTaut, [[k, 0.0], [0.0, EA / L]])
}

/// h = 0 with the anchor on the seabed, W > 0 and l > L: the whole line lies on the seabed
/// (V = 0, L_B = L), stretched against friction (Eq. 8a at V = 0):
/// without a friction-free zone H = EA (l - L)/L + C_B W L/2, with one H = sqrt(2 EA C_B W (l - L)).
fn flat_on_seabed(l: f64, p: &LineProperties) -> ElementSolution {
    let (L, EA) = (p.L, p.EA);
    let cbw = p.CB * p.W;
    let stretch = l - L;
    let (H, HA, dH_dl, regime) = if cbw == 0.0 {
        let H = EA * stretch / L;
        (H, H, EA / L, Regime::SeabedContact)
    } else {
        let H = EA * stretch / L + cbw * L / 2.0;
        if H - cbw * L > 0.0 {
            (
                H,
                H - cbw * L,
                EA / L,
                Regime::SeabedFrictionAnchorTensioned,
            )
        } else {
            let H = (2.0 * EA * cbw * stretch).sqrt();
            (H, 0.0, EA * cbw / H, Regime::SeabedFrictionAnchorSlack)
        }
    };
    // Lifting the fairlead off the seabed: V grows like sqrt(h), so dV/dh is infinite.
    ElementSolution {
        H,
        V: 0.0,
        HA,
        VA: 0.0,
        LB: L,
        regime,
        stiffness: [[dH_dl, 0.0], [0.0, f64::INFINITY]],
        iterations: 0,
        residual: 0.0,
    }
}

/// The slack limit: the line is longer than it can hang (l <= L - L_h), so H = 0 and V is the
/// weight of the hanging length L_h; the rest lies slack on the seabed.
fn slack_limit(Lh: f64, p: &LineProperties) -> ElementSolution {
    let dV_dh = p.W / (1.0 + p.W * Lh / p.EA);
    ElementSolution {
        H: 0.0,
        V: p.W * Lh,
        HA: 0.0,
        VA: 0.0,
        LB: p.L - Lh,
        regime: Regime::SlackLimit,
        stiffness: [[0.0, 0.0], [0.0, dV_dh]],
        iterations: 0,
        residual: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_single_line() {
        // Paper, "Multisegment, Single-Line System", with EA and W as corrected in
        // reference/paper.md (errata 1).
        let area = std::f64::consts::PI * 0.25 * 0.25 / 4.0;
        let p = LineProperties {
            L: 500.0,
            EA: 200e9 * area,
            W: 9.81 * area * (7000.0 - 1025.0),
            CB: 0.0,
            anchor_on_seabed: false,
        };
        let s = solve(325.0, 350.0, &p, None, &ElementOptions::default()).unwrap();
        assert!((s.H - 615_676.915).abs() < 1e-3, "{}", s.H);
        assert!((s.V - 1_505_124.169).abs() < 1e-3, "{}", s.V);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = LineProperties {
            L: 100.0,
            EA: 1e9,
            W: 100.0,
            CB: 0.0,
            anchor_on_seabed: true,
        };
        let o = ElementOptions::default();
        assert!(matches!(
            solve(f64::NAN, 1.0, &p, None, &o),
            Err(ElementError::NonFinite { .. })
        ));
        assert!(matches!(
            solve(-1.0, 1.0, &p, None, &o),
            Err(ElementError::NegativeHorizontalSpan { .. })
        ));
        assert!(matches!(
            solve(1.0, -1.0, &p, None, &o),
            Err(ElementError::FairleadBelowSeabed { .. })
        ));
        let bad = LineProperties { L: 0.0, ..p };
        assert!(matches!(
            solve(1.0, 1.0, &bad, None, &o),
            Err(ElementError::NotPositive { .. })
        ));
        let bad = LineProperties { EA: -1.0, ..p };
        assert!(matches!(
            solve(1.0, 1.0, &bad, None, &o),
            Err(ElementError::NotPositive { .. })
        ));
        let one_iteration = ElementOptions {
            max_iterations: 1,
            ..o
        };
        // (A slack line: its first guess is not within tolerance. A taut one such as (90, 50)
        // is: the elastic-bar guess is exact to 1e-8 there and one iteration suffices.)
        let e = solve(90.0, 20.0, &p, None, &one_iteration).unwrap_err();
        assert!(matches!(e, ElementError::NoConvergence { .. }));
        assert!(e
            .to_string()
            .contains("did not converge after 1 iterations"));
    }
}

/// Derivatives of a solved element's end forces, for the outer (system) Jacobian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndForceSensitivity {
    /// d(H, V, H_A, V_A)/d(l, h) with the anchor fixed [N/m]; rows H, V, HA, VA.
    pub spans: [[f64; 2]; 4],
    /// d(H, V, H_A, V_A)/dL at fixed spans [N/m].
    pub length: [f64; 4],
}

impl ElementSolution {
    /// How the fairlead and anchor forces change with the spans and with the unstretched
    /// length. Paying out length dL at the anchor at fixed forces moves the fairlead along the
    /// anchor-end tangent by (1 + T_A/EA) dL (the integral forms of Eqs. 3 and 8), so
    /// d(H, V)/dL = -K t_A (1 + T_A/EA). The anchor forces follow from Eqs. 2 and 10:
    /// suspended, H_A = H and V_A = V - W L; on the seabed V_A = 0 and H_A = H - C_B W L_B
    /// (or 0 in a friction-free zone).
    pub fn sensitivity(&self, p: &LineProperties) -> EndForceSensitivity {
        let K = self.stiffness;
        let on_seabed = matches!(
            self.regime,
            Regime::SeabedContact
                | Regime::SeabedFrictionAnchorTensioned
                | Regime::SeabedFrictionAnchorSlack
                | Regime::SlackLimit
                | Regime::VerticalOnSeabed
                | Regime::WeightlessSlack
        );
        // d(l, h)/dL at fixed (H, V)
        let (tl, th) = if on_seabed {
            (1.0 + self.HA / p.EA, 0.0)
        } else {
            let Ta = self.anchor_tension();
            if Ta > 0.0 {
                (self.HA / Ta + self.HA / p.EA, self.VA / Ta + self.VA / p.EA)
            } else {
                (0.0, 1.0)
            }
        };
        let dH = [K[0][0], K[0][1]];
        let dV = [K[1][0], K[1][1]];
        // Avoid inf * 0 for a line lying flat on the seabed (dV/dh infinite, th = 0).
        let times = |k: f64, t: f64| if t == 0.0 { 0.0 } else { k * t };
        let dH_dL = -(times(dH[0], tl) + times(dH[1], th));
        let dV_dL = -(times(dV[0], tl) + times(dV[1], th));
        let zero = [0.0, 0.0];
        let (dHA, dVA, dHA_dL, dVA_dL) = match self.regime {
            Regime::FullySuspended | Regime::VerticalTaut | Regime::VerticalFolded => {
                (dH, dV, dH_dL, dV_dL - p.W)
            }
            Regime::SeabedContact => (dH, zero, dH_dL, 0.0),
            Regime::SeabedFrictionAnchorTensioned => (
                [dH[0] + p.CB * dV[0], dH[1] + p.CB * dV[1]],
                zero,
                dH_dL - p.CB * p.W + p.CB * dV_dL,
                0.0,
            ),
            Regime::SeabedFrictionAnchorSlack
            | Regime::SlackLimit
            | Regime::VerticalOnSeabed
            | Regime::WeightlessSlack => (zero, zero, 0.0, 0.0),
        };
        EndForceSensitivity {
            spans: [dH, dV, dHA, dVA],
            length: [dH_dL, dV_dL, dHA_dL, dVA_dL],
        }
    }
}

/// First-order changes of a solved element's results for span changes (dl, dh) and a length
/// change dL: [dH, dV, dHA, dVA, dL_B, dT_fair, dT_anch].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResultRates {
    pub H: f64,
    pub V: f64,
    pub HA: f64,
    pub VA: f64,
    pub LB: f64,
    pub T_fair: f64,
    pub T_anch: f64,
}

impl ElementSolution {
    /// The results' first-order change for spans moved by (dl, dh) [m] and the unstretched
    /// length by dL [m], from [`ElementSolution::sensitivity`]: d(H, V, HA, VA) by the chain
    /// rule; the tensions from T = sqrt(H^2 + V^2); L_B = L - V/W wherever the line rests on
    /// the seabed (Eqs. 8: the suspended part carries the fairlead's V), so dL_B = dL - dV/W.
    /// An infinite entry (dV/dh of a line lying flat on the seabed) times a zero change counts
    /// as zero.
    pub fn result_rates(&self, p: &LineProperties, dl: f64, dh: f64, dL: f64) -> ResultRates {
        let s = self.sensitivity(p);
        let times = |k: f64, d: f64| if d == 0.0 { 0.0 } else { k * d };
        let row =
            |i: usize| times(s.spans[i][0], dl) + times(s.spans[i][1], dh) + times(s.length[i], dL);
        let (H, V, HA, VA) = (row(0), row(1), row(2), row(3));
        let LB = if self.LB > 0.0 && p.W > 0.0 {
            dL - V / p.W
        } else {
            0.0
        };
        let rate = |a: f64, b: f64, da: f64, db: f64| {
            let t = a.hypot(b);
            if t > 0.0 {
                (a * da + b * db) / t
            } else {
                da.hypot(db)
            }
        };
        ResultRates {
            H,
            V,
            HA,
            VA,
            LB,
            T_fair: rate(self.H, self.V, H, V),
            T_anch: rate(self.HA, self.VA, HA, VA),
        }
    }
}

#[cfg(test)]
mod sensitivity_tests {
    use super::*;

    /// The end-force derivatives against central differences of the solver (step 1e-7 L).
    #[test]
    fn sensitivity_matches_central_differences() {
        let o = ElementOptions {
            tolerance: 1e-13,
            ..Default::default()
        };
        let base = LineProperties {
            L: 902.2,
            EA: 384.243e6,
            W: 698.0945,
            CB: 0.0,
            anchor_on_seabed: true,
        };
        let cases = [
            (848.67, 250.0, base),                                 // contact, CB = 0
            (848.67, 250.0, LineProperties { CB: 0.001, ..base }), // friction, tensioned
            (780.0, 250.0, LineProperties { CB: 1.0, ..base }),    // friction-free zone
            (878.67, 250.0, base),                                 // suspended
            (
                300.0,
                200.0,
                LineProperties {
                    anchor_on_seabed: false,
                    L: 400.0,
                    ..base
                },
            ),
            (
                80.0,
                -60.0,
                LineProperties {
                    anchor_on_seabed: false,
                    W: -500.0,
                    L: 120.0,
                    ..base
                },
            ),
        ];
        for (l, h, p) in cases {
            let s = solve(l, h, &p, None, &o).unwrap();
            let sens = s.sensitivity(&p);
            let forces = |s: &ElementSolution| [s.H, s.V, s.HA, s.VA];
            let d = 1e-7 * p.L;
            let fd = |a: ElementSolution, b: ElementSolution| {
                let (fa, fb) = (forces(&a), forces(&b));
                [0, 1, 2, 3].map(|i| (fa[i] - fb[i]) / (2.0 * d))
            };
            let by_l = fd(
                solve(l + d, h, &p, None, &o).unwrap(),
                solve(l - d, h, &p, None, &o).unwrap(),
            );
            let by_h = fd(
                solve(l, h + d, &p, None, &o).unwrap(),
                solve(l, h - d, &p, None, &o).unwrap(),
            );
            let longer = LineProperties { L: p.L + d, ..p };
            let shorter = LineProperties { L: p.L - d, ..p };
            let by_L = fd(
                solve(l, h, &longer, None, &o).unwrap(),
                solve(l, h, &shorter, None, &o).unwrap(),
            );
            let scale = s
                .stiffness
                .iter()
                .flatten()
                .fold(0.0f64, |m, k| m.max(k.abs()));
            for i in 0..4 {
                for (analytic, numeric) in [
                    (sens.spans[i][0], by_l[i]),
                    (sens.spans[i][1], by_h[i]),
                    (sens.length[i], by_L[i]),
                ] {
                    assert!(
                        (analytic - numeric).abs() <= 1e-5 * scale,
                        "{:?} row {i}: {analytic} vs {numeric}",
                        s.regime
                    );
                }
            }
        }
    }
}
