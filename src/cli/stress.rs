//! `msqs stress --seed S --count N`: seeded random scenes, solved and checked independently.

use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use msqs::tools::stress::{self, FamilySummary, Outcome, SceneResult};
use serde_json::json;

#[derive(Args)]
pub struct StressArgs {
    /// Seed of the run; with a scene's index it rebuilds the scene exactly.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Number of scenes (scene i belongs to family i mod 12), and with them count / 12
    /// (rounded up) farm scenes, numbered from 1000000000.
    #[arg(long, default_value_t = 1000)]
    count: usize,
    /// Re-run only scene INDEX of the run, verbosely.
    #[arg(long, value_name = "INDEX")]
    only: Option<usize>,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

fn outcome_json(r: &SceneResult) -> serde_json::Value {
    let (status, reason) = match &r.outcome {
        Outcome::Verified => ("verified", None),
        Outcome::Rejected(m) => ("rejected", Some(m.clone())),
        Outcome::Failed(m) => ("failed", Some(m.clone())),
    };
    json!({
        "index": r.index,
        "family": r.family.name(),
        "status": status,
        "on_seabed": r.on_seabed,
        "reason": reason,
        "scene": r.description,
        "span_residual": r.span_residual,
        "force_residual": r.force_residual,
        "solve_time_s": r.solve_time,
    })
}

pub fn run(args: &StressArgs) -> Result<ExitCode, String> {
    if let Some(index) = args.only {
        return Ok(run_one(args, index));
    }
    let t0 = Instant::now();
    let results = stress::run(args.seed, args.count);
    let wall = t0.elapsed().as_secs_f64();
    let summary = stress::summarise(&results);
    let failures: Vec<&SceneResult> = results
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Failed(_)))
        .collect();
    let failed = failures.len();
    if args.json {
        print_json(args, wall, &summary, &failures);
    } else {
        print_table(args, wall, &summary, &results, &failures);
    }
    Ok(ExitCode::from(u8::from(failed > 0)))
}

/// `--only INDEX`: one scene, verbosely; exit code 1 if it failed.
fn run_one(args: &StressArgs, index: usize) -> ExitCode {
    let scene = stress::generate(args.seed, index);
    let r = stress::run_scene(&scene);
    if args.json {
        let mut v = outcome_json(&r);
        v["log"] = json!(r.log);
        super::output::json(&v);
    } else {
        outln!("scene {index} (seed {}): {}", args.seed, r.description);
        for line in &r.log {
            outln!("  {line}");
        }
        match &r.outcome {
            Outcome::Verified => outln!("verified"),
            Outcome::Rejected(m) => outln!("rejected: {m}"),
            Outcome::Failed(m) => outln!("FAILED: {m}"),
        }
    }
    let failed = matches!(r.outcome, Outcome::Failed(_));
    ExitCode::from(u8::from(failed))
}

/// The run as JSON: the families' rows and the failures.
fn print_json(args: &StressArgs, wall: f64, summary: &[FamilySummary], failures: &[&SceneResult]) {
    let rows: Vec<_> = summary
        .iter()
        .map(|s| {
            json!({
                "family": s.family.name(),
                "count": s.count,
                "verified": s.verified,
                "on_seabed": s.on_seabed,
                "rejected": s.rejected,
                "failed": s.failed,
                "median_span_residual": s.median_span_residual,
                "max_span_residual": s.max_span_residual,
                "median_force_residual": s.median_force_residual,
                "max_force_residual": s.max_force_residual,
                "median_solve_time_s": s.median_solve_time,
            })
        })
        .collect();
    let v = json!({
        "seed": args.seed,
        "count": args.count,
        "wall_time_s": wall,
        "span_tolerance": stress::SPAN_TOLERANCE,
        "force_tolerance": stress::FORCE_TOLERANCE,
        "families": rows,
        "failures": failures.iter().map(|r| outcome_json(r)).collect::<Vec<_>>(),
    });
    super::output::json(&v);
}

/// The run as a table per family, with examples of rejections and every failure.
fn print_table(
    args: &StressArgs,
    wall: f64,
    summary: &[FamilySummary],
    results: &[SceneResult],
    failures: &[&SceneResult],
) {
    let failed = failures.len();
    outln!(
        "msqs stress --seed {} --count {}: checks span residual <= {:e} of L, force \
         residual <= {:e} of the force scale",
        args.seed,
        args.count,
        stress::SPAN_TOLERANCE,
        stress::FORCE_TOLERANCE
    );
    outln!(
        "{:<14} {:>6} {:>8} {:>9} {:>8} {:>6} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "family",
        "count",
        "verified",
        "on-seabed",
        "rejected",
        "failed",
        "med span",
        "max span",
        "med force",
        "max force",
        "med solve"
    );
    let (mut n, mut v, mut sb, mut rj) = (0, 0, 0, 0);
    for s in summary {
        n += s.count;
        v += s.verified;
        sb += s.on_seabed;
        rj += s.rejected;
        outln!(
            "{:<14} {:>6} {:>8} {:>9} {:>8} {:>6} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} \
             {:>9.2} us",
            s.family.name(),
            s.count,
            s.verified,
            s.on_seabed,
            s.rejected,
            s.failed,
            s.median_span_residual,
            s.max_span_residual,
            s.median_force_residual,
            s.max_force_residual,
            s.median_solve_time * 1e6
        );
    }
    outln!(
        "{:<14} {:>6} {:>8} {:>9} {:>8} {:>6}",
        "total",
        n,
        v,
        sb,
        rj,
        failed
    );
    outln!("wall time {wall:.2} s");
    for r in results
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Rejected(_)))
        .take(5)
    {
        if let Outcome::Rejected(m) = &r.outcome {
            outln!(
                "rejected (example) --seed {} --only {}: {m}",
                args.seed,
                r.index
            );
        }
    }
    for r in failures {
        if let Outcome::Failed(m) = &r.outcome {
            outln!(
                "FAILED --seed {} --only {}: {} :: {m}",
                args.seed,
                r.index,
                r.description
            );
        }
    }
}
