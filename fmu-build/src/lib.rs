//! deck -> modelDescription.xml + resources/ + binaries/linux64/msqs.so -> NAME.fmu.
//!
//! The variable table comes from `msqs::fmi::variables`, the same function the FMU binary runs
//! at fmi2Instantiate, and the GUID hashes the deck, the build options and that table.

pub mod library;

use std::io::Write;
use std::path::{Path, PathBuf};

use model_description as md;
use msqs::fmi::instance::build_system;
use msqs::fmi::variables::{self, BuildOptions, Causality, InputMode, UNITS};

/// The FMU's modelIdentifier: the binary is binaries/linux64/msqs.so.
pub const MODEL_IDENTIFIER: &str = "msqs";

/// The modelDescription of `deck_text` built with `options`.
pub fn model_description(
    deck_text: &str,
    options: &BuildOptions,
    model_name: &str,
) -> Result<md::ModelDescription, String> {
    let parsed = msqs::deck::parse(deck_text).map_err(|e| e.to_string())?;
    let system = build_system(&parsed.deck, options)?;
    if system.vessel_nodes().is_empty() {
        return Err(
            "the deck has no Vessel nodes: an FMU needs vessel positions as inputs".to_string(),
        );
    }
    let table = variables::variables(&system, options);
    let guid = variables::guid(deck_text, options, &table);
    let model_variables: Vec<md::ScalarVariable> = table
        .iter()
        .map(|v| {
            let (causality, variability, initial) = match v.causality {
                Causality::Parameter => (
                    md::Causality::Parameter,
                    md::Variability::Fixed,
                    Some(md::Initial::Exact),
                ),
                Causality::Input => (md::Causality::Input, md::Variability::Continuous, None),
                Causality::Output => (
                    md::Causality::Output,
                    md::Variability::Continuous,
                    Some(md::Initial::Calculated),
                ),
            };
            md::ScalarVariable {
                name: v.name.clone(),
                value_reference: v.value_reference,
                description: Some(v.description.clone()),
                causality,
                variability,
                initial,
                kind: md::VariableKind::Real {
                    unit: Some(v.unit.to_string()),
                    start: v.start,
                },
            }
        })
        .collect();
    // 1-based indices into ModelVariables.
    let index = |causality: Causality| -> Vec<u32> {
        table
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == causality)
            .map(|(i, _)| i as u32 + 1)
            .collect()
    };
    let inputs = index(Causality::Input);
    let outputs: Vec<md::Unknown> = index(Causality::Output)
        .into_iter()
        .map(|i| md::Unknown {
            index: i,
            dependencies: Some(inputs.clone()),
        })
        .collect();
    let unit_definitions = UNITS
        .iter()
        .map(|(name, [kg, m, s, rad])| md::Unit {
            name: name.to_string(),
            base_unit: Some(md::BaseUnit {
                kg: *kg,
                m: *m,
                s: *s,
                rad: *rad,
                ..md::BaseUnit::default()
            }),
        })
        .collect();
    let log_categories = [
        (
            "logStatusError",
            "Errors: bad arguments, calls in the wrong state",
        ),
        (
            "logStatusDiscard",
            "Discarded steps: the mooring could not be solved",
        ),
        ("logStatusWarning", "Warnings"),
        ("logInfo", "Information (with debug logging on)"),
    ]
    .iter()
    .map(|(name, description)| md::LogCategory {
        name: name.to_string(),
        description: Some(description.to_string()),
    })
    .collect();
    Ok(md::ModelDescription {
        model_name: model_name.to_string(),
        guid,
        description: Some(format!(
            "msqs quasi-static mooring ({} nodes, {} elements), {} inputs",
            system.nodes.len(),
            system.elements.len(),
            options.input_mode.name()
        )),
        generation_tool: Some(format!("msqs fmu-build {}", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: Some("structured".to_string()),
        number_of_event_indicators: Some(0),
        co_simulation: md::CoSimulation {
            model_identifier: MODEL_IDENTIFIER.to_string(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: true,
        },
        unit_definitions,
        log_categories,
        default_experiment: Some(md::DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(10.0),
            tolerance: None,
            step_size: Some(0.1),
        }),
        model_variables,
        model_structure: md::ModelStructure {
            initial_unknowns: outputs.clone(),
            outputs,
        },
        ..md::ModelDescription::default()
    })
}

/// Builds the FMU's library with the default toolchain (zig for glibc 2.17 if found, else the
/// host's: see [`library`]), says on stderr which one it used, and returns its path.
pub fn build_library(workspace: &Path) -> Result<PathBuf, String> {
    library::build(workspace, library::Toolchain::Auto).map(|l| l.path)
}

/// Writes NAME.fmu: modelDescription.xml, binaries/linux64/msqs.so, resources/<deck> and
/// resources/build.txt (zip entry names use '/').
pub fn package(
    output: &Path,
    description: &md::ModelDescription,
    library: &Path,
    deck_text: &str,
    options: &BuildOptions,
) -> Result<(), String> {
    let binary =
        std::fs::read(library).map_err(|e| format!("cannot read {}: {e}", library.display()))?;
    let file = std::fs::File::create(output)
        .map_err(|e| format!("cannot create {}: {e}", output.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let executable = deflated.unix_permissions(0o755);
    let xml = description.to_xml();
    let build = options.to_text();
    let entries: [(String, &[u8], zip::write::SimpleFileOptions); 4] = [
        ("modelDescription.xml".to_string(), xml.as_bytes(), deflated),
        (
            format!("binaries/linux64/{MODEL_IDENTIFIER}.so"),
            &binary,
            executable,
        ),
        (
            format!("resources/{}", options.deck_file),
            deck_text.as_bytes(),
            deflated,
        ),
        (
            format!("resources/{}", msqs::fmi::variables::BUILD_OPTIONS_FILE),
            build.as_bytes(),
            deflated,
        ),
    ];
    for (name, bytes, file_options) in entries {
        zip.start_file(name.clone(), file_options)
            .map_err(|e| format!("{}: {name}: {e}", output.display()))?;
        zip.write_all(bytes)
            .map_err(|e| format!("{}: {name}: {e}", output.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("{}: {e}", output.display()))?;
    Ok(())
}

/// Parses an input mode name for the CLI.
pub fn input_mode(text: &str) -> Result<InputMode, String> {
    InputMode::parse(text).ok_or_else(|| format!("--inputs must be nodes or pose, got {text}"))
}
