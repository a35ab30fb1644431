//! The FMU instance in safe Rust (no C ABI): directional derivatives of every continuous
//! output against central differences, the ModelStructure against perturbations, saved states
//! that cannot lie, and what a pose that cannot be solved does (solver.on_failure).
//!
//! Tolerances: a directional derivative passes if |dd - cd| <= 1e-5 |cd| + 1e-5 times the
//! largest |cd| of the same known among the outputs of the same unit (the floor for entries
//! that are zero up to rounding: test_fmu.py's convention). The master-side central
//! differences are Richardson-extrapolated, (4 D(h) - D(2h))/3 with h = 1e-5 of the known's
//! scale (the depth for m, 1 rad, a parameter's value), each side re-solved warm from the base
//! with the instance's solver tolerances set to 1e-13 (at the defaults the element solves
//! leave ~1e-9 of noise in K, too much to difference at that h); truncation is O(h^4).
//! Structure: a perturbation (1e-3 of the known's scale) must move every declared dependent
//! output by more than 1e-12 of the largest output of its unit, and no undeclared one by more
//! than that (1e-11 for K, which comes out of a condensation with cancellation; solved to 1e-13, the solver's noise is far below it; a weak but real coupling, e.g. K_body on
//! the reference point at a small rotation, is far above it).
#![allow(non_snake_case)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use msqs::fmi::instance::{build_system, Instance, Status};
use msqs::fmi::state;
use msqs::fmi::structure;
use msqs::fmi::variables::{
    self, Binding, BuildOptions, Causality, InputMode, VarType, Variable, BUILD_OPTIONS_FILE,
};

type Log = Arc<Mutex<Vec<(Status, String)>>>;

struct Case {
    deck: &'static str,
    depth: Option<f64>,
    g: Option<f64>,
    mode: InputMode,
}

const OC3_POSE: Case = Case {
    deck: "OC3Hywind_MAP.dat",
    depth: Some(320.0),
    g: Some(9.80665),
    mode: InputMode::Pose,
};

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for mode in [InputMode::Pose, InputMode::Nodes] {
        v.push(Case {
            deck: "OC3Hywind_MAP.dat",
            depth: Some(320.0),
            g: Some(9.80665),
            mode,
        });
        v.push(Case {
            deck: "OC4Semi_MAP.dat",
            depth: Some(200.0),
            g: Some(9.80665),
            mode,
        });
        v.push(Case {
            deck: "fig8.map",
            depth: None,
            g: None,
            mode,
        });
        v.push(Case {
            deck: "fig4.map",
            depth: None,
            g: None,
            mode,
        });
    }
    v
}

fn deck_text(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/decks")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// An instance of the FMU of `text` built with the case's options, as fmu-build would.
fn instance_of(case: &Case, text: &str) -> (Instance, Vec<Variable>, Log) {
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    let options = BuildOptions {
        input_mode: case.mode,
        depth: case.depth,
        rho: None,
        g: case.g,
        deck_file: case.deck.to_string(),
        library: String::new(),
    };
    let dir = std::env::temp_dir().join(format!(
        "msqs-fmu-instance-{}-{}",
        std::process::id(),
        COUNT.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(case.deck), text).unwrap();
    std::fs::write(dir.join(BUILD_OPTIONS_FILE), options.to_text()).unwrap();
    let deck = msqs::deck::parse(text).unwrap().deck;
    let system = build_system(&deck, &options).unwrap();
    let table = variables::variables(&system, &options);
    let guid = variables::guid(text, &options, &table);
    let log: Log = Arc::default();
    let sink = log.clone();
    let instance = Instance::instantiate(
        "test",
        &guid,
        &dir,
        Box::new(move |status, _, message| sink.lock().unwrap().push((status, message.into()))),
        false,
    )
    .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    (instance, table, log)
}

fn instance(case: &Case) -> (Instance, Vec<Variable>, Log) {
    instance_of(case, &deck_text(case.deck))
}

/// The instance for master-side central differences: solves to 1e-13.
fn tight(mut i: Instance) -> Instance {
    i.set_tolerance(1e-13);
    i
}

fn initialize(i: &mut Instance) {
    i.setup_experiment(0.0).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
}

fn vr(index: usize) -> u32 {
    index as u32 + 1
}

fn indices(table: &[Variable], keep: impl Fn(&Variable) -> bool) -> Vec<usize> {
    (0..table.len()).filter(|&i| keep(&table[i])).collect()
}

fn read(i: &mut Instance, which: &[usize]) -> Vec<f64> {
    let vrs: Vec<u32> = which.iter().map(|&k| vr(k)).collect();
    let mut out = vec![0.0; which.len()];
    assert_eq!(i.get_real(&vrs, &mut out).unwrap(), Status::Ok);
    out
}

fn set(i: &mut Instance, index: usize, value: f64) {
    i.set_real(&[vr(index)], &[value]).unwrap();
}

fn get(i: &mut Instance, index: usize) -> f64 {
    read(i, &[index])[0]
}

/// The scale an input or parameter is moved against.
fn scale_of(v: &Variable, value: f64, depth: f64) -> f64 {
    match v.binding {
        Binding::Pose { dof } if dof % 6 >= 3 => 1.0,
        Binding::Depth | Binding::Rho | Binding::Gravity | Binding::Length { .. } => value.abs(),
        _ => depth,
    }
}

/// Moves the inputs off the deck's pose, so that nothing is symmetric by accident (each body
/// of a multi-body deck by a different amount).
fn move_off_zero(i: &mut Instance, table: &[Variable]) {
    for (k, v) in table.iter().enumerate() {
        let delta = match v.binding {
            Binding::Pose { dof } => {
                [6.0, -2.5, 0.4, 0.02, -0.03, 0.05][dof % 6] * (1.0 - 0.4 * (dof / 6) as f64)
            }
            Binding::VesselPosition { node, axis } => [5.0, -2.0, 0.3][axis] + 0.1 * node as f64,
            _ => continue,
        };
        let x = get(i, k);
        set(i, k, x + delta);
    }
}

/// Outputs' scales by unit: the largest |value| among the outputs of each unit.
fn unit_scales(table: &[Variable], outputs: &[usize], values: &[f64]) -> Vec<f64> {
    outputs
        .iter()
        .map(|&o| {
            outputs
                .iter()
                .zip(values)
                .filter(|(&p, _)| table[p].unit == table[o].unit)
                .fold(0.0f64, |m, (_, x)| m.max(x.abs()))
        })
        .collect()
}

/// Central differences of `outputs` with respect to known `k` at the instance's current state
/// (each side re-solved, warm-started; the state is put back after).
fn central_differences(
    i: &mut Instance,
    table: &[Variable],
    outputs: &[usize],
    k: usize,
    depth: f64,
) -> Vec<f64> {
    let x = get(i, k);
    let h = 1e-5 * scale_of(&table[k], x, depth);
    let saved = i.snapshot();
    let mut at = |dx: f64| {
        set(i, k, x + dx);
        let values = read(i, outputs);
        i.restore(&saved).unwrap();
        values
    };
    let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
    (0..outputs.len())
        .map(|o| {
            let d1 = (p1[o] - m1[o]) / (2.0 * h);
            let d2 = (p2[o] - m2[o]) / (4.0 * h);
            (4.0 * d1 - d2) / 3.0
        })
        .collect()
}

fn check_derivatives(
    label: &str,
    i: &mut Instance,
    table: &[Variable],
    knowns: &[usize],
    depth: f64,
) -> usize {
    let outputs = indices(table, |v| v.is_continuous_output());
    let out_vrs: Vec<u32> = outputs.iter().map(|&o| vr(o)).collect();
    let mut analytic = Vec::new();
    let mut numeric = Vec::new();
    for &k in knowns {
        let mut dd = vec![0.0; outputs.len()];
        let status = i
            .directional_derivative(&out_vrs, &[vr(k)], &[1.0], &mut dd)
            .unwrap_or_else(|f| panic!("{label}: {}", f.message));
        assert_eq!(status, Status::Ok, "{label}");
        analytic.push(dd);
        numeric.push(central_differences(i, table, &outputs, k, depth));
    }
    let mut bad = Vec::new();
    for (n, &k) in knowns.iter().enumerate() {
        let floors = unit_scales(table, &outputs, &numeric[n]);
        for (o, &out) in outputs.iter().enumerate() {
            let (dd, cd) = (analytic[n][o], numeric[n][o]);
            let tolerance = 1e-5 * cd.abs() + 1e-5 * floors[o];
            if (dd - cd).abs() > tolerance || !dd.is_finite() {
                bad.push(format!(
                    "d {} / d {}: {dd:e} vs central difference {cd:e} (tolerance {tolerance:e})",
                    table[out].name, table[k].name
                ));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{label}: {} of {} derivatives differ:\n{}",
        bad.len(),
        knowns.len() * outputs.len(),
        bad.join("\n")
    );
    knowns.len() * outputs.len()
}

/// Every continuous output, with respect to every input, equals a central difference to 1e-5
/// (analytic for all but K, internal central differences for K); also a combined direction.
#[test]
fn directional_derivatives_of_every_output_match_central_differences() {
    let mut checked = 0;
    for case in cases() {
        let (i, table, _) = instance(&case);
        let mut i = tight(i);
        initialize(&mut i);
        move_off_zero(&mut i, &table);
        let depth = get(&mut i, 0);
        let inputs = indices(&table, |v| v.causality == Causality::Input);
        let label = format!("{} {:?}", case.deck, case.mode);
        checked += check_derivatives(&label, &mut i, &table, &inputs, depth);

        // Linearity: one call with every input seeded equals the sum of the columns.
        let outputs = indices(&table, |v| v.is_continuous_output());
        let out_vrs: Vec<u32> = outputs.iter().map(|&o| vr(o)).collect();
        let in_vrs: Vec<u32> = inputs.iter().map(|&k| vr(k)).collect();
        let seed: Vec<f64> = (0..inputs.len()).map(|n| 0.5 - 0.13 * n as f64).collect();
        let mut combined = vec![0.0; outputs.len()];
        i.directional_derivative(&out_vrs, &in_vrs, &seed, &mut combined)
            .unwrap();
        let mut sum = vec![0.0; outputs.len()];
        let mut scale = vec![0.0f64; outputs.len()];
        for (n, &k) in in_vrs.iter().enumerate() {
            let mut column = vec![0.0; outputs.len()];
            i.directional_derivative(&out_vrs, &[k], &[1.0], &mut column)
                .unwrap();
            for o in 0..outputs.len() {
                sum[o] += seed[n] * column[o];
                scale[o] = scale[o].max((seed[n] * column[o]).abs());
            }
        }
        let floors = unit_scales(&table, &outputs, &scale);
        for o in 0..outputs.len() {
            assert!(
                (combined[o] - sum[o]).abs() <= 1e-5 * floors[o],
                "{label}: {} combined {} vs sum {}",
                table[outputs[o]].name,
                combined[o],
                sum[o]
            );
        }
    }
    assert!(checked > 1000, "only {checked} derivatives checked");
}

/// In initialization mode, with respect to the Real parameters (depth, rho, g, lengths, the
/// reference point).
#[test]
fn directional_derivatives_with_respect_to_parameters() {
    for case in [
        OC3_POSE,
        Case {
            deck: "fig8.map",
            depth: None,
            g: None,
            mode: InputMode::Nodes,
        },
    ] {
        let (i, table, _) = instance(&case);
        let mut i = tight(i);
        i.setup_experiment(0.0).unwrap();
        i.enter_initialization_mode().unwrap();
        move_off_zero(&mut i, &table);
        let depth = get(&mut i, 0);
        // The paper's decks put the anchors at the default depth: a shallower seabed is
        // invalid there, so the depth derivative is one-sided (an error, checked below).
        let paper = case.deck.ends_with(".map");
        let parameters = indices(&table, |v| {
            v.causality == Causality::Parameter
                && v.kind == VarType::Real
                && !(paper && v.binding == Binding::Depth)
        });
        if paper {
            let outputs = indices(&table, |v| v.is_continuous_output());
            let mut dd = vec![0.0];
            let f = i
                .directional_derivative(&[vr(outputs[0])], &[vr(0)], &[1.0], &mut dd)
                .unwrap_err();
            assert!(f.message.contains("below the seabed"), "{}", f.message);
        }
        let label = format!("{} {:?} parameters", case.deck, case.mode);
        check_derivatives(&label, &mut i, &table, &parameters, depth);
        // After initialization, parameters are refused as knowns.
        i.exit_initialization_mode().unwrap();
        let outputs = indices(&table, |v| v.is_continuous_output());
        let mut dd = vec![0.0; 1];
        let f = i
            .directional_derivative(&[vr(outputs[0])], &[vr(parameters[0])], &[1.0], &mut dd)
            .unwrap_err();
        assert!(
            f.message.contains("initialization mode only"),
            "{}",
            f.message
        );
    }
}

/// solver.* are discrete: not differentiated.
#[test]
fn directional_derivative_refuses_discrete_outputs() {
    let (mut i, table, _) = instance(&OC3_POSE);
    initialize(&mut i);
    let input = indices(&table, |v| v.causality == Causality::Input)[0];
    for name in ["solver.residual", "solver.iterations", "solver.ok"] {
        let k = table.iter().position(|v| v.name == name).unwrap();
        let f = i
            .directional_derivative(&[vr(k)], &[vr(input)], &[1.0], &mut [0.0])
            .unwrap_err();
        assert!(
            f.message.contains("not a continuous Real output"),
            "{name}: {}",
            f.message
        );
    }
}

/// Every (output, input) pair: declared dependent iff a perturbation moves the output, and
/// every (output, parameter) pair at initialization likewise (InitialUnknowns).
#[test]
fn model_structure_matches_perturbations() {
    for case in cases() {
        check_structure(&case, 1e-3);
    }
}

/// The check of `model_structure_matches_perturbations` for one case; depth, rho and g moved
/// by `environment_step` of their value (1e-3 like the rest, or more to see a weak coupling).
fn check_structure(case: &Case, environment_step: f64) {
    {
        let label = format!("{} {:?}", case.deck, case.mode);
        let (i, table, _) = instance(case);
        let mut i = tight(i);
        let deck = msqs::deck::parse(&deck_text(case.deck)).unwrap().deck;
        let options = BuildOptions {
            input_mode: case.mode,
            depth: case.depth,
            rho: None,
            g: case.g,
            deck_file: case.deck.to_string(),
            library: String::new(),
        };
        let system = build_system(&deck, &options).unwrap();
        let deps = structure::dependencies(&system, case.mode, &table);
        let outputs: Vec<usize> = deps.iter().map(|d| d.output).collect();
        assert_eq!(
            outputs,
            indices(&table, |v| v.causality == Causality::Output),
            "{label}: one entry per output, in order"
        );
        let real_outputs: Vec<usize> = outputs
            .iter()
            .copied()
            .filter(|&o| table[o].kind == VarType::Real)
            .collect();
        let (mut declared_moved, mut undeclared_still) = (0, 0);
        let mut check = |i: &mut Instance, known: usize, initial: bool| {
            let base = read(i, &real_outputs);
            let scales = unit_scales(&table, &real_outputs, &base);
            let x = get(i, known);
            let depth = get(i, 0);
            let step = match table[known].binding {
                Binding::Depth | Binding::Rho | Binding::Gravity => environment_step,
                _ => 1e-3,
            };
            let h = step * scale_of(&table[known], x, depth);
            let saved = i.snapshot();
            set(i, known, x + h);
            let moved = read(i, &real_outputs);
            i.restore(&saved).unwrap();
            // Each element's L_B at the base: whether it lies on the seabed here.
            let lays = |element: usize| {
                real_outputs.iter().zip(&base).any(|(&p, &value)| {
                    table[p].binding
                        == Binding::Line {
                            element,
                            quantity: variables::LineQuantity::LayLength,
                        }
                        && value > 0.0
                })
            };
            for (n, &o) in real_outputs.iter().enumerate() {
                let d = deps.iter().find(|d| d.output == o).unwrap();
                let declared =
                    d.inputs.contains(&known) || (initial && d.parameters.contains(&known));
                let change = (moved[n] - base[n]).abs();
                let scale = scales[n].max(f64::MIN_POSITIVE);
                let size = base[n].abs().max(moved[n].abs());
                let what = format!("{label}: {} on {}", table[o].name, table[known].name);
                if declared {
                    // A declared dependency may be zero here for a reason of the regime:
                    // L_B of a line off the seabed, a suspended line's L_B, solver.residual;
                    // the depth where no line of the output's groups (their lengths among
                    // its parameters) lies on the seabed at this pose.
                    let off_seabed = table[known].binding == Binding::Depth
                        && d.parameters.iter().all(|&p| match table[p].binding {
                            Binding::Length { element } => !lays(element),
                            _ => true,
                        });
                    let may_be_zero = off_seabed
                        || matches!(
                            table[o].binding,
                            Binding::Line {
                                quantity: variables::LineQuantity::LayLength,
                                ..
                            } | Binding::Residual
                        )
                        || size <= 1e-10 * scale; // zero up to rounding at this pose (symmetry)
                    assert!(
                        may_be_zero || change > 1e-12 * scale,
                        "{what}: declared, but moved only {change:e} (of {size:e}, scale {scale:e})"
                    );
                    declared_moved += 1;
                } else {
                    // K comes out of a condensation with cancellation: 1e-11 of its scale.
                    let noise = if matches!(table[o].binding, Binding::Stiffness { .. }) {
                        1e-11
                    } else {
                        1e-12
                    };
                    assert!(
                        change <= noise * scale,
                        "{what}: not declared, but moved {change:e} (scale {scale:e})"
                    );
                    undeclared_still += 1;
                }
            }
        };
        // Outputs (at communication points): inputs.
        initialize(&mut i);
        move_off_zero(&mut i, &table);
        for k in indices(&table, |v| v.causality == Causality::Input) {
            check(&mut i, k, false);
        }
        // InitialUnknowns: inputs and parameters, in initialization mode.
        let mut i = tight(instance(case).0);
        i.setup_experiment(0.0).unwrap();
        i.enter_initialization_mode().unwrap();
        move_off_zero(&mut i, &table);
        for k in indices(&table, |v| {
            v.kind == VarType::Real && v.causality != Causality::Output
        }) {
            check(&mut i, k, true);
        }
        assert!(declared_moved > 0, "{label}");
        if case.mode == InputMode::Nodes && case.deck.starts_with("OC") {
            assert!(
                undeclared_still > 0,
                "{label}: independent lines are not declared so"
            );
        }
    }
}

/// Every single-bit flip of a serialized OC3 state is refused, and so is a state of the FMU of
/// a changed deck (same node and line counts).
#[test]
fn corrupted_and_foreign_states_are_refused() {
    let (mut i, table, _) = instance(&OC3_POSE);
    initialize(&mut i);
    move_off_zero(&mut i, &table);
    let outputs = indices(&table, |v| v.is_continuous_output());
    let before = read(&mut i, &outputs);
    let bytes = state::serialize(&i.snapshot());
    assert!(state::deserialize(&bytes, i.guid()).is_ok());
    let mut refused = 0;
    for bit in 0..8 * bytes.len() {
        let mut flipped = bytes.clone();
        flipped[bit / 8] ^= 1 << (bit % 8);
        let e = state::deserialize(&flipped, i.guid()).expect_err("a flipped bit was accepted");
        assert!(
            e.contains("corrupted") || e.contains("magic"),
            "bit {bit}: {e}"
        );
        refused += 1;
    }
    assert_eq!(refused, 8 * bytes.len());
    // Truncated and extended states.
    assert!(state::deserialize(&bytes[..bytes.len() - 1], i.guid()).is_err());
    assert!(state::deserialize(&[bytes.clone(), vec![0]].concat(), i.guid()).is_err());

    // The deck with line 1 longer: same counts, another GUID.
    let changed = deck_text(OC3_POSE.deck).replacen("902.2", "905", 1);
    assert_ne!(changed, deck_text(OC3_POSE.deck));
    let (mut other, _, _) = instance_of(&OC3_POSE, &changed);
    initialize(&mut other);
    let foreign = state::serialize(&other.snapshot());
    let e = state::deserialize(&foreign, i.guid()).unwrap_err();
    assert!(e.contains("another FMU"), "{e}");
    let f = i.restore(&other.snapshot()).unwrap_err();
    assert!(f.message.contains("another FMU"), "{}", f.message);
    // Nothing changed in the instance that refused them.
    assert_eq!(read(&mut i, &outputs), before);
}

fn pose_index(table: &[Variable], name: &str) -> usize {
    table.iter().position(|v| v.name == name).unwrap()
}

fn set_integer(i: &mut Instance, table: &[Variable], name: &str, value: i32) {
    i.set_integer(&[vr(pose_index(table, name))], &[value])
        .unwrap();
}

fn ok(i: &mut Instance, table: &[Variable]) -> bool {
    let mut out = [false];
    i.get_boolean(&[vr(pose_index(table, "solver.ok"))], &mut out)
        .unwrap();
    out[0]
}

/// solver.on_failure = 1 (stop): Discard, Terminated, the last successful time at the step's
/// start, outputs readable with Ok (the last good ones, solver.ok false).
#[test]
fn a_failed_pose_stops_the_run_cleanly() {
    let (mut i, table, log) = instance(&OC3_POSE);
    initialize(&mut i);
    let x = pose_index(&table, "platform.x");
    let z = pose_index(&table, "platform.z");
    let t_fair = pose_index(&table, "line[1].T_fair");
    set(&mut i, x, 5.0);
    assert_eq!(i.do_step(0.0, 0.5).unwrap(), Status::Ok);
    let good = get(&mut i, t_fair);
    assert!(ok(&mut i, &table) && !i.terminated());
    set(&mut i, z, -400.0);
    let f = i.do_step(0.5, 0.5).unwrap_err();
    assert_eq!(f.status, Status::Discard);
    assert!(f.message.contains("on_failure = 1 (stop)"), "{}", f.message);
    assert!(i.terminated());
    assert_eq!(i.last_successful_time(), 0.5);
    let mut out = [0.0];
    assert_eq!(i.get_real(&[vr(t_fair)], &mut out).unwrap(), Status::Ok);
    assert_eq!(out[0], good);
    assert!(!ok(&mut i, &table));
    // A solvable pose again: solved, and no longer terminated.
    set(&mut i, z, 0.0);
    assert_eq!(i.do_step(0.5, 0.5).unwrap(), Status::Ok);
    assert!(ok(&mut i, &table) && !i.terminated());
    assert_eq!(i.last_successful_time(), 1.0);
    assert!(
        log.lock().unwrap().is_empty(),
        "the instance logs through export.rs only"
    );
}

/// solver.on_failure = 2 (hold): Warning (logged), the run goes on with the last good outputs
/// and solver.ok false; the next solvable pose solves. A read that makes the failed solve
/// itself is a Warning, later reads are Ok.
#[test]
fn a_failed_pose_holds_the_last_good_solution() {
    let (mut i, table, log) = instance(&OC3_POSE);
    set_integer(&mut i, &table, "solver.on_failure", 2);
    initialize(&mut i);
    let z = pose_index(&table, "platform.z");
    let t_fair = pose_index(&table, "line[1].T_fair");
    assert_eq!(i.do_step(0.0, 0.5).unwrap(), Status::Ok);
    let good = get(&mut i, t_fair);
    set(&mut i, z, -400.0);
    assert_eq!(i.do_step(0.5, 0.5).unwrap(), Status::Warning);
    {
        let log = log.lock().unwrap();
        let (status, message) = log.last().expect("the hold is logged");
        assert_eq!(*status, Status::Warning);
        assert!(message.contains("on_failure = 2 (hold)"), "{message}");
    }
    assert!(!i.terminated());
    assert_eq!(i.last_successful_time(), 1.0);
    assert_eq!(get(&mut i, t_fair), good);
    assert!(!ok(&mut i, &table));
    // Feedthrough: set a new unsolvable pose and read before stepping: Warning once.
    set(&mut i, z, -450.0);
    let mut out = [0.0];
    assert_eq!(
        i.get_real(&[vr(t_fair)], &mut out).unwrap(),
        Status::Warning
    );
    assert_eq!(out[0], good);
    assert_eq!(i.get_real(&[vr(t_fair)], &mut out).unwrap(), Status::Ok);
    set(&mut i, z, 0.0);
    assert_eq!(i.do_step(1.0, 0.5).unwrap(), Status::Ok);
    assert!(ok(&mut i, &table));
    let back = get(&mut i, t_fair);
    assert!(
        (back - good).abs() <= 1e-9 * good,
        "back at the same pose: {back} vs {good}"
    );
    // on_failure is tunable, and only 1 or 2.
    set_integer(&mut i, &table, "solver.on_failure", 1);
    let k = vr(pose_index(&table, "solver.on_failure"));
    assert!(i.set_integer(&[k], &[3]).is_err());
    assert!(
        i.set_real(&[k], &[1.0]).is_err(),
        "an Integer is not set with fmi2SetReal"
    );
}

/// A deck in the FMU's resources that is not UTF-8: fmi2Instantiate fails with the line and
/// column of the first bad byte (as `msqs check` reports it), not with "stream did not
/// contain valid UTF-8".
#[test]
fn a_deck_that_is_not_utf8_is_located_at_instantiation() {
    let case = OC3_POSE;
    let options = BuildOptions {
        input_mode: case.mode,
        depth: case.depth,
        rho: None,
        g: case.g,
        deck_file: case.deck.to_string(),
        library: String::new(),
    };
    let mut bytes = deck_text(case.deck).into_bytes();
    // A Latin-1 degree sign (0xb0) after "ok, " on a new second line: line 2, column 5.
    let first_line_end = bytes.iter().position(|&b| b == b'\n').unwrap();
    bytes.splice(
        first_line_end + 1..first_line_end + 1,
        b"ok, \xb0C\n".iter().copied(),
    );
    let dir = std::env::temp_dir().join(format!("msqs-fmu-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(case.deck), bytes).unwrap();
    std::fs::write(dir.join(BUILD_OPTIONS_FILE), options.to_text()).unwrap();
    let result = Instance::instantiate("test", "any", &dir, Box::new(|_, _, _| {}), false);
    std::fs::remove_dir_all(&dir).unwrap();
    let err = result.err().expect("a deck that is not UTF-8 is refused");
    assert!(
        err.starts_with("OC3Hywind_MAP.dat: ")
            && err.contains("line 2, column 5: expected UTF-8")
            && err.contains("\\xb0"),
        "{err}"
    );
}

// ---- several bodies (tests/data/decks/three_bodies.map: bodies 1, 2 and east) ----------------

const THREE_BODIES: Case = Case {
    deck: "three_bodies.map",
    depth: None,
    g: None,
    mode: InputMode::Pose,
};

const POSE_DOFS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
const LOAD_DOFS: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

fn names(table: &[Variable], causality: Causality) -> Vec<String> {
    table
        .iter()
        .filter(|v| v.causality == causality)
        .map(|v| v.name.clone())
        .collect()
}

/// Per body, its pose inputs (`platform[1].x`, `platform.east.x`), its loads and reference
/// point; the stiffness outputs only for the coupled pairs (1-2, 2-east and the diagonal), by
/// their indices into the stacked 18 x 18 matrix.
#[test]
fn several_bodies_have_their_own_variables() {
    let (_, table, _) = instance(&THREE_BODIES);
    let prefixes = ["platform[1]", "platform[2]", "platform.east"];
    let inputs: Vec<String> = prefixes
        .iter()
        .flat_map(|p| POSE_DOFS.map(|d| format!("{p}.{d}")))
        .collect();
    assert_eq!(names(&table, Causality::Input), inputs);
    let parameters = names(&table, Causality::Parameter);
    for (p, x) in prefixes.iter().zip([0.0, 600.0, 1200.0]) {
        for (a, start) in ["x", "y", "z"].iter().zip([x, 0.0, 0.0]) {
            let name = format!("{p}.reference.{a}");
            let v = table.iter().find(|v| v.name == name).unwrap();
            assert_eq!(v.start, Some(start), "{name}");
            assert!(parameters.contains(&name));
        }
    }
    let outputs = names(&table, Causality::Output);
    for p in prefixes {
        for d in LOAD_DOFS {
            assert!(outputs.contains(&format!("{p}.{d}")), "{p}.{d}");
        }
    }
    assert!(!outputs.iter().any(|n| n.starts_with("platform.F")));
    // The stored blocks: (1,1) (1,2) (2,1) (2,2) (2,east) (east,2) (east,east).
    let mut blocks = std::collections::BTreeSet::new();
    let mut count = 0;
    for v in &table {
        if let Binding::Stiffness { row, col } = v.binding {
            assert_eq!(v.name, format!("K[{},{}]", row + 1, col + 1));
            blocks.insert((row / 6, col / 6));
            count += 1;
        }
    }
    let expected: std::collections::BTreeSet<(usize, usize)> =
        [(0, 0), (0, 1), (1, 0), (1, 1), (1, 2), (2, 1), (2, 2)].into();
    assert_eq!(blocks, expected);
    assert_eq!(count, 7 * 36);
    let unit = |name: &str| table.iter().find(|v| v.name == name).unwrap().unit;
    assert_eq!(unit("K[7,1]"), "N/m");
    assert_eq!(unit("K[10,13]"), "N");
    assert_eq!(unit("K[7,16]"), "N/rad");
    assert_eq!(unit("K[18,18]"), "N.m/rad");
    assert!(!table
        .iter()
        .any(|v| v.name == "K[1,13]" || v.name == "K[13,1]"));
    // A one-body deck keeps the single-platform names.
    let (_, oc3, _) = instance(&OC3_POSE);
    let oc3_inputs = names(&oc3, Causality::Input);
    assert_eq!(
        oc3_inputs,
        POSE_DOFS.map(|d| format!("platform.{d}")).to_vec()
    );
}

/// ModelStructure: body 1's loads do not depend on east's pose (they are not coupled), body
/// 2's on all three, K(1,2) on bodies 1 and 2 only; and every pair against perturbations.
#[test]
fn several_bodies_model_structure_is_exact() {
    let (_, table, _) = instance(&THREE_BODIES);
    let deck = msqs::deck::parse(&deck_text(THREE_BODIES.deck))
        .unwrap()
        .deck;
    let options = BuildOptions {
        input_mode: InputMode::Pose,
        depth: None,
        rho: None,
        g: None,
        deck_file: THREE_BODIES.deck.to_string(),
        library: String::new(),
    };
    let system = build_system(&deck, &options).unwrap();
    let deps = structure::dependencies(&system, InputMode::Pose, &table);
    let index = |name: &str| table.iter().position(|v| v.name == name).unwrap();
    let inputs_of = |name: &str| -> Vec<String> {
        let o = index(name);
        let d = deps.iter().find(|d| d.output == o).unwrap();
        d.inputs.iter().map(|&i| table[i].name.clone()).collect()
    };
    let body_inputs = |prefixes: &[&str]| -> Vec<String> {
        prefixes
            .iter()
            .flat_map(|p| POSE_DOFS.map(|d| format!("{p}.{d}")))
            .collect()
    };
    assert_eq!(
        inputs_of("platform[1].Fx"),
        body_inputs(&["platform[1]", "platform[2]"])
    );
    assert_eq!(
        inputs_of("platform[2].Mz"),
        body_inputs(&["platform[1]", "platform[2]", "platform.east"])
    );
    assert_eq!(
        inputs_of("platform.east.Fy"),
        body_inputs(&["platform[2]", "platform.east"])
    );
    // K(1,2): line 7 alone; K(2,2): every line at body 2; K(2,east): the buoyed line.
    assert_eq!(
        inputs_of("K[1,7]"),
        body_inputs(&["platform[1]", "platform[2]"])
    );
    assert_eq!(
        inputs_of("K[7,7]"),
        body_inputs(&["platform[1]", "platform[2]", "platform.east"])
    );
    assert_eq!(
        inputs_of("K[8,13]"),
        body_inputs(&["platform[2]", "platform.east"])
    );
    assert_eq!(inputs_of("line[1].T_fair"), body_inputs(&["platform[1]"]));
    assert_eq!(
        inputs_of("node[17].x"),
        body_inputs(&["platform[2]", "platform.east"])
    );
    // g moves the buoy (node 17) sideways only through the lines' stretch: 1.7e-11 m for 1e-3
    // of g, below the check's floor (1e-12 of the largest position, 900 m); 10 % shows it.
    check_structure(&THREE_BODIES, 0.1);
}

/// Directional derivatives of every output with respect to every body's pose (and, in
/// initialization mode, every parameter, the reference points too) against central
/// differences of the FMU's own outputs.
#[test]
fn several_bodies_directional_derivatives_match_central_differences() {
    let (i, table, _) = instance(&THREE_BODIES);
    let mut i = tight(i);
    initialize(&mut i);
    move_off_zero(&mut i, &table);
    let depth = get(&mut i, 0);
    let inputs = indices(&table, |v| v.causality == Causality::Input);
    assert_eq!(inputs.len(), 18);
    let checked = check_derivatives("three_bodies inputs", &mut i, &table, &inputs, depth);
    assert!(checked > 18 * 300, "{checked}");

    let (i, table, _) = instance(&THREE_BODIES);
    let mut i = tight(i);
    i.setup_experiment(0.0).unwrap();
    i.enter_initialization_mode().unwrap();
    move_off_zero(&mut i, &table);
    // The paper's format puts the anchors at the default depth: only the other parameters.
    let parameters = indices(&table, |v| {
        v.causality == Causality::Parameter
            && v.kind == VarType::Real
            && v.binding != Binding::Depth
    });
    check_derivatives(
        "three_bodies parameters",
        &mut i,
        &table,
        &parameters,
        depth,
    );
}

/// Steps with moved bodies give `msqs solve --pose ID=...`'s loads and tensions; a serialized
/// state restores every body's pose bit for bit; a body that cannot be placed stops the run
/// with the last good solution kept.
#[test]
fn several_bodies_step_as_msqs_solve() {
    let (mut i, table, _) = instance(&THREE_BODIES);
    initialize(&mut i);
    let index = |name: &str| table.iter().position(|v| v.name == name).unwrap();
    let poses: [(&str, &str, [f64; 6]); 2] = [
        ("platform[1]", "1", [-3.0, 0.0, 0.0, 0.0, 1.0, 0.0]),
        ("platform.east", "east", [2.0, 1.0, 0.5, 0.5, 0.0, 5.0]),
    ];
    for (prefix, _, q) in &poses {
        for (d, name) in POSE_DOFS.iter().enumerate() {
            let value = if d < 3 { q[d] } else { q[d].to_radians() };
            set(&mut i, index(&format!("{prefix}.{name}")), value);
        }
    }
    assert_eq!(i.do_step(0.0, 1.0).unwrap(), Status::Ok);
    let path = format!(
        "{}/tests/data/decks/three_bodies.map",
        env!("CARGO_MANIFEST_DIR")
    );
    let pose_args: Vec<String> = poses
        .iter()
        .map(|(_, id, q)| {
            format!(
                "{id}={}",
                q.iter()
                    .map(|x| format!("{x:?}"))
                    .collect::<Vec<_>>()
                    .join(",")
            )
        })
        .collect();
    let mut args = vec!["solve", path.as_str(), "--json"];
    for a in &pose_args {
        args.extend(["--pose", a.as_str()]);
    }
    let (code, out, err) = crate::cli::msqs(&args);
    assert_eq!(code, 0, "{err}");
    let cli: serde_json::Value = serde_json::from_str(&out).unwrap();
    let scale = cli["elements"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["T_fair"].as_f64().unwrap())
        .fold(0.0, f64::max);
    for (b, prefix) in ["platform[1]", "platform[2]", "platform.east"]
        .iter()
        .enumerate()
    {
        for (d, name) in LOAD_DOFS.iter().enumerate() {
            let fmu = get(&mut i, index(&format!("{prefix}.{name}")));
            let want = cli["bodies"][b]["load"][d].as_f64().unwrap();
            let floor = if d < 3 {
                1e-9 * scale
            } else {
                1e-9 * scale * 1200.0
            };
            assert!(
                (fmu - want).abs() <= 1e-9 * want.abs() + floor,
                "{prefix}.{name}: FMU {fmu} vs msqs solve {want}"
            );
        }
    }
    for e in cli["elements"].as_array().unwrap() {
        let name = format!("line[{}].T_fair", e["id"]);
        let (fmu, want) = (get(&mut i, index(&name)), e["T_fair"].as_f64().unwrap());
        assert!((fmu - want).abs() <= 1e-9 * want + 1e-9 * scale, "{name}");
    }

    // A state with the bodies moved restores bit for bit, also into another instance.
    let outputs = indices(&table, |v| v.is_continuous_output());
    let before = read(&mut i, &outputs);
    let bytes = state::serialize(&i.snapshot());
    let (mut other, _, _) = instance(&THREE_BODIES);
    other
        .restore(&state::deserialize(&bytes, other.guid().to_string().as_str()).unwrap())
        .unwrap();
    assert_eq!(read(&mut other, &outputs), before);

    // Body east below the seabed: stop, the last good solution kept, solver.ok false.
    let t_fair = index("line[5].T_fair");
    let good = get(&mut i, t_fair);
    set(&mut i, index("platform.east.z"), -400.0);
    let f = i.do_step(1.0, 1.0).unwrap_err();
    assert_eq!(f.status, Status::Discard, "{}", f.message);
    assert!(i.terminated());
    assert_eq!(get(&mut i, t_fair), good);
    assert!(!ok(&mut i, &table));
    let saved = state::serialize(&i.snapshot());
    set(&mut i, index("platform.east.z"), 0.5);
    assert_eq!(i.do_step(1.0, 1.0).unwrap(), Status::Ok);
    assert!(ok(&mut i, &table));
    let back = get(&mut i, t_fair);
    assert!((back - good).abs() <= 1e-9 * good, "{back} vs {good}");
    // The failed state restores as it was saved: its inputs unsolvable (a read says so once,
    // with a Warning), the good outputs kept.
    i.restore(&state::deserialize(&saved, i.guid().to_string().as_str()).unwrap())
        .unwrap();
    let mut out = [0.0];
    assert_eq!(
        i.get_real(&[vr(t_fair)], &mut out).unwrap(),
        Status::Warning
    );
    assert_eq!(out[0], good);
    assert!(!ok(&mut i, &table));
}
