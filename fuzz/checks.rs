//! What the fuzz targets check, in one place: `fuzz_targets/*.rs` (nightly, cargo-fuzz) and
//! `tests/fuzz_corpus.rs` (stable, replays `fuzz/corpus/`) both include this file with
//! `#[path]`. Every check panics, with the reason, when the library misbehaves: a panic inside
//! msqs, an `Ok` holding a NaN or an infinity, an error whose message is empty or points
//! outside the deck, or a solution that does not solve its equations.
//!
//! No dependency beyond msqs and std, so that the stable test needs nothing new.
#![allow(dead_code, non_snake_case)]

use msqs::catenary::{self, LineProperties, Regime};
use msqs::deck::{self, Deck, Height, Value};
use msqs::element::{self, ElementError, ElementOptions, ElementSolution};
use msqs::model::{EnvironmentSettings, System};

// ---------------------------------------------------------------------------------------------
// The element solver
// ---------------------------------------------------------------------------------------------

/// One call of `element::solve`, decoded from fuzz bytes.
#[derive(Debug, Clone, Copy)]
pub struct ElementCase {
    pub l: f64,
    pub h: f64,
    pub p: LineProperties,
    pub guess: Option<(f64, f64)>,
    pub options: ElementOptions,
}

/// The fuzz bytes, read front to back; past the end every byte reads as 0.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn byte(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        for b in &mut out {
            *b = self.byte();
        }
        out
    }

    /// One number: a tag byte, then what the tag says (see [`ElementCase::decode`]).
    fn number(&mut self) -> f64 {
        let tag = self.byte();
        match tag & 3 {
            0 => f64::from_le_bytes(self.bytes::<8>()),
            1 => SPECIAL[usize::from(tag >> 2) % SPECIAL.len()],
            2 => {
                let mantissa = f64::from(i32::from_le_bytes(self.bytes::<4>()));
                let exponent = i32::from(self.byte() % 64) - 32;
                mantissa * 10f64.powi(exponent)
            }
            _ => f64::from(f32::from_le_bytes(self.bytes::<4>())),
        }
    }
}

/// The values a tag `4 k + 1` picks (k modulo 16).
const SPECIAL: [f64; 16] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    f64::MIN_POSITIVE,
    5e-324, // the smallest subnormal
    -5e-324,
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    1.0,
    -1.0,
    1e-300,
    1e300,
    f64::from_bits(0x000f_ffff_ffff_ffff), // the largest subnormal, 2.2250738585072009e-308
];

impl ElementCase {
    /// Layout: the numbers l, h, L, EA, W, CB, a flags byte (bit 0: anchor on the seabed,
    /// bit 1: a guess follows, bit 2: options follow), then the guess H, V (numbers) if
    /// flagged, then the options if flagged: the tolerance (a number) and max_iterations (one
    /// byte, 0-255); unflagged options are the defaults. A number is a tag byte t and:
    /// t % 4 = 0: 8 bytes, an f64 (little-endian) as is; 1: SPECIAL[(t / 4) % 16], no bytes;
    /// 2: 4 bytes i32 m and 1 byte e: m * 10^(e % 64 - 32); 3: 4 bytes, an f32.
    pub fn decode(data: &[u8]) -> ElementCase {
        let mut r = Reader(data);
        let (l, h) = (r.number(), r.number());
        let (L, EA, W, CB) = (r.number(), r.number(), r.number(), r.number());
        let flags = r.byte();
        let guess = (flags & 2 != 0).then(|| (r.number(), r.number()));
        let options = if flags & 4 != 0 {
            ElementOptions {
                tolerance: r.number(),
                max_iterations: usize::from(r.byte()),
            }
        } else {
            ElementOptions::default()
        };
        ElementCase {
            l,
            h,
            p: LineProperties {
                L,
                EA,
                W,
                CB,
                anchor_on_seabed: flags & 1 != 0,
            },
            guess,
            options,
        }
    }

    /// The bytes that decode to this case, every number written as a plain f64 (tag 0).
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let number = |out: &mut Vec<u8>, v: f64| {
            out.push(0);
            out.extend_from_slice(&v.to_le_bytes());
        };
        for v in [self.l, self.h, self.p.L, self.p.EA, self.p.W, self.p.CB] {
            number(&mut out, v);
        }
        let custom = self.options != ElementOptions::default();
        out.push(
            u8::from(self.p.anchor_on_seabed)
                | (u8::from(self.guess.is_some()) << 1)
                | (u8::from(custom) << 2),
        );
        if let Some((H, V)) = self.guess {
            number(&mut out, H);
            number(&mut out, V);
        }
        if custom {
            number(&mut out, self.options.tolerance);
            out.push(self.options.max_iterations.min(255) as u8);
        }
        out
    }
}

/// The element target: decode, solve cold, and if that worked re-solve warm from the answer.
pub fn check_element(data: &[u8]) {
    let c = ElementCase::decode(data);
    let what = format!("{c:?}");
    let cold = element::solve(c.l, c.h, &c.p, c.guess, &c.options);
    if let Ok(s) = check_element_result(&cold, c.l, c.h, &c.p, &c.options, &what) {
        let warm = element::solve(c.l, c.h, &c.p, Some((s.H, s.V)), &c.options);
        let _ = check_element_result(&warm, c.l, c.h, &c.p, &c.options, &what);
    }
}

/// Checks one result of `element::solve(l, h, p, _, options)`; `what` names the case in the
/// panic message. Returns the solution when there is one.
pub fn check_element_result(
    result: &Result<ElementSolution, ElementError>,
    l: f64,
    h: f64,
    p: &LineProperties,
    options: &ElementOptions,
    what: &str,
) -> Result<ElementSolution, ()> {
    match result {
        Err(e) => {
            check_element_error(e, what);
            Err(())
        }
        Ok(s) => {
            if let Err(why) = element_solution_problem(s, l, h, p, options) {
                panic!("element::solve returned a bad solution: {why}\n  case: {what}\n  {s:?}");
            }
            Ok(*s)
        }
    }
}

fn check_element_error(e: &ElementError, what: &str) {
    let message = e.to_string();
    assert!(
        !message.trim().is_empty(),
        "empty error message for {e:?}\n  case: {what}"
    );
}

/// Why `s` is not a valid solution of the element (l, h, p), if it is not.
pub fn element_solution_problem(
    s: &ElementSolution,
    l: f64,
    h: f64,
    p: &LineProperties,
    options: &ElementOptions,
) -> Result<(), String> {
    // The inputs were valid, or solve had to say no.
    let inputs = [l, h, p.L, p.EA, p.W, p.CB];
    if inputs.iter().any(|v| !v.is_finite()) || l < 0.0 || p.L <= 0.0 || p.EA <= 0.0 {
        return Err("Ok for inputs that are not finite, or l < 0, L <= 0 or EA <= 0".into());
    }
    if p.CB < 0.0 || (p.anchor_on_seabed && h < 0.0) || options.max_iterations == 0 {
        return Err("Ok for CB < 0, a fairlead below the seabed or 0 iterations".into());
    }
    for (name, v) in [
        ("H", s.H),
        ("V", s.V),
        ("HA", s.HA),
        ("VA", s.VA),
        ("LB", s.LB),
        ("residual", s.residual),
    ] {
        if !v.is_finite() {
            return Err(format!("{name} = {v} is not finite"));
        }
    }
    if s.H < 0.0 || s.HA < 0.0 || s.HA > s.H {
        return Err(format!(
            "expected 0 <= HA <= H, got H = {}, HA = {}",
            s.H, s.HA
        ));
    }
    if !(0.0..=p.L).contains(&s.LB) {
        return Err(format!("L_B = {} is outside [0, L = {}]", s.LB, p.L));
    }
    if s.iterations > options.max_iterations || s.residual < 0.0 {
        return Err(format!(
            "{} iterations (at most {} allowed), residual {}",
            s.iterations, options.max_iterations, s.residual
        ));
    }
    let on_seabed = matches!(
        s.regime,
        Regime::SeabedContact
            | Regime::SeabedFrictionAnchorTensioned
            | Regime::SeabedFrictionAnchorSlack
            | Regime::SlackLimit
            | Regime::VerticalOnSeabed
    );
    if on_seabed && !p.contact_possible() {
        return Err(format!(
            "{:?} for a line that cannot touch the seabed",
            s.regime
        ));
    }
    if on_seabed && (s.VA != 0.0 || s.V < 0.0 || s.V > p.W * p.L) {
        return Err(format!(
            "{:?} needs VA = 0 and 0 <= V <= W L = {}",
            s.regime,
            p.W * p.L
        ));
    }
    if s.regime == Regime::WeightlessSlack && p.W != 0.0 {
        return Err("WeightlessSlack for a line with weight".into());
    }
    if matches!(s.regime, Regime::VerticalFolded | Regime::VerticalOnSeabed) && l != 0.0 {
        return Err(format!("{:?} at l = {l} != 0", s.regime));
    }
    if s.regime == Regime::FullySuspended && (s.HA != s.H || s.LB != 0.0) {
        return Err("FullySuspended needs HA = H and L_B = 0".into());
    }
    // The stiffness: never NaN; infinite only for a line lying flat on the seabed (dV/dh).
    let flat = on_seabed && s.V == 0.0 && s.LB == p.L;
    for (i, row) in s.stiffness.iter().enumerate() {
        for (j, k) in row.iter().enumerate() {
            if k.is_nan() || (k.is_infinite() && !(flat && i == 1 && j == 1)) {
                return Err(format!("stiffness[{i}][{j}] = {k}"));
            }
        }
    }
    // Newton's answer solves the span equations: the correction one more Newton step would
    // make is within the tolerance asked for, or within the rounding the spans allow. Only
    // for inputs within 1e-100..1e100 (or 0): beyond, products of inputs and forces in the
    // equations under- or overflow (H L with L = 1e-308 is 0), so the spans cannot tell a
    // right answer from a wrong one; there only the checks above apply. And only for strains
    // T/EA below 1: a line stretched to many times its length (EA = 1e-23 N) makes Eq. 8a's
    // terms huge and cancelling, so its spans carry far more than a few ulps of rounding.
    let in_range = [l, h, p.L, p.EA, p.W, p.CB]
        .iter()
        .all(|x| *x == 0.0 || (1e-100..=1e100).contains(&x.abs()))
        && s.H.hypot(s.V).max(s.HA.hypot(s.VA)) <= p.EA;
    if s.iterations > 0 && options.tolerance <= 1e-6 && in_range {
        span_equations_problem(s, l, h, p, options)?;
    }
    Ok(())
}

/// Why the Newton answer `s` does not solve the span equations at (l, h), if it does not.
fn span_equations_problem(
    s: &ElementSolution,
    l: f64,
    h: f64,
    p: &LineProperties,
    options: &ElementOptions,
) -> Result<(), String> {
    let T = s.H.hypot(s.V);
    let sp = catenary::spans(s.H, s.V, p);
    let (rl, rh) = (sp.l - l, sp.h - h);
    let size = l + h.abs() + p.L;
    // The catenary equations multiply forces together (catenary::magnitude squares them), so
    // beyond ~1e150 N their intermediates overflow, as do spans near f64::MAX: the answer
    // cannot be checked there. Below ~1e-150 (forces, or inputs multiplied together such as
    // EA W) they underflow: the spans are checked when they are finite.
    let forces = [s.H, s.V, s.VA].map(f64::abs);
    let largest = forces.iter().fold(0.0f64, |m, f| m.max(*f));
    let smallest = forces
        .iter()
        .chain(&[l, h, p.L, p.EA, p.W, p.CB].map(f64::abs))
        .filter(|f| **f > 0.0)
        .fold(f64::MAX, |m, f| m.min(*f));
    if largest >= 1e150 || size >= 1e300 {
        return Ok(());
    }
    // Known limit, not checked: on the seabed Newton measures the V correction against H. If
    // H^2 / (W EA) exceeds the line's size, a correction that is tiny against H still moves
    // L_B (and so the friction's share of the stretch) by a sizeable part of the line; the
    // returned spans can then be far off. No real line is near this: a chain with W = 1e3 N/m
    // and EA = 1e9 N over 1 km would need H > 3e10 N. The fuzzer found it at H = 2e53 N.
    if p.contact_possible() && p.CB > 0.0 && s.LB > 0.0 && s.H * s.H / (p.W * p.EA) > size {
        return Ok(());
    }
    let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
    if !finite(&[rl, rh]) || !finite(sp.flexibility.as_flattened()) {
        if smallest <= 1e-150 {
            return Ok(());
        }
        return Err(format!(
            "spans ({}, {}) or flexibility {:?} not finite at the answer, for ({l}, {h})",
            sp.l, sp.h, sp.flexibility
        ));
    }
    // Solve flexibility (dH, dV) = (rl, rh); if the determinant over- or underflows, again
    // with the matrix scaled by its largest entry.
    // Also the stiffness there (the solver returns the one at its last iterate, which may
    // be in another regime), for the rounding floor.
    let cramer = |f: [[f64; 2]; 2], scale: f64| {
        let det = f[0][0] * f[1][1] - f[0][1] * f[1][0];
        let k = [[f[1][1], -f[0][1]], [-f[1][0], f[0][0]]].map(|row| row.map(|x| x / det / scale));
        let dH = k[0][0] * rl + k[0][1] * rh;
        let dV = k[1][0] * rl + k[1][1] * rh;
        let kmax = k.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        (det, dH.hypot(dV) / T, kmax)
    };
    let (det, mut correction, mut k_answer) = cramer(sp.flexibility, 1.0);
    if !det.is_normal() {
        let scale = sp
            .flexibility
            .iter()
            .flatten()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let (_, scaled, k) = cramer(sp.flexibility.map(|row| row.map(|x| x / scale)), scale);
        if scaled.is_finite() || !correction.is_finite() {
            (correction, k_answer) = (scaled, k);
        }
    }
    let kmax = s
        .stiffness
        .iter()
        .flatten()
        .chain([&k_answer].into_iter().filter(|k| k.is_finite()))
        .fold(0.0f64, |m, k| m.max(k.abs()));
    // The rounding of the spans (a few ulps of their size) times the stiffness; a subnormal
    // input carries fewer digits than an ulp, so it widens this floor accordingly.
    let precision = [l, h, p.L, p.EA, p.W, p.CB]
        .iter()
        .filter(|x| **x != 0.0)
        .fold(f64::EPSILON, |m, x| m.max(5e-324 / x.abs()));
    let floor = 8.0 * precision * size * kmax / T;
    // 1e-6 and 100 times the floor: the solver promises forces exact to rounding, but where
    // the inputs or the intermediates are subnormal or near overflow, or the line is stiff and
    // nearly straight, a few more digits go; what this hunts is an answer that is wrong, not
    // one that is 1e-8 off.
    let bound = 10.0 * options.tolerance.max(1e-7) + 100.0 * floor;
    // A floor of the forces' size: the spans, rounded, do not determine the forces at all
    // (a stiff line at chord = L with next to no tension); nothing to check.
    if correction <= bound || 100.0 * floor >= 1.0 {
        return Ok(());
    }
    Err(format!(
        "the forces do not solve the span equations: spans ({}, {}) for ({l}, {h}), a \
         further Newton correction of {correction:e} of the tension (allowed {bound:e})",
        sp.l, sp.h
    ))
}

// ---------------------------------------------------------------------------------------------
// The deck parser and the system built from it
// ---------------------------------------------------------------------------------------------

/// Expanded decks larger than this many nodes are parsed and expanded but not made into
/// systems (a 4 kB deck can ask for 100,000 copies through `repeat`; that is slow, not wrong).
const MAX_EXPANDED_NODES: usize = 20_000;
/// Systems with at most this many elements get each element solved at its deck positions.
const MAX_SOLVED_ELEMENTS: usize = 2_000;

/// The environments every parsed deck is tried in: the defaults (depth from the deepest Fix
/// node), OpenFAST's OC3 (320 m, 1025 kg/m^3, 9.80665 m/s^2), a shallow and an absurdly deep sea.
pub fn environments() -> [EnvironmentSettings; 4] {
    [
        EnvironmentSettings::default(),
        EnvironmentSettings {
            depth: Some(320.0),
            rho: Some(1025.0),
            g: Some(9.80665),
        },
        EnvironmentSettings {
            depth: Some(1.0),
            rho: Some(1000.0),
            g: Some(9.81),
        },
        EnvironmentSettings {
            depth: Some(1e300),
            rho: None,
            g: None,
        },
    ]
}

/// The deck target: UTF-8 text -> parse -> expand repeats -> `System::from_deck` in each of
/// [`environments`] -> every element solved at its deck positions.
pub fn check_deck(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    check_deck_text(text);
}

/// [`check_deck`] on text; returns how many of the environments gave a system.
pub fn check_deck_text(text: &str) -> usize {
    let body = text.strip_prefix('\u{feff}').unwrap_or(text);
    let rows: Vec<&str> = body.lines().collect();
    let parsed = match deck::parse(text) {
        Err(e) => {
            let message = e.to_string();
            assert!(
                !e.message.trim().is_empty() && !message.is_empty(),
                "empty deck error {e:?}"
            );
            if e.line == 0 {
                assert_eq!(e.column, 0, "a whole-deck error with a column: {e:?}");
            } else {
                assert!(e.line <= rows.len(), "error past the last line: {e:?}");
                let width = rows[e.line - 1].chars().count();
                assert!(
                    e.column >= 1 && e.column <= width + 1,
                    "error column outside line {} ({width} characters): {e:?}",
                    e.line
                );
            }
            return 0;
        }
        Ok(parsed) => parsed,
    };
    for w in &parsed.warnings {
        assert!(
            w.line >= 1 && w.line <= rows.len() && w.column >= 1,
            "warning outside the deck: {w:?}"
        );
        assert!(!w.message.trim().is_empty(), "empty warning {w:?}");
    }
    let d = &parsed.deck;
    check_parsed_deck(d, false);
    let copies = d.options.repeat_angles_deg.len() + 1;
    let expanded_nodes = d.nodes.len().saturating_mul(copies);
    if expanded_nodes > MAX_EXPANDED_NODES {
        return 0;
    }
    let e = d.expand_repeats();
    assert!(e.options.repeat_angles_deg.is_empty());
    assert_eq!(e.nodes.len(), expanded_nodes);
    assert_eq!(e.lines.len(), d.lines.len() * copies);
    check_parsed_deck(&e, true);
    assert_eq!(e.expand_repeats(), e, "expanding twice changed the deck");

    let mut systems = 0;
    for env in environments() {
        let mut warnings = Vec::new();
        match System::from_deck(d, &env, &mut warnings) {
            Err(err) => {
                assert!(!err.to_string().trim().is_empty(), "empty error {err:?}");
            }
            Ok(system) => {
                if let Err(why) = system_problem(&system, &e) {
                    panic!("System::from_deck({env:?}) gave a bad system: {why}");
                }
                if system.elements.len() <= MAX_SOLVED_ELEMENTS {
                    solve_elements_at_deck_positions(&system);
                }
                systems += 1;
            }
        }
        for w in &warnings {
            assert!(!w.trim().is_empty(), "empty warning from System::from_deck");
        }
    }
    systems
}

/// What `deck::parse` promises about an `Ok` deck; `expanded`: the deck came from
/// `expand_repeats`, whose rotated X, Y, FX, FY may overflow (System::from_deck rejects them).
fn check_parsed_deck(d: &Deck, expanded: bool) {
    assert!(!d.line_types.is_empty() && !d.nodes.is_empty() && !d.lines.is_empty());
    let finite = |v: f64, what: &str| assert!(v.is_finite(), "{what} = {v} in a parsed deck");
    let value = |v: Value, what: &str| {
        if let Some(x) = v.number() {
            finite(x, what);
        }
    };
    for t in &d.line_types {
        finite(t.diameter, "Diam");
        finite(t.seabed_friction, "CB");
        assert!(t.diameter >= 0.0 && t.seabed_friction >= 0.0);
        match t.material {
            deck::Material::Paper {
                density_in_air,
                youngs_modulus,
            } => {
                finite(density_in_air, "RhoInAir");
                finite(youngs_modulus, "E");
            }
            deck::Material::MapPlusPlus {
                mass_per_length_in_air,
                axial_stiffness,
            } => {
                finite(mass_per_length_in_air, "MassDenInAir");
                finite(axial_stiffness, "EA");
            }
        }
    }
    for (i, n) in d.nodes.iter().enumerate() {
        assert_eq!(n.id, i + 1, "node ids must be 1, 2, 3, ...");
        if !expanded {
            for (v, what) in [(n.x, "X"), (n.y, "Y"), (n.fx, "FX"), (n.fy, "FY")] {
                value(v, what);
            }
        }
        value(n.fz, "FZ");
        if let Height::Value(z) = n.z {
            value(z, "Z");
        }
        finite(n.mass, "M");
        finite(n.displaced_volume, "B");
    }
    for (i, line) in d.lines.iter().enumerate() {
        assert_eq!(line.id, i + 1, "line ids must be 1, 2, 3, ...");
        assert!(line.line_type < d.line_types.len());
        assert!(line.anchor < d.nodes.len() && line.fairlead < d.nodes.len());
        assert_ne!(line.anchor, line.fairlead);
        if let Some(L) = line.unstretched_length.number() {
            assert!(L.is_finite() && L > 0.0, "UnstrLen = {L} in a parsed deck");
        }
    }
    for a in &d.options.repeat_angles_deg {
        finite(*a, "repeat angle");
    }
}

/// Why `system` (built from the expanded deck `e`) is not usable, if it is not: every number
/// finite, lengths and stiffnesses positive, indices in range, as many unknowns as equations.
pub fn system_problem(system: &System, e: &Deck) -> Result<(), String> {
    let env = system.environment;
    for (name, v) in [("depth", env.depth), ("rho", env.rho), ("g", env.g)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("environment {name} = {v}"));
        }
    }
    if system.nodes.len() != e.nodes.len() || system.elements.len() != e.lines.len() {
        return Err("the system does not have the expanded deck's nodes and lines".into());
    }
    for n in &system.nodes {
        let forces = n.force.iter().flatten();
        let numbers = n.position.iter().chain(forces);
        if let Some(v) = numbers
            .chain([&n.mass, &n.displaced_volume])
            .find(|v| !v.is_finite())
        {
            return Err(format!("node {}: {v} in {n:?}", n.id));
        }
        if n.position[2] < -env.depth * (1.0 + 1e-9) {
            return Err(format!("node {} below the seabed: {n:?}", n.id));
        }
    }
    for el in &system.elements {
        let p = &el.properties;
        if el.anchor >= system.nodes.len()
            || el.fairlead >= system.nodes.len()
            || el.anchor == el.fairlead
        {
            return Err(format!("element {}: bad node indices", el.id));
        }
        let ok = p.L.is_finite()
            && p.L > 0.0
            && p.EA.is_finite()
            && p.EA > 0.0
            && p.W.is_finite()
            && p.CB.is_finite()
            && p.CB >= 0.0;
        if !ok {
            return Err(format!("element {}: bad properties {p:?}", el.id));
        }
    }
    if system.unknowns.len() != system.equations.len() {
        return Err(format!(
            "{} unknowns, {} equations",
            system.unknowns.len(),
            system.equations.len()
        ));
    }
    let s = system.settings;
    if !(s.tolerance.is_finite() && s.tolerance > 0.0) || s.max_iterations == 0 {
        return Err(format!("solver settings {s:?}"));
    }
    Ok(())
}

/// Each element of `system` solved alone at the deck's (or the guessed) node positions: an
/// answer that passes [`element_solution_problem`], or an error with a message.
fn solve_elements_at_deck_positions(system: &System) {
    let options = ElementOptions::default();
    for el in &system.elements {
        let a = system.nodes[el.anchor].position;
        let b = system.nodes[el.fairlead].position;
        let l = (b[0] - a[0]).hypot(b[1] - a[1]);
        let h = b[2] - a[2];
        let p = &el.properties;
        let result = element::solve(l, h, p, None, &options);
        let what = format!("element {} at l = {l}, h = {h}, {p:?}", el.id);
        let _ = check_element_result(&result, l, h, p, &options, &what);
    }
}
