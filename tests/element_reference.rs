//! Every case of `tests/data/single_line.json` (a copy of `../shared/reference/single_line.json`:
//! independent 40-digit solutions of the paper's Eqs. 1-10) against the element solver.
//! Tolerances, from the issue: |dH|, |dV|, |dHA|, |dVA| <= 1e-8 |T_fair| + 1e-6 N; L_B within
//! 1e-6 m; K_fairlead within 1e-6 relative (Frobenius).
#![allow(non_snake_case)]

use msqs::catenary::{LineProperties, Regime};
use msqs::element::{solve, ElementOptions};
use serde_json::Value;

fn reference() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/single_line.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn regime_of(expected: &Value) -> Regime {
    if expected["slack_limit"].as_bool() == Some(true) {
        return Regime::SlackLimit;
    }
    match expected["regime"].as_str().unwrap() {
        "fully suspended" => Regime::FullySuspended,
        "seabed contact" | "on seabed, stretched" => Regime::SeabedContact,
        "seabed contact, friction, anchor tension = 0 (friction-free zone gamma > 0)"
        | "on seabed, friction, anchor tension 0" => Regime::SeabedFrictionAnchorSlack,
        "seabed contact, friction, anchor tension > 0 (whole seabed length in tension)"
        | "on seabed, friction, anchor tension>0" => Regime::SeabedFrictionAnchorTensioned,
        "vertical, rest of line on seabed" => Regime::VerticalOnSeabed,
        "vertical, folded (hangs below anchor)" => Regime::VerticalFolded,
        "vertical taut" => Regime::VerticalTaut,
        "on seabed, slack" => Regime::SlackLimit,
        other => panic!("unmapped reference regime {other:?}"),
    }
}

#[test]
fn every_reference_case_matches() {
    let data = reference();
    let cases = data["cases"].as_array().unwrap();
    assert!(
        cases.len() >= 60,
        "reference file has {} cases",
        cases.len()
    );
    let mut failures = Vec::new();
    for case in cases {
        let id = case["id"].as_str().unwrap();
        let f = |k: &str| case[k].as_f64().unwrap();
        let p = LineProperties {
            L: f("L"),
            EA: f("EA"),
            W: f("W"),
            CB: f("CB"),
            anchor_on_seabed: case["anchor_on_seabed"].as_bool().unwrap(),
        };
        let e = &case["expected"];
        let s = match solve(f("l"), f("h"), &p, None, &ElementOptions::default()) {
            Ok(s) => s,
            Err(err) => {
                failures.push(format!("{id}: error {err}"));
                continue;
            }
        };
        let T = s.fairlead_tension();
        let force_tol = 1e-8 * T + 1e-6;
        let mut check = |name: &str, got: f64, tol: f64| {
            if let Some(want) = e[name].as_f64() {
                let within = (got - want).abs() <= tol; // false for NaN
                if !within {
                    failures.push(format!("{id}: {name} = {got:.12e}, expected {want:.12e}"));
                }
            }
        };
        check("H", s.H, force_tol);
        check("V", s.V, force_tol);
        check("HA", s.HA, force_tol);
        check("VA", s.VA, force_tol);
        check("LB", s.LB, 1e-6);
        if let Some(k) = e["K_fairlead"].as_array() {
            let want: Vec<f64> = k
                .iter()
                .flat_map(|row| row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
                .collect();
            let got: Vec<f64> = s.stiffness.iter().flatten().copied().collect();
            let norm = want.iter().map(|x| x * x).sum::<f64>().sqrt();
            let diff = got
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            let within = diff <= 1e-6 * norm; // false for NaN
            if !within {
                failures.push(format!(
                    "{id}: K_fairlead {got:?}, expected {want:?} (rel {:.2e})",
                    diff / norm
                ));
            }
        }
        let regime = regime_of(e);
        if s.regime != regime {
            failures.push(format!("{id}: regime {:?}, expected {regime:?}", s.regime));
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
