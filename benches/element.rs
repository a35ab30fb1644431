//! Median time per element solve, cold and warm, for each regime group of
//! `tests/data/single_line.json`.
//!
//! Cold: `solve(l, h, &props, None, &ElementOptions::default())`. Warm: the same with
//! `guess = Some((H, V))` from the solution at a fairlead 1 mm away, in direction
//! `WARM_ANGLE` (for l = 0 cases only the vertical part of the move, so l stays 0).
//!
//! Method: for each group, batches of repeated solves over all the group's cases, each batch
//! about `BATCH_TARGET` long; the median and the minimum over `BATCHES` batches of the time per
//! solve. Run with `cargo bench --bench element`; command-line arguments are ignored.
#![allow(non_snake_case)]

#[path = "common/mod.rs"]
mod common;
use common::machine;
use msqs::catenary::LineProperties;
use msqs::element::{solve, ElementOptions};
use serde_json::Value;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Fairlead offset of the warm start [m].
const WARM_OFFSET: f64 = 0.001;
/// Direction of the warm-start offset [rad].
const WARM_ANGLE: f64 = 0.7;
/// Wall time of one batch.
const BATCH_TARGET: Duration = Duration::from_millis(2);
/// Batches per measurement (>= 31).
const BATCHES: usize = 41;

/// One reference case, ready to time.
struct Case {
    group: String,
    l: f64,
    h: f64,
    p: LineProperties,
    /// (H, V) of the solution 1 mm away.
    guess: (f64, f64),
    iterations_cold: usize,
    iterations_warm: usize,
}

/// Median and minimum time per solve [ns].
struct Timing {
    median: f64,
    min: f64,
}

fn load() -> (Vec<Case>, Vec<String>) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/single_line.json");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let data: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let options = ElementOptions::default();
    let mut cases = Vec::new();
    let mut skipped = Vec::new();
    for case in data["cases"].as_array().expect("`cases` array") {
        let id = case["id"].as_str().unwrap_or("?");
        let f = |k: &str| {
            case[k]
                .as_f64()
                .unwrap_or_else(|| panic!("{id}: `{k}` is not a number"))
        };
        let (l, h) = (f("l"), f("h"));
        let p = LineProperties {
            L: f("L"),
            EA: f("EA"),
            W: f("W"),
            CB: f("CB"),
            anchor_on_seabed: case["anchor_on_seabed"]
                .as_bool()
                .unwrap_or_else(|| panic!("{id}: `anchor_on_seabed` is not a bool")),
        };
        let cold = match solve(l, h, &p, None, &options) {
            Ok(s) => s,
            Err(e) => {
                skipped.push(format!("{id}: cold solve at (l, h) failed: {e}"));
                continue;
            }
        };
        let l_near = if l == 0.0 {
            l
        } else {
            l + WARM_OFFSET * WARM_ANGLE.cos()
        };
        let h_near = h + WARM_OFFSET * WARM_ANGLE.sin();
        let near = match solve(l_near, h_near, &p, None, &options) {
            Ok(s) => s,
            Err(e) => {
                skipped.push(format!(
                    "{id}: solve at the warm-start point ({l_near}, {h_near}) failed: {e}"
                ));
                continue;
            }
        };
        let guess = (near.H, near.V);
        let warm = match solve(l, h, &p, Some(guess), &options) {
            Ok(s) => s,
            Err(e) => {
                skipped.push(format!("{id}: warm solve at (l, h) failed: {e}"));
                continue;
            }
        };
        cases.push(Case {
            group: case["group"].as_str().unwrap_or("?").to_string(),
            l,
            h,
            p,
            guess,
            iterations_cold: cold.iterations,
            iterations_warm: warm.iterations,
        });
    }
    (cases, skipped)
}

/// One pass of solves over `cases`, cold or warm.
#[inline(never)]
fn pass(cases: &[&Case], warm: bool, options: &ElementOptions) {
    for c in cases {
        let guess = if warm { Some(c.guess) } else { None };
        let r = solve(
            black_box(c.l),
            black_box(c.h),
            black_box(&c.p),
            black_box(guess),
            black_box(options),
        );
        black_box(r.ok());
    }
}

/// Passes over `cases` per batch so that a batch takes about `BATCH_TARGET` (also warms up).
fn calibrate(cases: &[&Case], warm: bool, options: &ElementOptions) -> u64 {
    let mut passes: u64 = 1;
    loop {
        let t = Instant::now();
        for _ in 0..passes {
            pass(cases, warm, options);
        }
        let elapsed = t.elapsed();
        if elapsed >= BATCH_TARGET / 4 {
            let scale = BATCH_TARGET.as_secs_f64() / elapsed.as_secs_f64();
            return ((passes as f64 * scale).ceil() as u64).max(1);
        }
        passes *= 2;
    }
}

/// One batch: time per solve [ns].
fn batch(cases: &[&Case], warm: bool, passes: u64, options: &ElementOptions) -> f64 {
    let t = Instant::now();
    for _ in 0..passes {
        pass(cases, warm, options);
    }
    t.elapsed().as_nanos() as f64 / (passes * cases.len() as u64) as f64
}

fn summarise(mut per_solve: Vec<f64>) -> Timing {
    per_solve.sort_by(f64::total_cmp);
    Timing {
        median: per_solve[per_solve.len() / 2],
        min: per_solve[0],
    }
}

/// Cold and warm timings of every set of cases. The batches are interleaved round-robin over
/// the sets (and cold/warm), so that a transient load on the machine spreads over all rows
/// instead of skewing one.
fn time_all(sets: &[Vec<&Case>]) -> Vec<(Timing, Timing)> {
    let options = ElementOptions::default();
    let passes: Vec<(u64, u64)> = sets
        .iter()
        .map(|s| (calibrate(s, false, &options), calibrate(s, true, &options)))
        .collect();
    let mut samples: Vec<(Vec<f64>, Vec<f64>)> = vec![(Vec::new(), Vec::new()); sets.len()];
    for _ in 0..BATCHES {
        for ((set, &(pc, pw)), (cold, warm)) in sets.iter().zip(&passes).zip(&mut samples) {
            cold.push(batch(set, false, pc, &options));
            warm.push(batch(set, true, pw, &options));
        }
    }
    samples
        .into_iter()
        .map(|(c, w)| (summarise(c), summarise(w)))
        .collect()
}

fn row(name: &str, cases: &[&Case], cold: &Timing, warm: &Timing) -> String {
    let n = cases.len() as f64;
    let it_cold = cases.iter().map(|c| c.iterations_cold).sum::<usize>() as f64 / n;
    let it_warm = cases.iter().map(|c| c.iterations_warm).sum::<usize>() as f64 / n;
    format!(
        "| {name} | {} | {it_cold:.2} | {it_warm:.2} | {:.0} | {:.0} | {:.0} | {:.0} |",
        cases.len(),
        cold.median,
        cold.min,
        warm.median,
        warm.min
    )
}

fn main() {
    // `cargo bench` passes `--bench` (and possibly more); all arguments are ignored.
    let (cases, skipped) = load();
    let (model, nproc) = machine();
    println!("command: `cargo bench --bench element`");
    println!("machine: {model}, nproc {nproc}");
    println!(
        "method: median (and min) over {BATCHES} batches of ~{} ms each; ns per element solve; \
         warm = guess from the solution {} mm away at {WARM_ANGLE} rad",
        BATCH_TARGET.as_millis(),
        WARM_OFFSET * 1e3
    );
    for s in &skipped {
        println!("skipped {s}");
    }
    println!();
    println!(
        "| group | cases | mean iters cold | mean iters warm | cold median [ns] | cold min [ns] \
         | warm median [ns] | warm min [ns] |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    // Groups in order of first appearance in the file.
    let mut groups: Vec<&str> = Vec::new();
    for c in &cases {
        if !groups.contains(&c.group.as_str()) {
            groups.push(&c.group);
        }
    }
    let mut sets: Vec<Vec<&Case>> = groups
        .iter()
        .map(|g| cases.iter().filter(|c| c.group == *g).collect())
        .collect();
    sets.push(cases.iter().collect());
    let timings = time_all(&sets);
    for (i, (set, (cold, warm))) in sets.iter().zip(&timings).enumerate() {
        let name = groups.get(i).copied().unwrap_or("**all cases**");
        println!("{}", row(name, set, cold, warm));
    }
}
