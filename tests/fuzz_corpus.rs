//! The committed fuzz corpus (fuzz/corpus/), replayed on stable through the fuzz targets' own
//! checks (fuzz/checks.rs), so that CI sees at once if an input the fuzzer once explored now
//! panics or gives a bad answer. Regression cases for bugs the fuzzer found are at the end.
#![allow(non_snake_case)]

#[path = "../fuzz/checks.rs"]
mod checks;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// Every file in fuzz/corpus/<target>, sorted by name.
fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("corpus entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p, bytes)
        })
        .collect()
}

/// Runs `check` on every corpus file of `target`; fails naming every file that panicked.
fn replay(target: &str, at_least: usize, check: fn(&[u8])) {
    let files = corpus(target);
    assert!(
        files.len() >= at_least,
        "fuzz/corpus/{target} has {} files, expected at least {at_least}",
        files.len()
    );
    let failed: Vec<String> = files
        .iter()
        .filter(|(_, bytes)| catch_unwind(AssertUnwindSafe(|| check(bytes))).is_err())
        .map(|(path, _)| path.display().to_string())
        .collect();
    assert!(
        failed.is_empty(),
        "{} of {} corpus files failed (messages above):\n  {}",
        failed.len(),
        files.len(),
        failed.join("\n  ")
    );
}

#[test]
fn deck_parser_corpus_replays() {
    replay("deck_parser", 6, checks::check_deck);
}

#[test]
fn element_solver_corpus_replays() {
    replay("element_solver", 10, checks::check_element);
}

/// The shared decks themselves (the corpus's seeds) go through the deck checks too, and each
/// becomes a system in at least one of the checks' environments (so the system checks run).
#[test]
fn shared_decks_pass_the_deck_checks() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/decks");
    for name in [
        "fig4.map",
        "fig5.map",
        "fig8.map",
        "OC3Hywind_MAP.dat",
        "OC4Semi_MAP.dat",
    ] {
        let text = std::fs::read_to_string(dir.join(name)).expect(name);
        assert!(checks::check_deck_text(&text) >= 1, "{name} gave no system");
    }
}

// ---------------------------------------------------------------------------------------------
// Regression cases: bugs the fuzzer found, each fixed in the library.
// ---------------------------------------------------------------------------------------------

use msqs::catenary::LineProperties;
use msqs::element::{solve, ElementOptions};

type Solved = Result<msqs::element::ElementSolution, msqs::element::ElementError>;

/// Solves cold and checks with the fuzz target's checks; returns what `solve` said.
fn solve_checked(l: f64, h: f64, p: LineProperties) -> Solved {
    solve_checked_from(l, h, p, None)
}

/// Solves from `guess` and checks with the fuzz target's checks.
fn solve_checked_from(l: f64, h: f64, p: LineProperties, guess: Option<(f64, f64)>) -> Solved {
    let o = ElementOptions::default();
    let result = solve(l, h, &p, guess, &o);
    let _ = checks::check_element_result(&result, l, h, &p, &o, "regression case");
    result
}

/// element_solver, found in the first minute: a line so soft (EA = 8e-305 N) that its
/// flexibility (~ L/EA = 4e306 m/N) has an infinite determinant. The 2x2 inverse came out
/// exactly zero, so the Newton step was zero and passed for convergence at the initial guess:
/// Ok(H = 3.1e-298 N), whose spans are l = 1.1e9 m for l = 4e-312 m. Fixed in
/// `element::invert` (scaled when the determinant over- or underflows; a zero or non-finite
/// inverse is refused).
#[test]
fn soft_line_flexibility_overflow_is_not_convergence() {
    let p = LineProperties {
        L: 310.0,
        EA: 8.487983163861089e-305,
        W: 2.0000000000106866,
        CB: 5.406280517578125,
        anchor_on_seabed: false,
    };
    // Now a NoConvergence error (H cannot fall to the ~1e-318 N the span asks for); an Ok
    // would have to pass the checks, which solve_checked applies.
    let r = solve_checked(4.3670839159e-312, 292.0, p);
    assert!(r.is_err() || r.unwrap().H < 1e-300);
}

/// element_solver: a weightless line with L = 3.4e-310 m (subnormal) and EA = 3.4e178 N,
/// stretched to 3.5e-310 m. Its forces are finite (H = 6.6e176 N) but EA/L overflows, and the
/// solver returned Ok with a stiffness of NaNs. Fixed in `element::representable`: a
/// non-finite stiffness is an `Overflow` error (the one infinity kept is the documented
/// dV/dh of a line lying flat on the seabed).
#[test]
fn overflowing_stiffness_is_an_error() {
    let p = LineProperties {
        L: 3.4401795763129e-310,
        EA: 3.444422103086961e178,
        W: 0.0,
        CB: 0.0,
        anchor_on_seabed: true,
    };
    let e = solve_checked(3.50574924625373e-310, 0.0, p).unwrap_err();
    assert!(
        matches!(e, msqs::element::ElementError::Overflow { .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("stiffness dH/dl"), "{e}");
    // The flat line's infinite dV/dh is still a result.
    let flat = LineProperties {
        L: 900.0,
        EA: 1e9,
        W: 800.0,
        CB: 0.1,
        anchor_on_seabed: true,
    };
    let s = solve_checked(902.0, 0.0, flat).unwrap();
    assert_eq!(s.stiffness[1][1], f64::INFINITY);
}

/// element_solver: a line that can rest on the seabed, converging to a tiny V. Newton applied
/// its last correction even though it made V negative (-9e-12 N), and returned Ok with
/// L_B = L - V/W = 2.6e298 m on a line of L = 4.2e-314 m. Fixed in `element::newton`: the
/// last correction is applied only if it keeps V > 0 where the line may rest on the seabed,
/// as it already was only if it kept H > 0 (V > 0, as Eqs. 8 need).
#[test]
fn last_newton_correction_keeps_v_non_negative_on_the_seabed() {
    let p = LineProperties {
        L: 4.243991582e-314,
        EA: 1.38214128116e-312,
        W: 3.5005444615485e-310,
        CB: 0.0,
        anchor_on_seabed: true,
    };
    let guess = Some((1.9887666359999998e-23, 700000000.0));
    let s = solve_checked_from(325.0, 1.216837266371126e-309, p, guess).unwrap();
    assert!(s.V >= 0.0 && s.LB <= p.L, "{s:?}");
}

/// The relative Newton correction at `s` (how far its forces are from solving the spans) and
/// the relative error of V it implies.
fn correction(
    s: &msqs::element::ElementSolution,
    l: f64,
    h: f64,
    p: &LineProperties,
) -> (f64, f64) {
    let sp = msqs::catenary::spans(s.H, s.V, p);
    let (rl, rh) = (sp.l - l, sp.h - h);
    let f = sp.flexibility;
    let det = f[0][0] * f[1][1] - f[0][1] * f[1][0];
    let dH = (f[1][1] * rl - f[0][1] * rh) / det;
    let dV = (-f[1][0] * rl + f[0][0] * rh) / det;
    (dH.hypot(dV) / s.H.hypot(s.V), (dV / s.V).abs())
}

/// element_solver: an absurd line (L = 1e-71 m, EA = 1e300 N, h = 8e24 m) whose true tension
/// (~1e395 N) overflows. From a poor guess, the first Newton correction (6.6e144 times the
/// forces) passed the "below the rounding level" test, because that level (rounding of spans
/// 8e24 m long, times the iterate's stiffness) was larger still, and Ok(H = 2.9e147 N) came
/// back. Fixed in `element::newton`: a correction of 1 % of the forces or more is never
/// rounding noise (NOISE_CAP).
#[test]
fn a_huge_correction_is_not_rounding_noise() {
    let p = LineProperties {
        L: 1.087127115822382e-71,
        EA: 1e300,
        W: 4.343987529864535e-5,
        CB: 3.306914559411805e-28,
        anchor_on_seabed: false,
    };
    let guess = Some((437.918234, 2.6e-31));
    let r = solve_checked_from(6.142839255759228e-183, 8.08458778e24, p, guess);
    assert!(r.is_err(), "{r:?}");
}

/// element_solver, then the same on a real chain: for a line resting on the seabed, Newton
/// measured the V correction against max(|V|, |V - W L|, H), and V - W L (the weight of the
/// part on the seabed) can dwarf V: a chain 1 um above the seabed came back with V wrong in
/// the 5th digit (10.540976 N for 10.540868 N), and a fuzzed one (W = 2.8e26 N/m) with V off
/// by 50 %. Fixed in `element::newton`: the scale is max(|V|, |V_A|, H) with V_A = 0 on the
/// seabed, as `ElementOptions::tolerance` documents.
#[test]
fn seabed_lines_converge_in_v_relative_to_v() {
    let chain = LineProperties {
        L: 900.0,
        EA: 1e9,
        W: 5000.0,
        CB: 0.0,
        anchor_on_seabed: true,
    };
    for (l, h) in [(900.01, 1e-6), (900.1, 1e-6), (900.01, 1e-4)] {
        let s = solve_checked(l, h, chain).unwrap();
        let (c, dV) = correction(&s, l, h, &chain);
        assert!(
            c < 1e-12 && dV < 1e-10,
            "l {l}, h {h}: correction {c:e}, V off by {dV:e}"
        );
    }
    let fuzzed = LineProperties {
        L: 900.0,
        EA: 1e9,
        W: 2.846048346247208e26,
        CB: 1.3068413098362135e-14,
        anchor_on_seabed: true,
    };
    let guess = Some((2.846048346247208e26, 2.846048346247208e26));
    let _ = solve_checked_from(900.5, 6.95335581042533e-309, fuzzed, guess);
}

/// element_solver: a taut, nearly weightless line (W = -2.5e-265 N/m) whose V and V_A are
/// both about -7e-248 N. Their product underflows to 0, so `catenary::divided_differences`
/// took the branch for opposite signs and cancelled asinh(V/H) - asinh(V_A/H) to noise: the
/// spans of the right forces came out l = 886.05 m for 900.5 m, and a warm re-solve returned
/// them as a solution. Fixed: the signs are compared, not multiplied.
#[test]
fn tiny_same_sign_vertical_forces_do_not_cancel() {
    let p = LineProperties {
        L: 900.0,
        EA: 1e9,
        W: -2.481114772126562e-265,
        CB: 3.5310009961662e-310,
        anchor_on_seabed: false,
    };
    let sp = msqs::catenary::spans(555555.5555555556, -7.151111669042735e-248, &p);
    assert!((sp.l - 900.5).abs() < 1e-9, "{sp:?}");
    let (l, h) = (900.5, 6.953366915156723e-309);
    let cold = solve_checked_from(l, h, p, Some((2.350988701644575e-38, 0.0))).unwrap();
    let warm = solve_checked_from(l, h, p, Some((cold.H, cold.V))).unwrap();
    assert!((warm.H - 555555.5555555556).abs() < 1e-6, "{warm:?}");
}

/// element_solver: a taut line whose V and V_A are 1e-262 N or less against H = 7.8e106 N.
/// V/H underflows to 0, the divided differences of Eq. 3a came out 0 instead of 1/H, and the
/// spans of the right forces were l = 0.5 m for 900.5 m (Ok from a warm re-solve). Fixed in
/// `catenary::divided_differences`: for |V|, |V_A| < 1e-8 H both are 1/H to rounding.
#[test]
fn forces_far_below_h_do_not_underflow_the_spans() {
    let p = LineProperties {
        L: 900.0,
        EA: 1.3998404638611276e110,
        W: -2.481040258324024e-265,
        CB: 3.53107642648535e-310,
        anchor_on_seabed: false,
    };
    let sp = msqs::catenary::spans(7.776891465895153e106, 0.0, &p);
    assert!((sp.l - 900.5).abs() < 1e-9, "{sp:?}");
    let (l, h) = (900.5, 6.953355807835004e-309);
    let cold = solve_checked_from(l, h, p, Some((2.350988701644575e-38, 0.0))).unwrap();
    let _ = solve_checked_from(l, h, p, Some((cold.H, cold.V)));
}

/// element_solver, against the first version of the fix above (which let V = 0 through): the
/// last correction brought V to exactly 0 on a line resting on the seabed, where Eqs. 8 need
/// V > 0 (their flexibility is singular there), and the answer came back as a flat line with
/// a finite stiffness. The rule is V > 0. (The code before either fix returns no V = 0 here.)
#[test]
fn last_newton_correction_keeps_v_positive_on_the_seabed() {
    let p = LineProperties {
        L: 5.6583199685747316e-241,
        EA: 2.35802126e-10,
        W: 2.35802126e-10,
        CB: 2.35803716e-10,
        anchor_on_seabed: true,
    };
    let guess = Some((1.7550704299019954e-30, 2.44190872e-10));
    let r = solve_checked_from(9.230868984453411e-125, 1.954574683096339e-308, p, guess);
    if let Ok(s) = r {
        assert!(s.V > 0.0, "{s:?}");
    }
}

/// element_solver: h = 0 with W = f64::MAX: `catenary::hanging_length` computed 2 W h / EA
/// as (2 W) h / EA = inf x 0 = NaN, the slack-limit test `l <= L - L_h` failed on the NaN,
/// and a line shorter than L went to the flat-on-the-seabed closed form: Ok with H < 0.
/// Fixed: 2 (W h / EA), so L_h(0) = 0 and the line is at the slack limit.
#[test]
fn hanging_length_at_the_seabed_is_zero_for_any_weight() {
    assert_eq!(
        msqs::catenary::hanging_length(0.0, f64::MAX, 2.220446049250313e-16),
        0.0
    );
    let p = LineProperties {
        L: 2.220446049250313e-16,
        EA: 2.220446049250313e-16,
        W: f64::MAX,
        CB: 0.0,
        anchor_on_seabed: true,
    };
    let r = solve_checked(1.2489627477486805e-38, 0.0, p);
    if let Ok(s) = r {
        assert!(s.H >= 0.0, "{s:?}");
    }
}

/// Not found by the fuzzer in its runs but by reading `expand_repeats` while writing the deck
/// checks, then confirmed through the deck_parser target (corpus file
/// seed-regression-repeat-overflow): MAP++'s `repeat 45` of a node at X = Y = 1.7e308 rotates
/// it to X = inf, and `System::from_deck` took the copy as a node at infinity. Fixed in
/// `model::convert_node`: every coordinate and given force must be finite.
#[test]
fn a_repeat_copy_that_overflows_is_a_bad_node() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/decks/OC3Hywind_MAP.dat");
    let text = std::fs::read_to_string(path).unwrap();
    let text = text
        .replace("853.87   0 ", "1.7e308   1.7e308 ")
        .replace("repeat 240 120", "repeat 45");
    let parsed = msqs::deck::parse(&text).expect("the deck itself is fine");
    let env = msqs::model::EnvironmentSettings {
        depth: Some(320.0),
        ..Default::default()
    };
    let e = msqs::model::System::from_deck(&parsed.deck, &env, &mut Vec::new()).unwrap_err();
    let message = e.to_string();
    assert!(
        message.starts_with("node 3: X must be finite, got inf"),
        "{message}"
    );
    assert_eq!(checks::check_deck_text(&text), 0);
}
