//! Cost of one co-simulation step of the OC3 Hywind FMU through its C ABI, as a master sees it:
//! fmi2SetReal (surge, alternating +1 mm / -1 mm so that every step re-solves) + fmi2DoStep +
//! fmi2GetReal (the loads), with and without also reading every K[i,j] output.
//!
//! The FMU is written by `msqs fmu` (the release binary), unzipped, and its
//! binaries/linux64/msqs.so is dlopened (libloading through fmi-sys's FMI 2.0 bindings); the
//! timed loop calls the raw C function pointers. Median over 31 batches of ~2 ms each.
//!
//! `cargo bench -p fmu-build --bench fmu_step`

use std::ffi::CString;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[path = "../tests/common/mod.rs"]
mod common;

use common::{msqs_fmu, packaged_options, workspace};
use fmi_sys::fmi2::*;
use msqs::fmi::instance::build_system;
use msqs::fmi::variables::{self, BuildOptions, InputMode, Variable};

const DECK: &str = "OC3Hywind_MAP.dat";
const BATCHES: usize = 31;
const BATCH: Duration = Duration::from_millis(2);
const STEP: f64 = 0.1;

fn options(input_mode: InputMode) -> BuildOptions {
    BuildOptions {
        input_mode,
        depth: Some(320.0),
        rho: None,
        g: Some(9.80665),
        deck_file: DECK.to_string(),
        library: String::new(),
    }
}

/// Builds the FMU of `input_mode` into `directory`, unzips it there, and returns the unzipped
/// directory, the variable table and the GUID.
fn build_and_unzip(directory: &Path, input_mode: InputMode) -> (PathBuf, Vec<Variable>, String) {
    let text = std::fs::read_to_string(workspace().join("tests/data/decks").join(DECK))
        .expect("read the deck");
    let fmu = directory.join(format!("oc3_{}.fmu", input_mode.name()));
    let mode = input_mode.name();
    msqs_fmu(
        DECK,
        &["--inputs", mode, "--depth", "320", "--g", "9.80665"],
        &fmu,
    );
    let options = packaged_options(&fmu);
    assert_eq!(options.input_mode, input_mode);
    let unzipped = directory.join(format!("oc3_{}", input_mode.name()));
    zip::ZipArchive::new(std::fs::File::open(&fmu).expect("open the FMU"))
        .expect("the FMU is a zip")
        .extract(&unzipped)
        .expect("unzip the FMU");
    let parsed = msqs::deck::parse(&text).expect("deck");
    let system = build_system(&parsed.deck, &options).expect("system");
    let table = variables::variables(&system, &options);
    let guid = variables::guid(&text, &options, &table);
    (unzipped, table, guid)
}

/// The raw C entry points of one loaded FMU binary.
struct Fmu {
    _binding: Fmi2Binding,
    instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    free_instance: unsafe extern "C" fn(fmi2Component),
    setup_experiment: unsafe extern "C" fn(
        fmi2Component,
        fmi2Boolean,
        fmi2Real,
        fmi2Real,
        fmi2Boolean,
        fmi2Real,
    ) -> fmi2Status,
    enter_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    exit_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    terminate: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    set_real: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
    ) -> fmi2Status,
    get_real: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2Real,
    ) -> fmi2Status,
    do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
}

impl Fmu {
    fn load(unzipped: &Path) -> Fmu {
        let so = unzipped.join("binaries/linux64/msqs.so");
        // SAFETY: msqs.so is this workspace's cdylib; loading it runs no foreign initialisers.
        let binding = unsafe { Fmi2Binding::new(&so) }
            .unwrap_or_else(|e| panic!("dlopen {}: {e}", so.display()));
        macro_rules! symbol {
            ($name:ident) => {
                *binding
                    .$name
                    .as_ref()
                    .unwrap_or_else(|e| panic!("{}: {e}", stringify!($name)))
            };
        }
        Fmu {
            instantiate: symbol!(fmi2Instantiate),
            free_instance: symbol!(fmi2FreeInstance),
            setup_experiment: symbol!(fmi2SetupExperiment),
            enter_initialization_mode: symbol!(fmi2EnterInitializationMode),
            exit_initialization_mode: symbol!(fmi2ExitInitializationMode),
            terminate: symbol!(fmi2Terminate),
            set_real: symbol!(fmi2SetReal),
            get_real: symbol!(fmi2GetReal),
            do_step: symbol!(fmi2DoStep),
            _binding: binding,
        }
    }
}

fn ok(what: &str, status: fmi2Status) {
    assert_eq!(status, fmi2Status_fmi2OK, "{what} returned {status}");
}

fn vr(table: &[Variable], name: &str) -> u32 {
    table
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// One row of the table.
struct Row {
    mode: &'static str,
    reads: String,
    median: f64,
    low: f64,
    high: f64,
    steps_per_batch: usize,
}

/// Times `step` (which returns the OR of the statuses of its calls): ~2 ms batches, median of
/// the per-step cost over `BATCHES` batches [us].
fn time(mut step: impl FnMut(usize) -> fmi2Status) -> (f64, f64, f64, usize) {
    let mut k = 0usize;
    let mut run = |n: usize| -> Duration {
        let start = Instant::now();
        let mut status = 0;
        for _ in 0..n {
            status |= step(k);
            k += 1;
        }
        let elapsed = start.elapsed();
        assert_eq!(status, fmi2Status_fmi2OK, "a step did not return fmi2OK");
        elapsed
    };
    // Warm up and size the batches to ~2 ms.
    let warm = Instant::now();
    let mut n = 0usize;
    while warm.elapsed() < Duration::from_millis(50) {
        run(16);
        n += 16;
    }
    let per_step = warm.elapsed().as_secs_f64() / n as f64;
    let steps = ((BATCH.as_secs_f64() / per_step).round() as usize).max(1);
    let mut samples: Vec<f64> = (0..BATCHES)
        .map(|_| run(steps).as_secs_f64() * 1e6 / steps as f64)
        .collect();
    samples.sort_by(f64::total_cmp);
    (
        samples[BATCHES / 2],
        samples[0],
        samples[BATCHES - 1],
        steps,
    )
}

fn bench_mode(unzipped: &Path, table: &[Variable], guid: &str, mode: InputMode) -> Vec<Row> {
    let fmu = Fmu::load(unzipped);
    let resources = format!("file://{}", unzipped.join("resources").display());
    let (name, guid, resources) = (
        CString::new(format!("oc3_{}", mode.name())).unwrap(),
        CString::new(guid).unwrap(),
        CString::new(resources).unwrap(),
    );
    // No logger: the steps are all fmi2OK and nothing is logged with logging off.
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    // Inputs moved by the surge, with their values at zero surge.
    let inputs: Vec<(u32, f64)> = match mode {
        InputMode::Pose => vec![(vr(table, "platform.x"), 0.0)],
        InputMode::Nodes => table
            .iter()
            .filter(|v| v.name.starts_with("vessel[") && v.name.ends_with("].x"))
            .map(|v| {
                (
                    v.value_reference,
                    v.start.expect("inputs have start values"),
                )
            })
            .collect(),
    };
    let input_vrs: Vec<u32> = inputs.iter().map(|(v, _)| *v).collect();
    // The per-node loads (pose mode has them too: read alone, they show the platform loads' cost).
    let vessel_loads: Vec<u32> = table
        .iter()
        .filter(|v| {
            v.name.starts_with("vessel[")
                && (v.name.ends_with(".Fx") || v.name.ends_with(".Fy") || v.name.ends_with(".Fz"))
        })
        .map(|v| v.value_reference)
        .collect();
    let loads: Vec<u32> = match mode {
        InputMode::Pose => ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
            .iter()
            .map(|d| vr(table, &format!("platform.{d}")))
            .chain(
                table
                    .iter()
                    .filter(|v| v.name.starts_with("line[") && v.name.ends_with("].T_fair"))
                    .map(|v| v.value_reference),
            )
            .collect(),
        InputMode::Nodes => vessel_loads.clone(),
    };
    assert_eq!(loads.len(), 9);
    let stiffness: Vec<u32> = table
        .iter()
        .filter(|v| v.name.starts_with("K["))
        .map(|v| v.value_reference)
        .collect();
    let with_k: Vec<u32> = loads.iter().chain(&stiffness).copied().collect();
    let load_names = match mode {
        InputMode::Pose => "6 platform loads + 3 T_fair",
        InputMode::Nodes => "9 vessel loads",
    };

    let mut read_sets = vec![
        (loads.clone(), load_names.to_string()),
        (with_k, format!("{load_names} + {} K[i,j]", stiffness.len())),
    ];
    if mode == InputMode::Pose {
        read_sets.push((vessel_loads, "9 vessel loads (diagnostic)".to_string()));
    }
    let mut rows = Vec::new();
    for (reads, label) in &read_sets {
        // SAFETY: the pointers passed are valid for the calls (CStrings, vectors and the
        // callbacks live until fmi2FreeInstance); the component is used on this thread only.
        unsafe {
            let c = (fmu.instantiate)(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &callbacks,
                0,
                0,
            );
            assert!(!c.is_null(), "fmi2Instantiate failed");
            ok(
                "fmi2SetupExperiment",
                (fmu.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            );
            ok(
                "fmi2EnterInitializationMode",
                (fmu.enter_initialization_mode)(c),
            );
            ok(
                "fmi2ExitInitializationMode",
                (fmu.exit_initialization_mode)(c),
            );
            let mut values = vec![0.0; input_vrs.len()];
            let mut out = vec![0.0; reads.len()];
            let mut t = 0.0;
            let (median, low, high, steps) = time(|k| {
                let surge = if k % 2 == 0 { 1e-3 } else { -1e-3 };
                for (slot, (_, start)) in values.iter_mut().zip(&inputs) {
                    *slot = start + surge;
                }
                let mut status = (fmu.set_real)(
                    c,
                    input_vrs.as_ptr(),
                    input_vrs.len(),
                    black_box(values.as_ptr()),
                );
                status |= (fmu.do_step)(c, t, STEP, 1);
                t += STEP;
                status |= (fmu.get_real)(c, reads.as_ptr(), reads.len(), out.as_mut_ptr());
                black_box(&out);
                status
            });
            // A sanity check that the outputs are loads, not zeros.
            assert!(out[..9].iter().any(|x| x.abs() > 1e5), "{out:?}");
            ok("fmi2Terminate", (fmu.terminate)(c));
            (fmu.free_instance)(c);
            rows.push(Row {
                mode: mode.name(),
                reads: label.clone(),
                median,
                low,
                high,
                steps_per_batch: steps,
            });
        }
    }
    rows
}

/// The same solve without the FMU: msqs::equilibrium directly, for the FMU's overhead.
fn bench_direct() -> Row {
    let text = std::fs::read_to_string(workspace().join("tests/data/decks").join(DECK))
        .expect("read the deck");
    let parsed = msqs::deck::parse(&text).expect("deck");
    let system = build_system(&parsed.deck, &options(InputMode::Pose)).expect("system");
    let vessels = system.vessel_nodes();
    let mut equilibrium = msqs::equilibrium::Equilibrium::new(system.clone());
    equilibrium.solve().expect("solve");
    let (median, low, high, steps) = time(|k| {
        let surge = if k % 2 == 0 { 1e-3 } else { -1e-3 };
        for &v in &vessels {
            let mut p = system.nodes[v].position;
            p[0] += surge;
            equilibrium.set_position(v, p).expect("finite");
        }
        let solution = equilibrium.solve().expect("solve");
        black_box(msqs::body::body_loads(
            &solution,
            &system,
            &[[surge, 0.0, 0.0]],
        ));
        fmi2Status_fmi2OK
    });
    Row {
        mode: "(none: msqs::Equilibrium::solve + body_loads, no FMU)",
        reads: "6 platform loads".to_string(),
        median,
        low,
        high,
        steps_per_batch: steps,
    }
}

fn machine() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.trim().to_string())
        })
        .unwrap_or_else(|| "model name: unknown".to_string())
}

fn main() {
    // `cargo test --benches` runs this with no --bench flag: a quick smoke run is enough there,
    // but the measurement is the same code, so just run it.
    let directory = tempfile::tempdir().expect("temporary directory");
    let mut rows = Vec::new();
    for mode in [InputMode::Pose, InputMode::Nodes] {
        let (unzipped, table, guid) = build_and_unzip(directory.path(), mode);
        rows.extend(bench_mode(&unzipped, &table, &guid, mode));
    }
    rows.push(bench_direct());

    println!("`cargo bench -p fmu-build --bench fmu_step`");
    println!();
    println!("{}", machine());
    println!();
    println!(
        "OC3 Hywind FMU (3 lines, depth 320 m), one step = fmi2SetReal(surge +/-1 mm, \
         alternating) + fmi2DoStep + fmi2GetReal; median of {BATCHES} batches of ~{} ms",
        BATCH.as_millis()
    );
    println!();
    println!("| inputs | fmi2GetReal reads | median us/step | min | max | steps/batch |");
    println!("|---|---|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {} |",
            r.mode, r.reads, r.median, r.low, r.high, r.steps_per_batch
        );
    }
    println!();
    println!("Reference: MAP++ in OpenFAST, 2.98 us per step; target here <= 1 us without K.");
}
