//! Property tests of the element solver over random lines in every regime.
//!
//! Most lines are made backwards: pick the fairlead forces (H, V), compute the spans (l, h)
//! with the forward equations (Eqs. 3 or 8), and ask the solver to recover (H, V) from (l, h).
#![allow(non_snake_case)]

use msqs::catenary::{self, hanging_length, profile_point, LineProperties, Regime};
use msqs::element::{solve, ElementOptions, ElementSolution};
use proptest::prelude::*;

fn options() -> ElementOptions {
    ElementOptions::default()
}

/// Log-uniform in [lo, hi].
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// A line: L [m], EA [N], |W| [N/m].
fn line() -> impl Strategy<Value = (f64, f64, f64)> {
    (
        log_uniform(10.0, 2000.0),
        log_uniform(1e5, 1e13),
        log_uniform(1.0, 5000.0),
    )
}

/// The best relative force accuracy the spans allow: rounding of the spans (a few ulps of
/// l + |h| + L) times the stiffness, over the tension. Stiff, nearly straight lines have a
/// large floor: their tension is set by a stretch of a few nanometres.
fn rounding_floor(s: &ElementSolution, l: f64, h: f64, p: &LineProperties) -> f64 {
    let k = s
        .stiffness
        .iter()
        .flatten()
        .map(|x| x.abs())
        .fold(0.0, f64::max);
    8.0 * f64::EPSILON * (l + h.abs() + p.L) * k / s.fairlead_tension()
}

/// The Newton correction at the returned forces, relative to the tension: how far the returned
/// (H, V) is from satisfying the span equations exactly.
fn correction(s: &ElementSolution, l: f64, h: f64, p: &LineProperties) -> f64 {
    let sp = catenary::spans(s.H, s.V, p);
    let (rl, rh) = (sp.l - l, sp.h - h);
    let f = sp.flexibility;
    let det = f[0][0] * f[1][1] - f[0][1] * f[1][0];
    let dH = (f[1][1] * rl - f[0][1] * rh) / det;
    let dV = (-f[1][0] * rl + f[0][0] * rh) / det;
    dH.hypot(dV) / s.fairlead_tension()
}

/// Checks shared by every Newton-solved line: residual, whole-line equilibrium, profile.
fn check_solution(
    s: &ElementSolution,
    l: f64,
    h: f64,
    p: &LineProperties,
) -> Result<(), TestCaseError> {
    let T = s.fairlead_tension();
    let c = correction(s, l, h, p);
    prop_assert!(c <= 1e-9 + rounding_floor(s, l, h, p), "correction {c:e}");
    // Whole-line equilibrium: H - HA is the friction on the seabed part, V - VA the weight of
    // the suspended part.
    let friction = if s.LB > 0.0 {
        (p.CB * p.W * s.LB).min(s.H)
    } else {
        0.0
    };
    prop_assert!((s.H - s.HA - friction).abs() <= 1e-9 * T + 1e-9);
    prop_assert!((s.V - s.VA - p.W * (p.L - s.LB)).abs() <= 1e-9 * T + 1e-9 * p.W.abs() * p.L);
    // The profile (Eqs. 1, 6) ends at the spans, starts at the anchor tension, ends at the
    // fairlead tension, never dips below the seabed, and its slope matches the tension (Eq. 4/10).
    let end = profile_point(s.H, s.V, s.regime, p, l, p.L);
    let scale = l.abs() + h.abs() + p.L;
    prop_assert!(
        (end.x - l).abs() <= 1e-9 * scale,
        "x(L) = {} vs l = {}",
        end.x,
        l
    );
    prop_assert!(
        (end.z - h).abs() <= 1e-9 * scale,
        "z(L) = {} vs h = {}",
        end.z,
        h
    );
    prop_assert!((end.T - T).abs() <= 1e-9 * T);
    let start = profile_point(s.H, s.V, s.regime, p, l, 0.0);
    prop_assert!((start.T - s.anchor_tension()).abs() <= 1e-9 * T);
    let n = 40;
    for i in 1..n {
        let si = p.L * i as f64 / n as f64;
        let q = profile_point(s.H, s.V, s.regime, p, l, si);
        if p.anchor_on_seabed {
            prop_assert!(q.z >= -1e-9 * scale, "z({si}) = {} below the seabed", q.z);
        }
        // Slope: |(dx/ds, dz/ds)| = 1 + T/EA (elastic stretch), by central differences over
        // a step well inside the radius of curvature (H/|W| at the lowest point).
        let ds = 1e-5 * p.L.min(s.H / p.W.abs());
        if si - ds > s.LB || si + ds < s.LB {
            let a = profile_point(s.H, s.V, s.regime, p, l, si - ds);
            let b = profile_point(s.H, s.V, s.regime, p, l, si + ds);
            let stretch = (b.x - a.x).hypot(b.z - a.z) / (2.0 * ds);
            let want = 1.0 + q.T / p.EA;
            prop_assert!(
                (stretch - want).abs() <= 1e-5 * want,
                "stretch {stretch} vs {want}"
            );
        }
    }
    Ok(())
}

/// The solver's forces at (l, h), from a warm start, tightly converged.
fn forces_at(
    l: f64,
    h: f64,
    p: &LineProperties,
    guess: &ElementSolution,
) -> Option<(f64, f64, Regime)> {
    let tight = ElementOptions {
        tolerance: 1e-13,
        ..options()
    };
    let s = solve(l, h, p, Some((guess.H, guess.V)), &tight).ok()?;
    Some((s.H, s.V, s.regime))
}

/// Central differences of the solver's own forces (Richardson-extrapolated from steps d and
/// d/2, so the error is O(d^4)) against its analytic stiffness.
fn check_stiffness(
    s: &ElementSolution,
    l: f64,
    h: f64,
    p: &LineProperties,
) -> Result<(), TestCaseError> {
    // The step must be small against the distance over which the forces change by 100 %
    // (T / |K|): for a nearly straight line that is the few micrometres of its sag.
    let scale = l + h.abs() + p.L;
    let kmax = s
        .stiffness
        .iter()
        .flatten()
        .map(|x| x.abs())
        .fold(0.0, f64::max);
    let mut reach = scale.min(s.fairlead_tension() / kmax);
    // ... and against the distance over which each force changes by 100 % on its own (V grows
    // like sqrt(h) when the fairlead is close to the seabed).
    for (force, k) in [(s.H, s.stiffness[0][0]), (s.V, s.stiffness[1][1])] {
        if force != 0.0 && k != 0.0 {
            reach = reach.min((force / k).abs());
        }
    }
    let step = 1e-4 * reach;
    let mut fd = [[0.0; 2]; 2];
    for (j, (ul, uh)) in [(1.0, 0.0), (0.0, 1.0)].into_iter().enumerate() {
        if l - step * ul < 0.0 || (p.anchor_on_seabed && h - step * uh < 0.0) {
            return Ok(()); // too close to a boundary to difference both ways
        }
        let derivative = |d: f64| -> Option<(f64, f64)> {
            let (Hp, Vp, rp) = forces_at(l + d * ul, h + d * uh, p, s)?;
            let (Hm, Vm, rm) = forces_at(l - d * ul, h - d * uh, p, s)?;
            // A step that straddles a regime boundary says nothing about the derivative;
            // continuity there is tested on its own below.
            (rp == s.regime && rm == s.regime)
                .then(|| ((Hp - Hm) / (2.0 * d), (Vp - Vm) / (2.0 * d)))
        };
        let (Some(coarse), Some(fine)) = (derivative(step), derivative(step / 2.0)) else {
            return Ok(());
        };
        fd[0][j] = (4.0 * fine.0 - coarse.0) / 3.0;
        fd[1][j] = (4.0 * fine.1 - coarse.1) / 3.0;
    }
    let norm = fd.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
    let diff = s
        .stiffness
        .iter()
        .flatten()
        .zip(fd.iter().flatten())
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    // Rounding in the differenced forces: the floor times T, over the step.
    let noise = 4.0 * rounding_floor(s, l, h, p) * s.fairlead_tension() / step;
    prop_assert!(
        diff <= 1e-6 * norm + noise,
        "analytic {:?} vs central differences {:?} (rel {:e})",
        s.stiffness,
        fd,
        diff / norm
    );
    Ok(())
}

/// The solver recovers the forces the spans were made from, to 1e-7 of the tension or to the
/// accuracy that the rounded spans allow, whichever is larger.
fn recover(
    H: f64,
    V: f64,
    s: &ElementSolution,
    l: f64,
    h: f64,
    p: &LineProperties,
) -> Result<(), TestCaseError> {
    let T = H.hypot(V);
    let tol = (1e-7 + rounding_floor(s, l, h, p)) * T;
    prop_assert!((s.H - H).abs() <= tol, "H {} vs {}", s.H, H);
    prop_assert!((s.V - V).abs() <= tol, "V {} vs {}", s.V, V);
    Ok(())
}

proptest! {
    // 300 cases per property by default; PROPTEST_CASES=N for a longer run.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|n| n.parse().ok()).unwrap_or(300),
        ..ProptestConfig::default()
    })]

    /// Suspended lines, heavy or buoyant, anchor off the seabed: any H > 0 and V.
    #[test]
    fn suspended_lines(
        (L, EA, w) in line(),
        buoyant in any::<bool>(),
        H_over_wL in log_uniform(1e-4, 1e3),
        V_frac in -2.0..3.0f64,
    ) {
        let W = if buoyant { -w } else { w };
        let p = LineProperties { L, EA, W, CB: 0.0, anchor_on_seabed: false };
        let (H, V) = (H_over_wL * w * L, V_frac * W * L);
        let sp = catenary::suspended(H, V, &p);
        let s = solve(sp.l, sp.h, &p, None, &options()).unwrap();
        prop_assert_eq!(s.regime, Regime::FullySuspended);
        recover(H, V, &s, sp.l, sp.h, &p)?;
        check_solution(&s, sp.l, sp.h, &p)?;
        check_stiffness(&s, sp.l, sp.h, &p)?;
        // The same line defined from the other end: same H, the vertical forces swap.
        let r = solve(sp.l, -sp.h, &p, None, &options()).unwrap();
        let tol = (1e-7 + rounding_floor(&s, sp.l, sp.h, &p)) * s.fairlead_tension();
        prop_assert!((r.H - s.H).abs() <= tol);
        prop_assert!((r.V + s.VA).abs() <= tol, "{} vs {}", r.V, -s.VA);
        prop_assert!((r.VA + s.V).abs() <= tol);
    }

    /// Lines resting on the seabed, with and without friction (both friction regimes).
    #[test]
    fn seabed_contact_lines(
        (L, EA, W) in line(),
        H_over_wL in log_uniform(1e-4, 1e2),
        V_frac in 0.01..0.99f64,
        CB in prop_oneof![Just(0.0), 0.0..2.0f64],
    ) {
        let p = LineProperties { L, EA, W, CB, anchor_on_seabed: true };
        let (H, V) = (H_over_wL * W * L, V_frac * W * L);
        let sp = catenary::seabed_contact(H, V, &p);
        prop_assume!(sp.l > 0.0);
        let s = solve(sp.l, sp.h, &p, None, &options()).unwrap();
        prop_assert!(matches!(s.regime, Regime::SeabedContact
            | Regime::SeabedFrictionAnchorTensioned | Regime::SeabedFrictionAnchorSlack));
        recover(H, V, &s, sp.l, sp.h, &p)?;
        check_solution(&s, sp.l, sp.h, &p)?;
        check_stiffness(&s, sp.l, sp.h, &p)?;
    }

    /// Suspended lines whose anchor is on the seabed (V_A >= 0: taut and near-taut).
    #[test]
    fn anchored_suspended_lines(
        (L, EA, W) in line(),
        H_over_wL in log_uniform(1e-3, 1e3),
        V_frac in 1.0..4.0f64,
        CB in 0.0..2.0f64,
    ) {
        let p = LineProperties { L, EA, W, CB, anchor_on_seabed: true };
        let (H, V) = (H_over_wL * W * L, V_frac * W * L);
        let sp = catenary::suspended(H, V, &p);
        let s = solve(sp.l, sp.h, &p, None, &options()).unwrap();
        recover(H, V, &s, sp.l, sp.h, &p)?;
        check_solution(&s, sp.l, sp.h, &p)?;
        check_stiffness(&s, sp.l, sp.h, &p)?;
    }

    /// Lines longer than they can hang: H = 0, V = W L_h.
    #[test]
    fn slack_limit_lines((L, EA, W) in line(), h_frac in 0.0..1.0f64, l_frac in 0.0..1.0f64) {
        let p = LineProperties { L, EA, W, CB: 0.5, anchor_on_seabed: true };
        let h = h_frac * L * 0.9;
        let Lh = hanging_length(h, W, EA);
        let l = l_frac * (L - Lh);
        let s = solve(l, h, &p, None, &options()).unwrap();
        prop_assert_eq!(s.H, 0.0);
        prop_assert!((s.V - W * Lh).abs() <= 1e-12 * W * L);
        prop_assert!(matches!(s.regime, Regime::SlackLimit | Regime::VerticalOnSeabed));
    }

    /// Arbitrary finite inputs never panic or return NaN: a solution or a clear error.
    #[test]
    fn arbitrary_inputs_never_panic(
        l in prop_oneof![any::<f64>(), -1e4..1e4f64],
        h in prop_oneof![any::<f64>(), -1e4..1e4f64],
        L in prop_oneof![any::<f64>(), 0.0..1e4f64],
        EA in prop_oneof![any::<f64>(), 1e3..1e14f64],
        W in prop_oneof![any::<f64>(), -1e4..1e4f64],
        CB in prop_oneof![any::<f64>(), 0.0..3.0f64],
        on_seabed in any::<bool>(),
    ) {
        let p = LineProperties { L, EA, W, CB, anchor_on_seabed: on_seabed };
        if let Ok(s) = solve(l, h, &p, None, &options()) {
            for x in [s.H, s.V, s.HA, s.VA, s.LB] {
                prop_assert!(x.is_finite(), "{s:?}");
            }
            prop_assert!(s.H >= 0.0 && s.LB >= 0.0 && s.LB <= L);
        }
    }
}

/// Solutions on both sides of a regime boundary at (l, h) +/- a small horizontal move agree to
/// first order: forces differ by about the stiffness times the move.
fn assert_continuous(l: f64, h: f64, p: &LineProperties, sides: (Regime, Regime)) {
    let d = 1e-7 * p.L;
    let a = solve(l - d, h, p, None, &options()).unwrap();
    let b = solve(l + d, h, p, None, &options()).unwrap();
    assert_eq!(
        (a.regime, b.regime),
        sides,
        "the move must straddle the boundary"
    );
    let T = a.fairlead_tension();
    let k = a.stiffness[0][0].abs().max(a.stiffness[1][0].abs());
    assert!(
        (a.H - b.H).abs() <= 4.0 * k * d + 1e-9 * T,
        "H jumps: {} vs {}",
        a.H,
        b.H
    );
    assert!(
        (a.V - b.V).abs() <= 4.0 * k * d + 1e-9 * T,
        "V jumps: {} vs {}",
        a.V,
        b.V
    );
}

#[test]
fn continuous_across_touchdown() {
    for CB in [0.0, 1.0] {
        let p = LineProperties {
            L: 902.2,
            EA: 384.243e6,
            W: 698.0945,
            CB,
            anchor_on_seabed: true,
        };
        let sp = catenary::suspended(7e5, p.W * p.L, &p); // V_A = 0: touchdown
        let contact = if CB > 0.0 {
            Regime::SeabedFrictionAnchorTensioned
        } else {
            Regime::SeabedContact
        };
        assert_continuous(sp.l, sp.h, &p, (contact, Regime::FullySuspended));
    }
}

#[test]
fn continuous_across_gamma_zero() {
    let p = LineProperties {
        L: 902.2,
        EA: 384.243e6,
        W: 698.0945,
        CB: 1.0,
        anchor_on_seabed: true,
    };
    let H = 1e5;
    let LB = H / (p.CB * p.W); // gamma = LB - H/(CB W) = 0
    let sp = catenary::seabed_contact(H, p.W * (p.L - LB), &p);
    assert_continuous(
        sp.l,
        sp.h,
        &p,
        (
            Regime::SeabedFrictionAnchorSlack,
            Regime::SeabedFrictionAnchorTensioned,
        ),
    );
}

#[test]
fn continuous_as_l_goes_to_zero() {
    for (anchor_on_seabed, L) in [(false, 299.0), (true, 299.0), (false, 310.0), (true, 310.0)] {
        let p = LineProperties {
            L,
            EA: 1e9,
            W: 800.0,
            CB: 0.0,
            anchor_on_seabed,
        };
        let at_zero = solve(0.0, 300.0, &p, None, &options()).unwrap();
        for l in [1e-9, 1e-7, 1e-5] {
            let s = solve(l, 300.0, &p, None, &options()).unwrap();
            let T = at_zero.fairlead_tension();
            assert!(
                (s.V - at_zero.V).abs() <= 1e-6 * T,
                "{l}: V {} vs {}",
                s.V,
                at_zero.V
            );
            assert!(s.H <= 1e-3 * T * l.sqrt(), "{l}: H = {}", s.H);
            // The lateral stiffness at l = 0 is the limit of dH/dl (taut lines; for folded
            // lines it goes to zero like 1/ln(1/l)).
            if at_zero.regime == Regime::VerticalTaut {
                let k0 = at_zero.stiffness[0][0];
                assert!(
                    (s.stiffness[0][0] - k0).abs() <= 1e-4 * k0,
                    "{} vs {k0}",
                    s.stiffness[0][0]
                );
            }
        }
    }
}
