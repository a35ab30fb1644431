//! Median time per system solve, cold and warm, for the paper's Figs. 4, 5 and 8, OpenFAST's
//! OC3 and OC4 decks, and a chain of N = 10, 100, 1000 segments.
//!
//! Cold: `Equilibrium::new(system)` and `solve()` from the deck's positions and guesses; the
//! timing includes `Equilibrium::new` (ordering, band sizing, allocation) but not the clone of
//! the `System` it consumes (made beforehand). Warm: on one `Equilibrium`, `set_position` of
//! the moved nodes then `solve()`, the move alternating +0.1 m and -0.1 m in x so that every
//! timed solve is a warm re-solve after a 0.1 m move (timing includes the `set_position`
//! calls). The moved nodes are the Vessel nodes, or for decks without any (Fig. 5, the chains)
//! the fairlead Fix node.
//!
//! Method: batches of repeated solves, each batch about `BATCH_TARGET` long (at least one
//! solve); the median and the minimum over the batches of the time per solve. Run with
//! `cargo bench --bench system`; command-line arguments are ignored.
#![allow(non_snake_case)]

#[path = "common/mod.rs"]
mod common;
use common::machine;
use msqs::deck;
use msqs::equilibrium::{Equilibrium, Solution};
use msqs::model::{EnvironmentSettings, System};
use msqs::tools::scenes::chain_deck;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Move of the warm start [m].
const WARM_MOVE: f64 = 0.1;
/// Wall time of one batch.
const BATCH_TARGET: Duration = Duration::from_millis(4);
/// Batches per measurement (>= 15).
const BATCHES: usize = 21;
/// Batches per measurement when one solve takes longer than `BATCH_TARGET` (>= 15).
const SLOW_BATCHES: usize = 15;

/// Outer tolerance used, and said so, when a system does not converge at the default one.
const FALLBACK_TOLERANCE: f64 = 1e-8;

/// One system to time.
struct Case {
    name: String,
    system: System,
    /// Nodes moved for the warm solves.
    movers: Vec<usize>,
}

/// Median and minimum time per solve [us], and the batches taken.
struct Timing {
    median: f64,
    min: f64,
    batches: usize,
}

fn deck_text(name: &str) -> String {
    let path = format!("{}/tests/data/decks/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn system_from(what: &str, text: &str, env: EnvironmentSettings) -> System {
    let parsed = deck::parse(text).unwrap_or_else(|e| panic!("{what}: {e:?}"));
    let mut warnings = Vec::new();
    System::from_deck(&parsed.deck, &env, &mut warnings).unwrap_or_else(|e| panic!("{what}: {e}"))
}

fn openfast_env(depth: f64) -> EnvironmentSettings {
    EnvironmentSettings {
        depth: Some(depth),
        rho: Some(1025.0),
        g: Some(9.80665),
    }
}

fn cases() -> Vec<Case> {
    let paper = EnvironmentSettings::default();
    let mut decks: Vec<(String, System)> = vec![
        (
            "Fig. 4".into(),
            system_from("fig4", &deck_text("fig4.map"), paper),
        ),
        (
            "Fig. 5".into(),
            system_from("fig5", &deck_text("fig5.map"), paper),
        ),
        (
            "Fig. 8".into(),
            system_from("fig8", &deck_text("fig8.map"), paper),
        ),
        (
            "OC3 Hywind".into(),
            system_from("OC3", &deck_text("OC3Hywind_MAP.dat"), openfast_env(320.0)),
        ),
        (
            "OC4 semi".into(),
            system_from("OC4", &deck_text("OC4Semi_MAP.dat"), openfast_env(200.0)),
        ),
    ];
    for n in [10, 100, 1000] {
        decks.push((
            format!("chain N = {n}"),
            system_from(&format!("chain {n}"), &chain_deck(n), paper),
        ));
    }
    decks
        .into_iter()
        .map(|(name, system)| {
            let mut movers = system.vessel_nodes();
            if movers.is_empty() {
                // The fairlead Fix node: the node the last element ends at.
                let last = system.elements.last().expect("an element");
                movers.push(last.fairlead);
            }
            Case {
                name,
                system,
                movers,
            }
        })
        .collect()
}

fn cold_solve(system: System) -> Solution {
    let mut eq = Equilibrium::new(system);
    eq.solve().unwrap_or_else(|e| panic!("cold solve: {e}"))
}

/// The warm state: solved cold, with the movers' base positions and the sign of the next move.
struct Warm {
    eq: Equilibrium,
    base: Vec<[f64; 3]>,
    up: bool,
}

impl Warm {
    fn new(case: &Case) -> Warm {
        let mut eq = Equilibrium::new(case.system.clone());
        eq.solve()
            .unwrap_or_else(|e| panic!("{}: cold solve: {e}", case.name));
        let base = case.movers.iter().map(|&i| eq.positions()[i]).collect();
        Warm { eq, base, up: true }
    }

    /// Moves by 0.1 m (+x, then back) and solves.
    fn step(&mut self, movers: &[usize]) -> Solution {
        let dx = if self.up { WARM_MOVE } else { 0.0 };
        self.up = !self.up;
        for (&i, b) in movers.iter().zip(&self.base) {
            self.eq
                .set_position(i, [b[0] + dx, b[1], b[2]])
                .expect("finite position");
        }
        self.eq
            .solve()
            .unwrap_or_else(|e| panic!("warm solve: {e}"))
    }
}

/// A cold solve and four warm re-solves (out, back, out, back), reporting the first failure.
fn probe(case: &Case) -> Result<(), String> {
    let mut eq = Equilibrium::new(case.system.clone());
    eq.solve().map_err(|e| format!("cold solve: {e}"))?;
    let base: Vec<[f64; 3]> = case.movers.iter().map(|&i| eq.positions()[i]).collect();
    for (k, dx) in [WARM_MOVE, 0.0, WARM_MOVE, 0.0].into_iter().enumerate() {
        for (&i, b) in case.movers.iter().zip(&base) {
            eq.set_position(i, [b[0] + dx, b[1], b[2]])
                .map_err(|e| e.to_string())?;
        }
        eq.solve()
            .map_err(|e| format!("warm re-solve {} (x + {dx} m): {e}", k + 1))?;
    }
    Ok(())
}

fn summarise(mut per_solve: Vec<f64>) -> Timing {
    per_solve.sort_by(f64::total_cmp);
    Timing {
        median: per_solve[per_solve.len() / 2],
        min: per_solve[0],
        batches: per_solve.len(),
    }
}

/// Solves per batch so that a batch takes about `BATCH_TARGET`, from one timed solve.
fn per_batch(one: Duration) -> usize {
    let n = BATCH_TARGET.as_secs_f64() / one.as_secs_f64().max(1e-9);
    (n.ceil() as usize).max(1)
}

fn time_cold(case: &Case) -> Timing {
    // Warm-up and calibration.
    let t = Instant::now();
    black_box(cold_solve(case.system.clone()));
    let solves = per_batch(t.elapsed());
    let batches = if solves == 1 { SLOW_BATCHES } else { BATCHES };
    let mut samples = Vec::with_capacity(batches);
    for _ in 0..batches {
        let systems: Vec<System> = (0..solves).map(|_| case.system.clone()).collect();
        let t = Instant::now();
        for s in systems {
            black_box(cold_solve(black_box(s)));
        }
        samples.push(t.elapsed().as_secs_f64() * 1e6 / solves as f64);
    }
    summarise(samples)
}

fn time_warm(case: &Case) -> (Timing, usize, usize) {
    let mut warm = Warm::new(case);
    let away = warm.step(&case.movers).iterations;
    let back = warm.step(&case.movers).iterations;
    let t = Instant::now();
    black_box(warm.step(&case.movers));
    black_box(warm.step(&case.movers));
    let solves = per_batch(t.elapsed() / 2).next_multiple_of(2);
    let mut samples = Vec::with_capacity(BATCHES);
    for _ in 0..BATCHES {
        let t = Instant::now();
        for _ in 0..solves {
            black_box(warm.step(black_box(&case.movers)));
        }
        samples.push(t.elapsed().as_secs_f64() * 1e6 / solves as f64);
    }
    (summarise(samples), away, back)
}

fn main() {
    // `cargo bench` passes `--bench` (and possibly more); all arguments are ignored.
    let start = Instant::now();
    let (model, nproc) = machine();
    println!("command: `cargo bench --bench system`");
    println!("machine: {model}, nproc {nproc}");
    println!(
        "method: median (and min) over {BATCHES} batches of ~{} ms each ({SLOW_BATCHES} \
         batches of one solve when a solve takes longer); us per system solve. cold = \
         Equilibrium::new + solve from the deck's guesses (System clone not timed); warm = \
         set_position + solve after a {WARM_MOVE} m move in x of the Vessel nodes (Fig. 5 and \
         the chains: the fairlead Fix node), alternating out and back",
        BATCH_TARGET.as_millis()
    );
    println!();
    println!(
        "| system | nodes | elements | unknowns | bandwidth (lower, upper) | outer iters cold \
         | outer iters warm (out / back) | cold median [us] | cold min [us] | warm median [us] \
         | warm min [us] |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut notes = Vec::new();
    for mut case in cases() {
        if let Err(e) = probe(&case) {
            // Never a silent change: the row is renamed and the failure printed under the table.
            notes.push(format!(
                "{} at the default tolerance {:e}: {e}; timed with tolerance {FALLBACK_TOLERANCE:e}",
                case.name, case.system.settings.tolerance
            ));
            case.system.settings.tolerance = FALLBACK_TOLERANCE;
            case.name = format!("{} (tolerance {FALLBACK_TOLERANCE:e})", case.name);
            probe(&case).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        }
        let eq = Equilibrium::new(case.system.clone());
        let (lower, upper) = eq.bandwidths();
        let cold_iterations = cold_solve(case.system.clone()).iterations;
        let cold = time_cold(&case);
        let (warm, away, back) = time_warm(&case);
        let batches = if cold.batches == warm.batches {
            String::new()
        } else {
            format!(" ({} batches)", cold.batches)
        };
        println!(
            "| {} | {} | {} | {} | ({lower}, {upper}) | {cold_iterations} | {away} / {back} | \
             {:.1}{batches} | {:.1} | {:.1} | {:.1} |",
            case.name,
            case.system.nodes.len(),
            case.system.elements.len(),
            case.system.unknowns.len(),
            cold.median,
            cold.min,
            warm.median,
            warm.min
        );
    }
    for n in &notes {
        println!();
        println!("did not converge: {n}");
    }
    println!();
    println!("total bench time {:.1} s", start.elapsed().as_secs_f64());
}
