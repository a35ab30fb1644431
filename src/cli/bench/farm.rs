//! Farms: R x C platforms with shared lines (`msqs farm`), with and without midspan buoys:
//! the warm step (every body moved), the cold solve, the coupled body stiffness, and their
//! cost per body.

use std::time::Instant;

use msqs::body::{body_loads, place_bodies};
use msqs::equilibrium::Equilibrium;
use msqs::model::System;
use msqs::vessel::Pose;

use super::timing::{time, Budget, Timing};

/// How far a warm step moves every body in x [m] (out and back).
pub const FARM_MOVE: f64 = 0.1;

/// One farm to time.
pub struct FarmScene {
    pub name: String,
    /// The deck (`msqs farm`'s text), for the FMU.
    pub deck: String,
    pub rows: usize,
    pub cols: usize,
    pub buoys: bool,
    pub system: System,
}

/// What one farm costs.
pub struct FarmResult {
    pub name: String,
    pub bodies: usize,
    pub nodes: usize,
    pub elements: usize,
    pub unknowns: usize,
    pub rows: usize,
    pub cols: usize,
    pub buoys: bool,
    pub warm: Timing,
    pub warm_iterations: usize,
    pub cold: Timing,
    pub cold_iterations: usize,
    pub stiffness: Timing,
    /// Stored 6x6 blocks of the coupled stiffness (of M^2 possible).
    pub blocks: usize,
    /// The outer Jacobian's half-bandwidths (lower, upper) after ordering.
    pub bandwidths: (usize, usize),
    /// One FMU step (pose inputs): every body's x set FARM_MOVE out or back, fmi2DoStep,
    /// every body load read.
    pub fmu_step: Timing,
}

/// Median and minimum of `samples` calls of `call`, each timed alone (for calls that need an
/// untimed set-up each, such as a fresh copy of the state).
fn time_each<S, F>(samples: usize, mut setup: S, mut call: F) -> Result<Timing, String>
where
    S: FnMut() -> Equilibrium,
    F: FnMut(&mut Equilibrium) -> Result<(), String>,
{
    let mut times = Vec::with_capacity(samples);
    for _ in 0..samples {
        let mut state = setup();
        let t = Instant::now();
        call(&mut state)?;
        times.push(t.elapsed().as_secs_f64() * 1e6);
    }
    times.sort_by(f64::total_cmp);
    Ok(Timing {
        median: times[times.len() / 2],
        min: times[0],
    })
}

/// Times one farm.
pub fn measure(scene: &FarmScene, budget: Budget) -> Result<FarmResult, String> {
    let system = &scene.system;
    let n = system.bodies.len();
    let fail = |what: &str, e: &dyn std::fmt::Display| format!("{}: {what}: {e}", scene.name);
    let fresh = Equilibrium::new(system.clone());
    // Cold: from the deck's guesses (a fresh copy of the unsolved state, not timed).
    let mut cold_iterations = 0;
    let cold = time_each(
        budget.batches,
        || fresh.clone(),
        |eq| {
            let s = eq.solve().map_err(|e| fail("cold solve", &e))?;
            cold_iterations = s.iterations;
            Ok(())
        },
    )?;
    // Warm: every body FARM_MOVE in x, out and back.
    let mut eq = fresh.clone();
    let rest = vec![Pose::default(); n];
    let moved: Vec<Pose> = (0..n)
        .map(|_| Pose {
            translation: [FARM_MOVE, 0.0, 0.0],
            rotation: [0.0; 3],
        })
        .collect();
    eq.solve().map_err(|e| fail("solve at rest", &e))?;
    let mut out = true;
    let mut warm_iterations = 0;
    let warm = time(budget, || {
        let poses = if out { &moved } else { &rest };
        out = !out;
        place_bodies(&mut eq, poses).map_err(|e| fail("pose", &e))?;
        let s = eq.solve().map_err(|e| fail("warm step", &e))?;
        warm_iterations = warm_iterations.max(s.iterations);
        Ok(())
    })?;
    // The coupled stiffness at the rest solution (the factorisation of the outer Jacobian
    // included: each sample starts from a copy of the solved state, not timed).
    place_bodies(&mut eq, &rest).map_err(|e| fail("pose", &e))?;
    let solution = eq.solve().map_err(|e| fail("solve at rest", &e))?;
    let references: Vec<[f64; 3]> = system.bodies.iter().map(|b| b.reference).collect();
    let loads = body_loads(&solution, system, &references);
    debug_assert_eq!(loads.len(), n);
    // (The coupling structure is found once per system, as the FMU keeps it.)
    eq.find_structure();
    let mut blocks = 0;
    let stiffness = time_each(
        budget.batches,
        || eq.clone(),
        |e| {
            let k = e
                .linearise()
                .and_then(|l| l.coupled_stiffness(&references))
                .map_err(|err| fail("stiffness", &err))?;
            blocks = k.coupled.iter().map(Vec::len).sum();
            Ok(())
        },
    )?;
    Ok(FarmResult {
        name: scene.name.clone(),
        bodies: n,
        nodes: system.nodes.len(),
        elements: system.elements.len(),
        unknowns: system.unknowns.len(),
        rows: scene.rows,
        cols: scene.cols,
        buoys: scene.buoys,
        warm,
        warm_iterations,
        cold,
        cold_iterations,
        stiffness,
        blocks,
        bandwidths: eq.bandwidths(),
        fmu_step: fmu_step(scene, budget)?,
    })
}

/// The farms of the table: 2 x 2, 5 x 5, 10 x 10 and 20 x 20 with shared lines, each without
/// and with midspan buoys (`msqs farm --rows N --cols N --shared [--buoys]`); `quick`: 2 x 2
/// and 5 x 5 only.
pub fn scenes(quick: bool) -> Result<Vec<FarmScene>, String> {
    let sizes: &[usize] = if quick { &[2, 5] } else { &[2, 5, 10, 20] };
    let mut out = Vec::new();
    for &n in sizes {
        for buoys in [false, true] {
            out.push(scene(n, n, buoys)?);
        }
    }
    Ok(out)
}

/// `msqs farm --rows R --cols C --shared [--buoys]` as a scene.
pub fn scene(rows: usize, cols: usize, buoys: bool) -> Result<FarmScene, String> {
    let farm = farm_deck(rows, cols, buoys)?;
    let parsed = msqs::deck::parse(&farm).map_err(|e| format!("farm deck: {e}"))?;
    let system = System::from_deck(&parsed.deck, &Default::default(), &mut Vec::new())
        .map_err(|e| format!("farm deck: {e}"))?;
    Ok(FarmScene {
        deck: farm.clone(),
        name: format!(
            "{rows} x {cols}, shared lines{}",
            if buoys { " + buoys" } else { "" }
        ),
        rows,
        cols,
        buoys,
        system,
    })
}

/// The deck text of `msqs farm --rows R --cols C --shared [--buoys]`.
pub fn farm_deck(rows: usize, cols: usize, buoys: bool) -> Result<String, String> {
    let mut spec = msqs::tools::farm::FarmSpec::new(rows, cols);
    spec.shared = true;
    spec.buoys = buoys;
    spec.command = Some(format!(
        "msqs farm --rows {rows} --cols {cols} --shared{} (msqs bench)",
        if buoys { " --buoys" } else { "" }
    ));
    msqs::tools::farm::generate(&spec)
        .map(|farm| farm.deck)
        .map_err(|e| crate::cli::farm::message(&e))
}

/// MoorPy's times on a farm deck (benches/moorpy_farm.py), if a Python with MoorPy is at hand.
pub struct MoorPyResult {
    pub version: String,
    pub warm_us: f64,
    pub stiffness_us: f64,
    /// Largest difference of MoorPy's body loads at rest from msqs's, relative to the largest
    /// force (forces) and moment (moments) [-].
    pub load_difference: (f64, f64),
}

/// Runs benches/moorpy_farm.py on `deck` with `$MSQS_PYTHON` or the repository's .venv
/// python; `Err` says why not (MoorPy is optional here).
pub fn moorpy(deck: &str, system: &System, samples: usize) -> Result<MoorPyResult, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = std::env::var_os("MSQS_PYTHON")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join(".venv/bin/python"));
    let path = std::env::temp_dir().join(format!("msqs-bench-farm-{}.dat", std::process::id()));
    std::fs::write(&path, deck).map_err(|e| format!("{}: {e}", path.display()))?;
    let env = system.environment;
    let output = std::process::Command::new(&python)
        .arg(root.join("benches/moorpy_farm.py"))
        .arg(&path)
        .args(["--depth", &env.depth.to_string()])
        .args(["--rho", &env.rho.to_string(), "--g", &env.g.to_string()])
        .args(["--samples", &samples.to_string()])
        .output();
    let _ = std::fs::remove_file(&path);
    let output = output.map_err(|e| format!("{}: {e}", python.display()))?;
    if !output.status.success() {
        let err = String::from_utf8_lossy(&output.stderr);
        return Err(format!(
            "{} benches/moorpy_farm.py failed: {}",
            python.display(),
            err.lines().last().unwrap_or("")
        ));
    }
    let v: serde_json::Value = serde_json::from_slice(&output.stdout)
        .map_err(|e| format!("benches/moorpy_farm.py printed no JSON: {e}"))?;
    let number = |key: &str| {
        v[key]
            .as_f64()
            .ok_or_else(|| format!("benches/moorpy_farm.py: no {key}"))
    };
    let theirs: Vec<Vec<f64>> = serde_json::from_value(v["loads"].clone())
        .map_err(|e| format!("benches/moorpy_farm.py: loads: {e}"))?;
    let mut eq = Equilibrium::new(system.clone());
    let solution = eq.solve().map_err(|e| format!("farm at rest: {e}"))?;
    let references: Vec<[f64; 3]> = system.bodies.iter().map(|b| b.reference).collect();
    let ours = body_loads(&solution, system, &references);
    let mut difference = (0.0f64, 0.0f64);
    for part in [0..3, 3..6] {
        let scale = ours
            .iter()
            .flat_map(|l| l[part.clone()].iter().map(|v| v.abs()))
            .fold(0.0, f64::max);
        let worst = ours
            .iter()
            .zip(&theirs)
            .flat_map(|(a, b)| part.clone().map(move |k| (a[k] - b[k]).abs()))
            .fold(0.0, f64::max);
        if part.start == 0 {
            difference.0 = worst / scale;
        } else {
            difference.1 = worst / scale;
        }
    }
    Ok(MoorPyResult {
        version: v["moorpy"].as_str().unwrap_or("?").to_string(),
        warm_us: number("warm_us")?,
        stiffness_us: number("stiffness_us")?,
        load_difference: difference,
    })
}

/// One co-simulation step of the farm's FMU instance (`fmu-build --inputs pose`, in process:
/// the state machine behind the C exports): fmi2SetReal of every pose input (each body's x
/// FARM_MOVE out, then back), fmi2DoStep, fmi2GetReal of every body load.
fn fmu_step(scene: &FarmScene, budget: Budget) -> Result<Timing, String> {
    use super::skipped::{check, Resources};
    use msqs::fmi::instance::{build_system, Instance, Status};
    use msqs::fmi::variables::{self, Binding, BuildOptions, InputMode};
    let options = BuildOptions {
        input_mode: InputMode::Pose,
        depth: None,
        rho: None,
        g: None,
        deck_file: "farm.dat".to_string(),
        library: String::new(),
    };
    let parsed = msqs::deck::parse(&scene.deck).map_err(|e| format!("{}: {e}", scene.name))?;
    let system = build_system(&parsed.deck, &options)?;
    let table = variables::variables(&system, &options);
    let guid = variables::guid(&scene.deck, &options, &table);
    let resources = Resources::new(&options.deck_file, &scene.deck, &options)?;
    let inputs: Vec<(u32, usize)> = table
        .iter()
        .filter_map(|v| match v.binding {
            Binding::Pose { dof } => Some((v.value_reference, dof)),
            _ => None,
        })
        .collect();
    let loads: Vec<u32> = table
        .iter()
        .filter(|v| matches!(v.binding, Binding::BodyLoad { .. }))
        .map(|v| v.value_reference)
        .collect();
    if inputs.len() != 6 * system.bodies.len() || loads.len() != 6 * system.bodies.len() {
        return Err(format!(
            "{}: the FMU has {} pose inputs and {} body loads for {} bodies",
            scene.name,
            inputs.len(),
            loads.len(),
            system.bodies.len()
        ));
    }
    let input_vrs: Vec<u32> = inputs.iter().map(|v| v.0).collect();
    let rest = vec![0.0; inputs.len()];
    let moved: Vec<f64> = inputs
        .iter()
        .map(|&(_, dof)| if dof % 6 == 0 { FARM_MOVE } else { 0.0 })
        .collect();
    let logger = Box::new(|_: Status, _: &str, _: &str| {});
    let mut instance = Instance::instantiate("bench", &guid, resources.path(), logger, false)?;
    check("setup", instance.setup_experiment(0.0))?;
    check("init", instance.enter_initialization_mode())?;
    check("init", instance.exit_initialization_mode())?;
    let mut out_loads = vec![0.0; loads.len()];
    let (mut t, dt, mut out) = (0.0, 0.01, true);
    time(budget, || {
        let values = if out { &moved } else { &rest };
        out = !out;
        check("fmi2SetReal", instance.set_real(&input_vrs, values))?;
        check("fmi2DoStep", instance.do_step(t, dt))?;
        t += dt;
        check("fmi2GetReal", instance.get_real(&loads, &mut out_loads))?;
        std::hint::black_box(&out_loads);
        Ok(())
    })
}
