//! The OC3 Hywind FMU, written by `msqs fmu` (the release binary) into a temporary directory,
//! loaded by an independent FMI 2.0 importer (the `fmi` crate: it unzips the FMU, parses
//! modelDescription.xml with its own schema, dlopens binaries/linux64/msqs.so and calls the C
//! ABI), and driven through instantiate (co-simulation) .. free. The outputs after one step at
//! 10 m surge must match msqs's own solver, run directly on the same deck, to 1e-12.
//!
//! Needs `cargo` on PATH: `cargo build --release --bin msqs` makes sure the binary is current.

mod common;

use std::path::{Path, PathBuf};

use common::{msqs_fmu, packaged_options, workspace};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::fmi2::schema::Fmi2ModelDescription;
use fmi::traits::FmiImport;

use msqs::body::body_loads;
use msqs::equilibrium::{Equilibrium, Solution};
use msqs::fmi::instance::build_system;
use msqs::fmi::variables::{BuildOptions, InputMode};
use msqs::model::System;

const DECK: &str = "OC3Hywind_MAP.dat";
const SURGE: f64 = 10.0;
const TOLERANCE: f64 = 1e-12;

fn deck_text() -> String {
    let path = workspace().join("tests/data/decks").join(DECK);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// OpenFAST's OC3 environment: depth 320 m, g 9.80665, rho 1025 (the default).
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

/// Writes the FMU into `directory` with `msqs fmu`.
fn build_fmu(directory: &Path, input_mode: InputMode) -> PathBuf {
    let fmu = directory.join(format!("oc3_{}.fmu", input_mode.name()));
    let mode = input_mode.name();
    msqs_fmu(
        DECK,
        &["--inputs", mode, "--depth", "320", "--g", "9.80665"],
        &fmu,
    );
    fmu
}

fn vr(description: &Fmi2ModelDescription, name: &str) -> u32 {
    description
        .model_variable_by_name(name)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"))
        .value_reference
}

/// What msqs computes directly, in the FMU's order of calls: a solve at the start values
/// (fmi2ExitInitializationMode), then one at `SURGE` m surge warm-started from it (fmi2DoStep).
struct Direct {
    system: System,
    solution: Solution,
}

fn direct(input_mode: InputMode) -> Direct {
    let parsed = msqs::deck::parse(&deck_text()).expect("deck");
    let system = build_system(&parsed.deck, &options(input_mode)).expect("system");
    let mut equilibrium = Equilibrium::new(system.clone());
    equilibrium.solve().expect("solve at the start values");
    for v in system.vessel_nodes() {
        let mut p = system.nodes[v].position;
        // Pose mode: reference point (0, 0, 0), pose (10, 0, 0, 0, 0, 0): t + R p with R = I.
        // Nodes mode: every vessel node moved by 10 m in x. Both are the same positions.
        p[0] += SURGE;
        equilibrium.set_position(v, p).expect("finite position");
    }
    let solution = equilibrium.solve().expect("solve at 10 m surge");
    Direct { system, solution }
}

fn assert_close(name: &str, fmu: f64, direct: f64, scale: f64) {
    let error = (fmu - direct).abs();
    let allowed = TOLERANCE * direct.abs().max(scale);
    assert!(
        error <= allowed,
        "{name}: FMU {fmu:e}, msqs {direct:e}, |difference| {error:e} > {allowed:e}"
    );
}

fn run(input_mode: InputMode) {
    let directory = tempfile::tempdir().expect("temporary directory");
    let fmu = build_fmu(directory.path(), input_mode);
    let import: Fmi2Import = fmi::import::from_path(&fmu).expect("fmi crate imports the FMU");
    let description = import.model_description();
    assert_eq!(description.fmi_version, "2.0");
    let co_simulation = description
        .co_simulation
        .as_ref()
        .expect("a co-simulation FMU");
    assert_eq!(
        co_simulation.model_identifier,
        msqs::fmi::description::MODEL_IDENTIFIER
    );

    let d = direct(input_mode);
    let system = &d.system;
    let vessels = system.vessel_nodes();
    assert_eq!(vessels.len(), 3, "OC3: three fairleads");
    assert_eq!(system.elements.len(), 3, "OC3: three lines");

    // The inputs that make 10 m surge, and the values they are set to.
    let (input_vrs, input_values): (Vec<u32>, Vec<f64>) = match input_mode {
        InputMode::Pose => (vec![vr(description, "platform.x")], vec![SURGE]),
        InputMode::Nodes => vessels
            .iter()
            .map(|&v| {
                let node = &system.nodes[v];
                (
                    vr(description, &format!("vessel[{}].x", node.id)),
                    node.position[0] + SURGE,
                )
            })
            .unzip(),
    };

    // Expected outputs: (name, value, scale for near-zero components).
    let forces = d.solution.line_forces(system);
    let force_scale = vessels
        .iter()
        .flat_map(|&v| forces[v])
        .fold(0.0_f64, |m, f| m.max(f.abs()));
    let mut expected: Vec<(String, f64, f64)> = Vec::new();
    for (e, state) in system.elements.iter().zip(&d.solution.elements) {
        let x = &state.solution;
        for (quantity, value) in [
            ("H", x.H),
            ("V", x.V),
            ("T_fair", x.fairlead_tension()),
            ("T_anch", x.anchor_tension()),
        ] {
            expected.push((format!("line[{}].{quantity}", e.id), value, force_scale));
        }
    }
    for &v in &vessels {
        for (axis, a) in ["Fx", "Fy", "Fz"].iter().enumerate() {
            expected.push((
                format!("vessel[{}].{a}", system.nodes[v].id),
                forces[v][axis],
                force_scale,
            ));
        }
    }
    if input_mode == InputMode::Pose {
        let load = body_loads(&d.solution, system, &[[SURGE, 0.0, 0.0]])[0];
        let moment_scale = load[3..].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for (dof, name) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().enumerate() {
            let scale = if dof < 3 { force_scale } else { moment_scale };
            expected.push((format!("platform.{name}"), load[dof], scale));
        }
    }
    let output_vrs: Vec<u32> = expected
        .iter()
        .map(|(n, _, _)| vr(description, n))
        .collect();

    let mut instance = import
        .instantiate_cs("oc3", false, true)
        .expect("fmi2Instantiate (co-simulation)");
    assert_eq!(instance.get_version(), "2.0");
    instance
        .setup_experiment(None, 0.0, Some(10.0))
        .expect("fmi2SetupExperiment");
    instance
        .enter_initialization_mode()
        .expect("fmi2EnterInitializationMode");
    instance
        .exit_initialization_mode()
        .expect("fmi2ExitInitializationMode");
    instance
        .set_real(&input_vrs, &input_values)
        .expect("fmi2SetReal");
    instance.do_step(0.0, 0.1, true).expect("fmi2DoStep");
    let mut values = vec![f64::NAN; output_vrs.len()];
    instance
        .get_real(&output_vrs, &mut values)
        .expect("fmi2GetReal");

    for ((name, want, scale), got) in expected.iter().zip(&values) {
        assert_close(name, *got, *want, *scale);
    }
    // The surge pulls the platform back (-x) and line 1's tension is far from zero.
    let h = values[0];
    assert!(h > 1e5, "line[1].H = {h}");
    let fx = expected
        .iter()
        .zip(&values)
        .filter(|((n, _, _), _)| n.starts_with("vessel[") && n.ends_with(".Fx"))
        .map(|(_, v)| v)
        .sum::<f64>();
    assert!(
        fx < -1e4,
        "total surge load {fx} should restore the platform"
    );

    instance.terminate().expect("fmi2Terminate");
    // Outputs stay readable after fmi2Terminate and unchanged.
    let mut after = vec![f64::NAN; output_vrs.len()];
    instance
        .get_real(&output_vrs, &mut after)
        .expect("fmi2GetReal after fmi2Terminate");
    assert_eq!(after, values);
    // fmi2FreeInstance: the fmi crate calls it when the instance is dropped.
    drop(instance);
}

#[test]
fn oc3_pose_inputs_through_the_fmi_crate() {
    run(InputMode::Pose);
}

#[test]
fn oc3_nodes_inputs_through_the_fmi_crate() {
    run(InputMode::Nodes);
}

/// The model description the fmi crate parsed lists the same variables, value references and
/// causalities as msqs's own table.
#[test]
fn fmi_crate_reads_the_variable_table() {
    let directory = tempfile::tempdir().expect("temporary directory");
    let fmu = build_fmu(directory.path(), InputMode::Pose);
    let import: Fmi2Import = fmi::import::from_path(&fmu).expect("import");
    let parsed = msqs::deck::parse(&deck_text()).expect("deck");
    let options = packaged_options(&fmu);
    assert_eq!(
        options,
        BuildOptions {
            library: options.library.clone(),
            ..self::options(InputMode::Pose)
        }
    );
    assert!(options.library.starts_with("fnv1a64-"), "{options:?}");
    let system = build_system(&parsed.deck, &options).expect("system");
    let table = msqs::fmi::variables::variables(&system, &options);
    let description = import.model_description();
    let variables: Vec<_> = description.get_model_variables().collect();
    assert_eq!(variables.len(), table.len());
    for (v, t) in variables.iter().zip(&table) {
        assert_eq!(v.name, t.name);
        assert_eq!(v.value_reference, t.value_reference, "{}", t.name);
    }
    assert_eq!(
        description.guid,
        msqs::fmi::variables::guid(&deck_text(), &options, &table)
    );
}
