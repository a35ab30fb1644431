//! The cost of the linearised stiffness next to a warm solve, for OC3 and Fig. 8.
//!
//! warm solve: re-solve after moving the vessel 1 mm (alternating +/-); K_nodes:
//! `Linearisation::node_stiffness` at that solution; coupled K_body:
//! `Linearisation::coupled_stiffness` (src/body.rs, nalgebra blocks), the 6x6 of the one body.
//! (The outer Jacobian is factored once, at the first linearisation, not timed.)
//! Each figure is the median (and min) over 31 batches of ~2 ms. Run with
//! `cargo bench --bench stiffness`.
#![allow(non_snake_case)]

#[path = "common/mod.rs"]
mod common;
use common::machine;
use msqs::deck;
use msqs::equilibrium::Equilibrium;
use msqs::model::{EnvironmentSettings, System};
use std::hint::black_box;
use std::time::{Duration, Instant};

const BATCH: Duration = Duration::from_millis(2);
const BATCHES: usize = 31;

/// Median and min time per call [ns] of `f`, over batches of about `BATCH`.
fn time(mut f: impl FnMut()) -> (f64, f64) {
    let mut reps = 1;
    loop {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        if t.elapsed() >= BATCH / 4 {
            break;
        }
        reps *= 2;
    }
    reps *= 4;
    let mut per_call: Vec<f64> = (0..BATCHES)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_nanos() as f64 / reps as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    (per_call[BATCHES / 2], per_call[0])
}

fn load(name: &str, env: EnvironmentSettings) -> System {
    let path = format!("{}/tests/data/decks/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let parsed = deck::parse(&text).expect("deck");
    System::from_deck(&parsed.deck, &env, &mut Vec::new()).expect("system")
}

fn main() {
    let (cpu, cores) = machine();
    println!("command: `cargo bench --bench stiffness`");
    println!("machine: {cpu}, {cores} cores");
    println!("method: median (min) over {BATCHES} batches of ~2 ms; ns per call");
    println!();
    println!("| scene | vessel nodes | unknowns | warm solve [ns] | K_nodes [ns] | coupled K_body [ns] |");
    println!("|---|---:|---:|---:|---:|---:|");
    let openfast = EnvironmentSettings {
        depth: Some(320.0),
        rho: Some(1025.0),
        g: Some(9.80665),
    };
    for (name, system) in [
        ("OC3", load("OC3Hywind_MAP.dat", openfast)),
        ("Fig. 8", load("fig8.map", EnvironmentSettings::default())),
    ] {
        let vessels = system.vessel_nodes();
        let base: Vec<[f64; 3]> = system.nodes.iter().map(|n| n.position).collect();
        let unknowns = system.unknowns.len();
        let mut eq = Equilibrium::new(system.clone());
        eq.solve().expect("cold solve");
        let mut sign = 1.0;
        let warm = time(|| {
            sign = -sign;
            for &v in &vessels {
                let p = base[v];
                eq.set_position(v, [p[0] + sign * 1e-3, p[1], p[2]])
                    .unwrap();
            }
            black_box(eq.solve().expect("warm solve"));
        });
        let linearisation = eq.linearise().expect("linearisation");
        let nodes = time(|| {
            black_box(linearisation.node_stiffness().expect("K_nodes"));
        });
        let coupled = time(|| {
            black_box(
                linearisation
                    .coupled_stiffness(&[[0.0; 3]])
                    .expect("coupled"),
            );
        });
        println!(
            "| {name} | {} | {unknowns} | {:.0} ({:.0}) | {:.0} ({:.0}) | {:.0} ({:.0}) |",
            vessels.len(),
            warm.0,
            warm.1,
            nodes.0,
            nodes.1,
            coupled.0,
            coupled.1
        );
    }
}
