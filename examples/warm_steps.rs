//! Repeated warm steps of one deck, for profiling (`perf record -g`, valgrind --tool=callgrind):
//! the Vessel nodes move by MOVE metres in x and back, STEPS times, and the mean time per step
//! and the mean outer iterations are printed.
//!
//!     cargo build --release --example warm_steps
//!     ./target/release/examples/warm_steps DECK DEPTH MOVE STEPS
//!     # e.g. tests/data/decks/OC3Hywind_MAP.dat 320 0.1 2000000
//!     # a chain deck for it: msqs bench --decks DIR (its fairlead is a Fix node: use a copy
//!     # with `fix` -> `vessel` on the last node)
//!
//! Environment: the given depth, rho 1025 kg/m^3, g 9.80665 m/s^2 (OpenFAST's).
use msqs::deck;
use msqs::equilibrium::Equilibrium;
use msqs::model::{EnvironmentSettings, System};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        eprintln!("usage: warm_steps DECK DEPTH MOVE STEPS");
        std::process::exit(2);
    }
    let file = &args[1];
    let depth: f64 = args[2].parse().unwrap();
    let mv: f64 = args[3].parse().unwrap();
    let n: usize = args[4].parse().unwrap();
    let text = std::fs::read_to_string(file).unwrap();
    let parsed = deck::parse(&text).unwrap();
    let env = EnvironmentSettings {
        depth: Some(depth),
        rho: Some(1025.0),
        g: Some(9.80665),
    };
    let mut w = Vec::new();
    let sys = System::from_deck(&parsed.deck, &env, &mut w).unwrap();
    let movers = sys.vessel_nodes();
    let mut eq = Equilibrium::new(sys);
    eq.solve().unwrap();
    let base: Vec<[f64; 3]> = movers.iter().map(|&i| eq.positions()[i]).collect();
    let t = std::time::Instant::now();
    let mut its = 0;
    for k in 0..n {
        let dx = if k % 2 == 0 { mv } else { 0.0 };
        for (&i, b) in movers.iter().zip(&base) {
            eq.set_position(i, [b[0] + dx, b[1], b[2]]).unwrap();
        }
        let s = eq.solve().unwrap();
        its += s.iterations;
        std::hint::black_box(s);
    }
    println!(
        "{:.3} us/step, outer iterations per step {:.2}",
        t.elapsed().as_secs_f64() * 1e6 / n as f64,
        its as f64 / n as f64
    );
}
