//! Running scenes: each solved at its offsets or poses in turn (warm-started), every
//! solution checked, a failed solve rejected only with the scan's evidence; and the results
//! summed up per family.

use std::time::Instant;

use crate::equilibrium::{Equilibrium, Solution};
use crate::model::System;

use super::check::{check, Check};
use super::scan::no_equilibrium;
use super::scene::{Family, Scene};

/// How a scene ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Solved and checked.
    Verified,
    /// No equilibrium exists; the reason in words.
    Rejected(String),
    /// The solver failed where a solution should exist, or returned one that does not verify.
    Failed(String),
}

/// One scene's result.
#[derive(Debug, Clone)]
pub struct SceneResult {
    pub index: usize,
    pub family: Family,
    pub description: String,
    pub outcome: Outcome,
    /// Whether a node rested on the seabed in at least one of the solves.
    pub on_seabed: bool,
    /// Largest span residual over the solves [-].
    pub span_residual: f64,
    /// Largest force residual over the solves [-].
    pub force_residual: f64,
    /// Mean wall time per solve [s].
    pub solve_time: f64,
    /// Per solve, a one-line account (for `--only`).
    pub log: Vec<String>,
}

/// Solves `scene` at each of its offsets and checks every solution.
pub fn run_scene(scene: &Scene) -> SceneResult {
    let system = &scene.system;
    let vessels = system.vessel_nodes();
    let mut eq = Equilibrium::new(system.clone());
    let mut result = SceneResult {
        index: scene.index,
        family: scene.family,
        description: scene.description.clone(),
        outcome: Outcome::Verified,
        on_seabed: false,
        span_residual: 0.0,
        force_residual: 0.0,
        solve_time: 0.0,
        log: Vec::new(),
    };
    let mut time = 0.0;
    let mut solves = 0;
    for (step, offset) in scene.offsets.iter().enumerate() {
        let mut positions = Vec::new();
        if let Some(poses) = scene.poses.get(step) {
            crate::body::place_bodies(&mut eq, poses).expect("finite poses");
            positions.extend(vessels.iter().map(|&v| (v, eq.positions()[v])));
        }
        for &v in vessels.iter().filter(|_| scene.poses.is_empty()) {
            let p = system.nodes[v].position;
            let moved = [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
            eq.set_position(v, moved).expect("finite position");
            positions.push((v, moved));
        }
        let t0 = Instant::now();
        let solved = eq.solve();
        time += t0.elapsed().as_secs_f64();
        solves += 1;
        let solution = match solved {
            Ok(s) => s,
            Err(e) => {
                result.log.push(format!("step {step}: solver error: {e}"));
                // A rejection needs independent evidence that the model has no equilibrium.
                result.outcome = match no_equilibrium(system, &positions) {
                    Ok(reason) => Outcome::Rejected(format!("step {step}: {reason} (solver: {e})")),
                    Err(why) => Outcome::Failed(format!("step {step}: solver error: {e} ({why})")),
                };
                break;
            }
        };
        let resting = resting_nodes(system, &solution);
        result.on_seabed |= !resting.is_empty();
        let c = check(system, &solution);
        result
            .log
            .push(step_log(step, offset, &solution, &c, &resting));
        result.span_residual = result.span_residual.max(c.span_residual);
        result.force_residual = result.force_residual.max(c.force_residual);
        if !c.verified() {
            result.outcome = Outcome::Failed(format!("step {step}: {}", c.problems.join("; ")));
            break;
        }
    }
    result.solve_time = time / solves.max(1) as f64;
    result
}

/// The nodes resting on the seabed in `solution`, each with its reaction R [N], in words.
fn resting_nodes(system: &System, solution: &Solution) -> Vec<String> {
    solution
        .seabed_reactions
        .iter()
        .zip(&system.nodes)
        .filter_map(|(r, n)| r.map(|r| format!("node {} R={r:.6e}", n.id)))
        .collect()
}

/// One solve's account: its offset, iterations, residuals, each element's regime and (H, V),
/// and the nodes `resting` on the seabed.
fn step_log(
    step: usize,
    offset: &[f64; 3],
    solution: &Solution,
    c: &Check,
    resting: &[String],
) -> String {
    let regimes: Vec<String> = solution
        .elements
        .iter()
        .map(|s| {
            format!(
                "{}(H={:.6e}, V={:.6e})",
                s.solution.regime.id(),
                s.solution.H,
                s.solution.V
            )
        })
        .collect();
    format!(
        "step {step}: offset {offset:?}, {} outer iterations, span residual {:.3e}, force \
         residual {:.3e}; {}{}",
        solution.iterations,
        c.span_residual,
        c.force_residual,
        regimes.join(" "),
        if resting.is_empty() {
            String::new()
        } else {
            format!("; on the seabed: {}", resting.join(", "))
        }
    )
}

/// The table row of one family.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilySummary {
    pub family: Family,
    pub count: usize,
    pub verified: usize,
    /// Verified scenes with a node resting on the seabed in at least one solve.
    pub on_seabed: usize,
    pub rejected: usize,
    pub failed: usize,
    pub median_span_residual: f64,
    pub max_span_residual: f64,
    pub median_force_residual: f64,
    pub max_force_residual: f64,
    /// Median over the scenes of the mean time per solve [s].
    pub median_solve_time: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Summarises results per family (families without scenes are left out).
pub fn summarise(results: &[SceneResult]) -> Vec<FamilySummary> {
    Family::ALL
        .iter()
        .filter_map(|&family| {
            let rs: Vec<&SceneResult> = results.iter().filter(|r| r.family == family).collect();
            if rs.is_empty() {
                return None;
            }
            let count_of = |f: fn(&Outcome) -> bool| rs.iter().filter(|r| f(&r.outcome)).count();
            let solved: Vec<&&SceneResult> = rs
                .iter()
                .filter(|r| !matches!(r.outcome, Outcome::Rejected(_)))
                .collect();
            let spans: Vec<f64> = solved.iter().map(|r| r.span_residual).collect();
            let forces: Vec<f64> = solved.iter().map(|r| r.force_residual).collect();
            Some(FamilySummary {
                family,
                count: rs.len(),
                verified: count_of(|o| *o == Outcome::Verified),
                on_seabed: rs
                    .iter()
                    .filter(|r| r.on_seabed && r.outcome == Outcome::Verified)
                    .count(),
                rejected: count_of(|o| matches!(o, Outcome::Rejected(_))),
                failed: count_of(|o| matches!(o, Outcome::Failed(_))),
                max_span_residual: spans.iter().copied().fold(0.0, f64::max),
                median_span_residual: median(spans),
                max_force_residual: forces.iter().copied().fold(0.0, f64::max),
                median_force_residual: median(forces),
                median_solve_time: median(rs.iter().map(|r| r.solve_time).collect()),
            })
        })
        .collect()
}
