//! `msqs element`: one catenary line, or every case of a file.

use std::process::ExitCode;

use clap::Args;
use msqs::catenary::{profile_point, LineProperties, ProfilePoint};
use msqs::element::{solve, ElementError, ElementOptions, ElementSolution};
use serde_json::{json, Value};

#[derive(Args)]
pub struct ElementArgs {
    /// Horizontal span l from anchor to fairlead [m], >= 0.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "cases")]
    horizontal_span: Option<f64>,
    /// Vertical span h: fairlead height above the anchor [m]; negative if below.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "cases")]
    vertical_span: Option<f64>,
    /// Unstretched length L [m].
    #[arg(long, allow_hyphen_values = true, required_unless_present = "cases")]
    length: Option<f64>,
    /// Axial stiffness EA [N].
    #[arg(long, allow_hyphen_values = true, required_unless_present = "cases")]
    ea: Option<f64>,
    /// Submerged weight per unit length W [N/m]; negative for a buoyant line.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "cases")]
    weight: Option<f64>,
    /// Seabed friction coefficient CB [-] (used only with --on-seabed).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    friction: f64,
    /// The anchor lies on the seabed, so the line may rest on it.
    #[arg(long)]
    on_seabed: bool,
    /// Solve every case of FILE instead: a JSON object whose `cases` array has the fields
    /// id, l, h, L, EA, W, CB, anchor_on_seabed (the schema of single_line.json).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["horizontal_span", "vertical_span", "length", "ea", "weight", "on_seabed"])]
    cases: Option<std::path::PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Add N points (s, x, z, T) of the line profile, evenly spaced in s from 0 to L (N >= 2).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    profile: Option<usize>,
    /// Newton tolerance: the last correction relative to the forces [-].
    #[arg(long, default_value_t = ElementOptions::default().tolerance, allow_hyphen_values = true)]
    tolerance: f64,
    /// Newton iteration limit.
    #[arg(long, default_value_t = ElementOptions::default().max_iterations, allow_hyphen_values = true)]
    max_iterations: usize,
}

fn profile(s: &ElementSolution, p: &LineProperties, l: f64, n: usize) -> Vec<ProfilePoint> {
    (0..n)
        .map(|i| {
            let arc = p.L * i as f64 / (n - 1) as f64;
            profile_point(s.H, s.V, s.regime, p, l, arc)
        })
        .collect()
}

fn solution_json(s: &ElementSolution) -> Value {
    json!({
        "H": s.H, "V": s.V, "HA": s.HA, "VA": s.VA, "LB": s.LB,
        "T_fair": s.fairlead_tension(), "T_anch": s.anchor_tension(),
        "regime": s.regime.id(), "regime_description": s.regime.describe(),
        "K_fairlead": s.stiffness, "iterations": s.iterations, "residual": s.residual,
    })
}

pub fn run(args: &ElementArgs) -> Result<ExitCode, String> {
    let options = ElementOptions {
        tolerance: args.tolerance,
        max_iterations: args.max_iterations,
    };
    super::check_profile(args.profile)?;
    if let Some(path) = &args.cases {
        return run_cases(path, args, &options);
    }
    let p = LineProperties {
        L: args.length.unwrap_or_default(),
        EA: args.ea.unwrap_or_default(),
        W: args.weight.unwrap_or_default(),
        CB: args.friction,
        anchor_on_seabed: args.on_seabed,
    };
    let (l, h) = (
        args.horizontal_span.unwrap_or_default(),
        args.vertical_span.unwrap_or_default(),
    );
    let s = match solve(l, h, &p, None, &options) {
        Ok(s) => s,
        // The inputs were fine but Newton failed or the forces overflow: exit 1, like a
        // failed `msqs solve`; an input error is a bad argument (exit 2).
        Err(e @ (ElementError::NoConvergence { .. } | ElementError::Overflow { .. })) => {
            eprintln!("msqs: {e}");
            return Ok(ExitCode::from(1));
        }
        Err(e) => return Err(e.to_string()),
    };
    let points = args.profile.map(|n| profile(&s, &p, l, n));
    if args.json {
        let mut out = solution_json(&s);
        if let Some(points) = &points {
            out["profile"] = json!(points);
        }
        super::output::json(&out);
    } else {
        print_table(&s, l, h, &p, points.as_deref());
    }
    Ok(ExitCode::SUCCESS)
}

fn print_table(
    s: &ElementSolution,
    l: f64,
    h: f64,
    p: &LineProperties,
    points: Option<&[ProfilePoint]>,
) {
    outln!(
        "element: l = {l} m, h = {h} m, L = {} m, EA = {:e} N, W = {} N/m, CB = {}, anchor {}",
        p.L,
        p.EA,
        p.W,
        p.CB,
        if p.anchor_on_seabed {
            "on the seabed"
        } else {
            "off the seabed"
        }
    );
    outln!("regime:  {}", s.regime);
    let rows = [
        ("H", "horizontal fairlead force", s.H, "N"),
        ("V", "vertical fairlead force", s.V, "N"),
        ("HA", "horizontal anchor force", s.HA, "N"),
        ("VA", "vertical anchor force", s.VA, "N"),
        ("LB", "length on the seabed", s.LB, "m"),
        ("T_fair", "fairlead tension", s.fairlead_tension(), "N"),
        ("T_anch", "anchor tension", s.anchor_tension(), "N"),
    ];
    for (symbol, name, value, unit) in rows {
        outln!("  {symbol:<7} {value:>20.6} {unit:<2}  {name}");
    }
    let k = s.stiffness;
    outln!("  K_fairlead [N/m]  [[dH/dl, dH/dh], [dV/dl, dV/dh]]");
    outln!("    [{:>16.6e} {:>16.6e}]", k[0][0], k[0][1]);
    outln!("    [{:>16.6e} {:>16.6e}]", k[1][0], k[1][1]);
    outln!(
        "solver:  {} Newton iterations, last correction {:.2e} (relative)",
        s.iterations,
        s.residual
    );
    if let Some(points) = points {
        outln!("profile:");
        outln!(
            "  {:>12} {:>14} {:>14} {:>16}",
            "s [m]",
            "x [m]",
            "z [m]",
            "T [N]"
        );
        for q in points {
            outln!("  {:>12.4} {:>14.6} {:>14.6} {:>16.3}", q.s, q.x, q.z, q.T);
        }
    }
}

fn run_cases(
    path: &std::path::Path,
    args: &ElementArgs,
    options: &ElementOptions,
) -> Result<ExitCode, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let data: Value =
        serde_json::from_str(&text).map_err(|e| format!("{} is not JSON: {e}", path.display()))?;
    let cases = data["cases"]
        .as_array()
        .ok_or_else(|| format!("{} has no `cases` array", path.display()))?;
    let mut results = Vec::with_capacity(cases.len());
    let mut failed = 0;
    for (index, case) in cases.iter().enumerate() {
        let id = case["id"]
            .as_str()
            .map(str::to_owned)
            .unwrap_or_else(|| format!("#{index}"));
        match case_inputs(case) {
            Err(message) => {
                failed += 1;
                results.push(json!({"id": id, "error": message}));
            }
            Ok((l, h, p)) => match solve(l, h, &p, None, options) {
                Ok(s) => {
                    let mut out = solution_json(&s);
                    out["id"] = json!(id);
                    if let Some(n) = args.profile {
                        out["profile"] = json!(profile(&s, &p, l, n));
                    }
                    results.push(out);
                }
                Err(e) => {
                    failed += 1;
                    results.push(json!({"id": id, "error": e.to_string()}));
                }
            },
        }
    }
    if args.json {
        let out = json!({ "results": results });
        super::output::json(&out);
    } else {
        outln!(
            "{:<26} {:>16} {:>16} {:>16} {:>16} {:>12}  regime",
            "id",
            "H [N]",
            "V [N]",
            "HA [N]",
            "VA [N]",
            "LB [m]"
        );
        for r in &results {
            if let Some(e) = r["error"].as_str() {
                outln!("{:<26} error: {e}", r["id"].as_str().unwrap_or("?"));
            } else {
                let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
                outln!(
                    "{:<26} {:>16.4} {:>16.4} {:>16.4} {:>16.4} {:>12.4}  {}",
                    r["id"].as_str().unwrap_or("?"),
                    f("H"),
                    f("V"),
                    f("HA"),
                    f("VA"),
                    f("LB"),
                    r["regime"].as_str().unwrap_or("?")
                );
            }
        }
    }
    eprintln!(
        "msqs: solved {} of {} cases from {}{}",
        results.len() - failed,
        results.len(),
        path.display(),
        if failed > 0 {
            format!(", {failed} with errors")
        } else {
            String::new()
        }
    );
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The inputs of one case; an error names the missing or mistyped field.
fn case_inputs(case: &Value) -> Result<(f64, f64, LineProperties), String> {
    let number = |k: &str| {
        case[k]
            .as_f64()
            .ok_or_else(|| format!("field `{k}` is missing or not a number"))
    };
    let on_seabed = case["anchor_on_seabed"]
        .as_bool()
        .ok_or_else(|| "field `anchor_on_seabed` is missing or not true/false".to_string())?;
    Ok((
        number("l")?,
        number("h")?,
        LineProperties {
            L: number("L")?,
            EA: number("EA")?,
            W: number("W")?,
            CB: number("CB")?,
            anchor_on_seabed: on_seabed,
        },
    ))
}
