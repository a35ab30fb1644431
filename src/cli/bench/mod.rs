//! `msqs bench`: run time against error for every benchmark scene and tolerance, and what the
//! FMU skips, measured; a markdown report (and an SVG plot) that says how it was made.

mod farm;
mod plot;
mod scenes;
mod skipped;
mod timing;
mod tradeoff;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Args;

use skipped::{StepKind, StepResult};
use timing::Budget;
use tradeoff::{SceneResult, Tolerance};

#[derive(Args)]
pub struct BenchArgs {
    /// Write DIR/benchmarks.md and DIR/benchmarks.svg (without it: the markdown to stdout).
    #[arg(long, value_name = "DIR")]
    write: Option<PathBuf>,
    /// A short run: Figs. 4 and 8, OC3 and chain N = 10 at three tolerances, short batches
    /// (for checking that the benchmark works, not for its numbers).
    #[arg(long)]
    quick: bool,
    /// Only write the generated decks (the 12-line spread, the chains) into DIR, for
    /// `msqs solve`, and stop.
    #[arg(long, value_name = "DIR")]
    decks: Option<PathBuf>,
    /// Only the farms (the 2 x 2 ... 20 x 20 table and MoorPy on 3 x 3), markdown to stdout.
    #[arg(long, conflicts_with = "write")]
    farms: bool,
}

/// The warm-step time each scene should meet at the default tolerances [us]; the headline
/// table says met or missed.
const TARGETS: [(&str, f64); 3] = [
    ("OC3 Hywind", 0.3),
    ("Fig. 8", 20.0),
    ("chain N = 1000", 1000.0),
];
/// The error target at the default tolerances (relative).
const ERROR_TARGET: f64 = 1e-9;

fn command_line(args: &BenchArgs) -> String {
    let mut c = String::from("cargo run --release -- bench");
    if args.quick {
        c.push_str(" --quick");
    }
    if let Some(dir) = &args.write {
        c.push_str(&format!(" --write {}", dir.display()));
    }
    if args.farms {
        c.push_str(" --farms");
    }
    c
}

/// The times the 10 x 10 farm with shared lines should meet [us]: warm step without and with
/// buoys, coupled stiffness; the farms section says met or missed.
const FARM_TARGETS: (f64, f64, f64) = (100.0, 500.0, 2000.0);

/// The farms section: the table, the targets, MoorPy on 3 x 3.
fn farms_section(
    results: &[farm::FarmResult],
    moorpy: &Option<MoorPyComparison>,
    out: &mut String,
) {
    farms_table(results, out);
    farm_targets(results, out);
    if let Some((ours, theirs)) = moorpy {
        moorpy_table(ours, theirs, out);
    }
}

/// The farms' table: its method, then a row per farm.
fn farms_table(results: &[farm::FarmResult], out: &mut String) {
    out.push_str(&format!(
        "\n## Farms\n\nR x C platforms from `msqs farm --rows R --cols C --shared [--buoys]` \
         (OC3-like spars with four lines, shared lines between neighbours sized to balance at \
         rest, anchor lines outside; `--buoys`: a buoy at the middle of every shared line, its \
         three coordinates solved). *Warm step*: every body moved {} m in x and back \
         (`place_bodies` + `solve`); *cold*: from the deck's guesses; *stiffness*: the coupled \
         6M x 6M body stiffness at rest (`Equilibrium::coupled_stiffness`, the outer Jacobian's \
         factorisation included; its structure, found once per system, not), stored as the \
         6x6 blocks of coupled bodies; *FMU step*: the farm's FMU (`fmu-build --inputs pose`) \
         in process, every body's `platform[ID].x` set {} m out or back, fmi2DoStep, every \
         `platform[ID].Fx .. .Mz` read. Medians (min) of the same batches as above; per body: \
         the median divided by the number of bodies.\n\n| farm | bodies | nodes | elements | outer unknowns (bandwidths) | \
         warm step [us] | per body | cold solve [us] | per body | stiffness [us] | per body | \
         K blocks stored (of M^2) | FMU step [us] | per body | iterations warm, cold |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        farm::FARM_MOVE,
        farm::FARM_MOVE
    ));
    for r in results {
        let m = r.bodies as f64;
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} ({}/{}) | {} ({}) | {} | {} ({}) | {} | {} ({}) | {} | {} ({}) | {} ({}) | {} | {}, {} |\n",
            r.name,
            r.bodies,
            r.nodes,
            r.elements,
            r.unknowns,
            r.bandwidths.0,
            r.bandwidths.1,
            us(r.warm.median),
            us(r.warm.min),
            us(r.warm.median / m),
            us(r.cold.median),
            us(r.cold.min),
            us(r.cold.median / m),
            us(r.stiffness.median),
            us(r.stiffness.min),
            us(r.stiffness.median / m),
            r.blocks,
            r.bodies * r.bodies,
            us(r.fmu_step.median),
            us(r.fmu_step.min),
            us(r.fmu_step.median / m),
            r.warm_iterations,
            r.cold_iterations
        ));
    }
}

/// The 10 x 10 farms against their targets, if they were measured.
fn farm_targets(results: &[farm::FarmResult], out: &mut String) {
    let ten = |buoys: bool| {
        results
            .iter()
            .find(|r| r.rows == 10 && r.cols == 10 && r.buoys == buoys)
    };
    let verdict = |t: f64, target: f64| {
        if t <= target {
            format!("{} us: met", us(t))
        } else {
            format!("{} us: **missed**", us(t))
        }
    };
    if let (Some(plain), Some(buoys)) = (ten(false), ten(true)) {
        let (warm, warm_buoys, stiffness) = FARM_TARGETS;
        out.push_str(&format!(
            "\nTargets for the 10 x 10 farm with shared lines: warm step <= {} us without \
             buoys ({}), <= {} us with buoys ({}); coupled stiffness <= {} us ({} without \
             buoys, {} with).\n",
            us(warm),
            verdict(plain.warm.median, warm),
            us(warm_buoys),
            verdict(buoys.warm.median, warm_buoys),
            us(stiffness),
            verdict(plain.stiffness.median, stiffness),
            verdict(buoys.stiffness.median, stiffness)
        ));
    }
}

/// msqs against MoorPy on the 3 x 3 farm, or why MoorPy was not measured.
fn moorpy_table(
    ours: &farm::FarmResult,
    theirs: &Result<farm::MoorPyResult, String>,
    out: &mut String,
) {
    match theirs {
        Ok(p) => out.push_str(&format!(
            "\n**MoorPy {} on the 3 x 3 farm with shared lines** (same run, \
             `benches/moorpy_farm.py`: the deck built in MoorPy by \
             tests/python/moorpy_bodies.py, line tolerance 1e-9 m; its body loads at rest \
             differ from msqs's by {} of the largest force and {} of the largest moment):\n\n\
             | 3 x 3, shared lines | msqs [us] | MoorPy [us] | MoorPy / msqs |\n\
             |---|---:|---:|---:|\n\
             | warm step (every body {} m, out and back) | {} | {} | {:.0} |\n\
             | coupled stiffness (MoorPy: getCoupledStiffnessA) | {} | {} | {:.0} |\n",
            p.version,
            sci(p.load_difference.0),
            sci(p.load_difference.1),
            farm::FARM_MOVE,
            us(ours.warm.median),
            us(p.warm_us),
            p.warm_us / ours.warm.median,
            us(ours.stiffness.median),
            us(p.stiffness_us),
            p.stiffness_us / ours.stiffness.median
        )),
        Err(why) => out.push_str(&format!(
            "\nMoorPy on the 3 x 3 farm: not measured ({why}; set MSQS_PYTHON to a python \
             with moorpy 1.3.0, or run `./run-tests` once to make .venv).\n"
        )),
    }
}

/// msqs and MoorPy on the 3 x 3 farm (MoorPy's side an error if it could not run).
type MoorPyComparison = (farm::FarmResult, Result<farm::MoorPyResult, String>);

/// Every farm measured, and MoorPy on 3 x 3.
fn measure_farms(
    quick: bool,
    budget: Budget,
) -> Result<(Vec<farm::FarmResult>, Option<MoorPyComparison>), String> {
    let mut results = Vec::new();
    for scene in farm::scenes(quick)? {
        eprintln!("msqs bench: farm {} ...", scene.name);
        results.push(farm::measure(&scene, budget)?);
    }
    eprintln!("msqs bench: farm 3 x 3 against MoorPy ...");
    let three = farm::scene(3, 3, false)?;
    let ours = farm::measure(&three, budget)?;
    let deck = farm::farm_deck(3, 3, false)?;
    let theirs = farm::moorpy(&deck, &three.system, if quick { 5 } else { 21 });
    Ok((results, Some((ours, theirs))))
}

/// The CPU model and the cores this process may use.
fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!(
        "{model}, {cores} cores available, {} {}",
        std::env::consts::OS,
        std::env::consts::ARCH
    )
}

/// The date (UTC) from the system clock, as YYYY-MM-DD.
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (year, month, day) = msqs::utc::civil_date(secs.div_euclid(86_400));
    format!("{year:04}-{month:02}-{day:02}")
}

/// The commit being measured, if this is a git checkout.
fn commit() -> String {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match run(&["rev-parse", "--short", "HEAD"]) {
        Some(hash) => {
            let dirty = run(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{hash} + uncommitted changes")
            } else {
                hash
            }
        }
        None => "unknown (not a git checkout)".into(),
    }
}

fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.1e}")
    }
}

fn us(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}")
    } else if x >= 10.0 {
        format!("{x:.1}")
    } else if x >= 1.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    }
}

fn headline(results: &[SceneResult], out: &mut String) {
    out.push_str(
        "| scene | nodes | elements | outer unknowns | warm step [us] | cold solve [us] | \
         warm error | cold error | error against the exact catenary | outer iterations \
         warm (out / back), cold | target |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for r in results {
        let Some(p) = r.points.iter().find(|p| p.tolerance.is_default()) else {
            continue;
        };
        let error = p.warm_error.max(p.cold_error);
        let target = match TARGETS.iter().find(|(name, _)| *name == r.name) {
            Some((_, t)) => format!(
                "warm <= {} us: {}; error <= 1e-9: {}",
                us(*t),
                if p.warm.median <= *t {
                    "met"
                } else {
                    "**missed**"
                },
                if error <= ERROR_TARGET {
                    "met"
                } else {
                    "**missed**"
                }
            ),
            None => format!(
                "error <= 1e-9: {}",
                if error <= ERROR_TARGET {
                    "met"
                } else {
                    "**missed**"
                }
            ),
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {}, {} | {target} |\n",
            r.name,
            r.nodes,
            r.elements,
            r.unknowns,
            us(p.warm.median),
            us(p.cold.median),
            sci(p.warm_error),
            sci(p.cold_error),
            p.analytic_error.map_or("-".into(), sci),
            p.warm_iterations.0,
            p.warm_iterations.1,
            p.cold_iterations
        ));
    }
}

fn scaling(results: &[SceneResult], out: &mut String) {
    let chains: Vec<(&SceneResult, &tradeoff::Point)> = results
        .iter()
        .filter(|r| r.name.starts_with("chain"))
        .filter_map(|r| {
            r.points
                .iter()
                .find(|p| p.tolerance.is_default())
                .map(|p| (r, p))
        })
        .collect();
    if chains.len() < 2 {
        return;
    }
    out.push_str(
        "\n**Scaling with N** (chains, default tolerances): time per segment, which is \
         constant if the cost grows linearly.\n\n| N | warm [us] | warm per segment [us] | \
         cold [us] | cold per segment [us] |\n|---:|---:|---:|---:|---:|\n",
    );
    for (r, p) in chains {
        let n = r.elements as f64;
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            r.elements,
            us(p.warm.median),
            us(p.warm.median / n),
            us(p.cold.median),
            us(p.cold.median / n)
        ));
    }
}

fn sweep_table(r: &SceneResult, out: &mut String) {
    out.push_str(&format!(
        "\n### {} ({} nodes, {} elements, {} outer unknowns)\n\n",
        r.name, r.nodes, r.elements, r.unknowns
    ));
    if let Some(e) = r.reference_analytic_error {
        out.push_str(&format!(
            "The reference itself is {} from the exact single catenary.\n\n",
            sci(e)
        ));
    }
    let analytic = r.points.iter().any(|p| p.analytic_error.is_some());
    out.push_str(
        "| tolerance (outer / element) | warm median [us] | warm min [us] | cold median [us] | \
         cold min [us] | warm error | cold error |",
    );
    if analytic {
        out.push_str(" error against the exact catenary |");
    }
    out.push_str(
        " outer iterations warm (out / back), cold |\n|---|---:|---:|---:|---:|---:|---:|",
    );
    if analytic {
        out.push_str("---:|");
    }
    out.push_str("---:|\n");
    for p in &r.points {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |",
            p.tolerance.label(),
            us(p.warm.median),
            us(p.warm.min),
            us(p.cold.median),
            us(p.cold.min),
            sci(p.warm_error),
            sci(p.cold_error)
        ));
        if analytic {
            out.push_str(&format!(" {} |", p.analytic_error.map_or("-".into(), sci)));
        }
        out.push_str(&format!(
            " {} / {}, {} |\n",
            p.warm_iterations.0, p.warm_iterations.1, p.cold_iterations
        ));
    }
}

fn skipped_table(results: &[StepResult], out: &mut String) {
    out.push_str(
        "| scene | outer unknowns | step | median [us] | min [us] | ratio to the normal step |\n\
         |---|---:|---|---:|---:|---:|\n",
    );
    for r in results {
        let normal = r
            .timings
            .iter()
            .find(|(k, _)| *k == StepKind::Loads)
            .map_or(f64::NAN, |(_, t)| t.median);
        for (kind, t) in &r.timings {
            let what = if *kind == StepKind::LoadsAndStiffness {
                format!(
                    "moved, loads and all {} K entries read",
                    r.stiffness_entries
                )
            } else {
                kind.describe().to_string()
            };
            out.push_str(&format!(
                "| {} | {} | {what} | {} | {} | {:.2} |\n",
                r.name,
                r.unknowns,
                us(t.median),
                us(t.min),
                t.median / normal
            ));
        }
    }
}

fn report(
    args: &BenchArgs,
    tolerances: &[Tolerance],
    budget: Budget,
    results: &[SceneResult],
    steps: &[StepResult],
    wall: Duration,
) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "# Benchmarks\n\nGenerated by `{}` (from the repository root; {:.0} s). Do not edit by \
         hand: run the command again.\n\n- date: {}\n- machine: {}\n- commit: {}\n- build: \
         release profile (`opt-level = 3`), the library as the FMU uses it\n\n",
        command_line(args),
        wall.as_secs_f64(),
        today(),
        machine(),
        commit()
    ));
    out.push_str(&format!(
        "**Method.** Every time is the median (and minimum) over {} batches of about {} ms of \
         repeated calls, after a warm-up batch; the machine is shared, so medians move by \
         10-30 % between runs, and only numbers from one run are compared. A *warm step* moves \
         the vessel nodes (scenes without any: the fairlead Fix node) by {} m in x and \
         re-solves, alternating out and back (`Equilibrium::set_position` + `solve`: the \
         first-order predictor, then Newton). A *cold solve* starts from the deck's guesses \
         (the one-off `Equilibrium::new`, ordering and allocation, is not timed). The solver \
         tolerance sets both the outer tolerance (node force residual relative to the force \
         scale) and the element tolerance (Newton correction relative to the forces); \
         *default* is msqs's defaults. The *error* is the largest difference of any element \
         end force (relative to the largest tension) or node position or unstretched length \
         (relative to the water depth or the longest element, whichever is larger) against a reference solved at {:.0e} (its own rounding \
         floor), at the same vessel position; for the chains also against the exact answer, \
         the single elastic catenary of the whole line (a chain of exact catenary segments \
         joined at weightless nodes is that catenary).\n\n",
        budget.batches,
        budget.batch.as_millis(),
        tradeoff::WARM_MOVE,
        tradeoff::REFERENCE_TOLERANCE
    ));
    out.push_str("## Run time against error\n\n### At the default tolerances\n\n");
    headline(results, &mut out);
    scaling(results, &mut out);
    out.push_str(
        "\n![time against error, one curve per scene](benchmarks.svg)\n\n\
         ### Every tolerance\n",
    );
    let labels: Vec<String> = tolerances.iter().map(|t| t.label()).collect();
    out.push_str(&format!("\nTolerances: {}.\n", labels.join(", ")));
    for r in results {
        sweep_table(r, &mut out);
    }
    out.push_str(&format!(
        "\n## What is skipped, measured\n\nOne co-simulation step of the FMU instance (the safe \
         state machine behind the C exports, in process): fmi2SetReal of every Vessel node \
         position ({} m out and back in x), fmi2DoStep, fmi2GetReal of the vessel loads. The \
         FMU solves only when an input changed and computes the stiffness only when a K \
         output (or a directional derivative) is read; the predictor can be switched off \
         only for this measurement.\n\n",
        tradeoff::WARM_MOVE
    ));
    skipped_table(steps, &mut out);
    out
}

pub fn run(args: &BenchArgs) -> Result<ExitCode, String> {
    if let Some(dir) = &args.decks {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut written = vec![(
            "spread12.map".to_string(),
            msqs::tools::scenes::spread12_deck(),
        )];
        for n in [10, 100, 1000] {
            written.push((format!("chain{n}.map"), msqs::tools::scenes::chain_deck(n)));
        }
        for (name, text) in written {
            let path = dir.join(&name);
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
            eprintln!("msqs: wrote {}", path.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let t0 = Instant::now();
    let budget = if args.quick {
        Budget {
            batch: Duration::from_millis(1),
            batches: 5,
        }
    } else {
        Budget {
            batch: Duration::from_millis(4),
            batches: 21,
        }
    };
    if args.farms {
        let (farms, moorpy) = measure_farms(args.quick, budget)?;
        let mut markdown = format!(
            "Generated by `{}` ({:.0} s; {}; {}; commit {}).\n",
            command_line(args),
            t0.elapsed().as_secs_f64(),
            today(),
            machine(),
            commit()
        );
        farms_section(&farms, &moorpy, &mut markdown);
        out!("{markdown}");
        return Ok(ExitCode::SUCCESS);
    }
    let tolerances = tradeoff::tolerances(args.quick);
    let mut results = Vec::new();
    for scene in scenes::scenes(args.quick)? {
        eprintln!("msqs bench: {} ...", scene.name);
        results.push(tradeoff::sweep(&scene, &tolerances, budget)?);
    }
    let mut steps = Vec::new();
    for scene in skipped::step_scenes() {
        eprintln!("msqs bench: FMU steps of {} ...", scene.name);
        steps.push(skipped::measure(&scene, budget)?);
    }
    let (farms, moorpy) = measure_farms(args.quick, budget)?;
    let mut markdown = report(args, &tolerances, budget, &results, &steps, t0.elapsed());
    farms_section(&farms, &moorpy, &mut markdown);
    match &args.write {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            let md = dir.join("benchmarks.md");
            let svg = dir.join("benchmarks.svg");
            // The sweep throughput (examples/sweep/bench_sweep.py) keeps its section here.
            let kept = std::fs::read_to_string(&md)
                .ok()
                .and_then(|old| kept_section(&old).map(str::to_string));
            let markdown = match kept {
                Some(section) => format!("{markdown}\n{section}"),
                None => markdown,
            };
            std::fs::write(&md, &markdown).map_err(|e| format!("{}: {e}", md.display()))?;
            std::fs::write(&svg, plot::svg(&results))
                .map_err(|e| format!("{}: {e}", svg.display()))?;
            eprintln!(
                "msqs bench: wrote {} and {} in {:.0} s",
                md.display(),
                svg.display(),
                t0.elapsed().as_secs_f64()
            );
        }
        None => out!("{markdown}"),
    }
    Ok(ExitCode::SUCCESS)
}

/// The first line of the section of docs/benchmarks.md that another command writes (the
/// sweep throughput, by examples/sweep/bench_sweep.py): `msqs bench --write` keeps it, from
/// this line to the end of the file.
pub const KEPT_SECTION: &str = "<!-- section written by examples/sweep/bench_sweep.py -->";

/// The kept section of an existing benchmarks.md, if it has one.
fn kept_section(old: &str) -> Option<&str> {
    old.find(KEPT_SECTION).map(|start| &old[start..])
}

#[cfg(test)]
mod kept_section_tests {
    use super::*;

    #[test]
    fn the_sweep_section_is_kept_to_the_end() {
        let old = format!("# Benchmarks\nold numbers\n{KEPT_SECTION}\n## Sweeps\n| a |\n");
        assert_eq!(
            kept_section(&old),
            Some(&*format!("{KEPT_SECTION}\n## Sweeps\n| a |\n"))
        );
        assert_eq!(kept_section("# Benchmarks\nno sweeps\n"), None);
    }
}
