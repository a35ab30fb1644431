//! deck -> modelDescription.xml + resources/ + binaries/linux64/msqs.so -> NAME.fmu.
//!
//! The variable table comes from `msqs::fmi::variables`, the same function the FMU binary runs
//! at fmi2Instantiate, and the GUID hashes the deck, the build options and that table.

pub mod library;

use std::io::Write;
use std::path::{Path, PathBuf};

use model_description as md;
use msqs::fmi::instance::build_system;
use msqs::fmi::structure;
use msqs::fmi::variables::{self, BuildOptions, Causality, InputMode, VarType, Variability, UNITS};

/// One row of the variable table as a ScalarVariable: causality, variability, start and bounds
/// as the table has them (the runtime checks the same values).
fn scalar_variable(v: &variables::Variable) -> md::ScalarVariable {
    let causality = match v.causality {
        Causality::Parameter => md::Causality::Parameter,
        Causality::Input => md::Causality::Input,
        Causality::Output => md::Causality::Output,
    };
    let variability = match v.variability {
        Variability::Fixed => md::Variability::Fixed,
        Variability::Tunable => md::Variability::Tunable,
        Variability::Discrete => md::Variability::Discrete,
        Variability::Continuous => md::Variability::Continuous,
    };
    let initial = match v.causality {
        Causality::Parameter => Some(md::Initial::Exact),
        Causality::Input => None,
        Causality::Output => Some(md::Initial::Calculated),
    };
    let kind = match v.kind {
        VarType::Real => md::VariableKind::Real {
            unit: (!v.unit.is_empty()).then(|| v.unit.to_string()),
            display_unit: v.display_unit().map(str::to_string),
            start: v.start,
        },
        VarType::Integer => md::VariableKind::Integer {
            start: v.start.map(|x| x as i32),
            min: v.min.map(|x| x as i32),
            max: v.max.map(|x| x as i32),
        },
        VarType::Boolean => md::VariableKind::Boolean {
            start: v.start.map(|x| x != 0.0),
        },
    };
    md::ScalarVariable {
        name: v.name.clone(),
        value_reference: v.value_reference,
        description: Some(v.description.clone()),
        causality,
        variability,
        initial,
        kind,
    }
}

/// Now as xs:dateTime in UTC (`2026-12-16T16:11:42Z`), or `SOURCE_DATE_EPOCH`'s time when that
/// is set (reproducible builds).
fn generation_date_and_time() -> String {
    let seconds = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs())
        });
    let (days, rest) = (seconds / 86_400, seconds % 86_400);
    let (year, month, day) = msqs::utc::civil_date(days as i64);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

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
    let model_variables: Vec<md::ScalarVariable> = table.iter().map(scalar_variable).collect();
    // ModelStructure: 1-based indices into ModelVariables, from the node graph.
    let one_based = |list: &[usize]| list.iter().map(|&i| i as u32 + 1).collect::<Vec<_>>();
    let dependencies = structure::dependencies(&system, options.input_mode, &table);
    let outputs: Vec<md::Unknown> = dependencies
        .iter()
        .map(|d| md::Unknown {
            index: d.output as u32 + 1,
            dependencies: Some(one_based(&d.inputs)),
        })
        .collect();
    let initial_unknowns: Vec<md::Unknown> = dependencies
        .iter()
        .map(|d| {
            let mut known = d.inputs.clone();
            known.extend(&d.parameters);
            known.sort_unstable();
            md::Unknown {
                index: d.output as u32 + 1,
                dependencies: Some(one_based(&known)),
            }
        })
        .collect();
    let unit_definitions = UNITS
        .iter()
        .map(|u| {
            let [kg, m, s, rad] = u.exponents;
            md::Unit {
                name: u.name.to_string(),
                base_unit: Some(md::BaseUnit {
                    kg,
                    m,
                    s,
                    rad,
                    ..md::BaseUnit::default()
                }),
                display_units: u
                    .display
                    .iter()
                    .map(|&(name, factor)| md::DisplayUnit {
                        name: name.to_string(),
                        factor,
                        offset: 0.0,
                    })
                    .collect(),
            }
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
            "msqs quasi-static mooring ({} nodes, {} elements), {} inputs{}",
            system.nodes.len(),
            system.elements.len(),
            options.input_mode.name(),
            match (options.input_mode, system.bodies.len()) {
                (InputMode::Pose, n) if n > 1 => format!(" of {n} bodies"),
                _ => String::new(),
            }
        )),
        author: Some("msqs developers".to_string()),
        version: Some(env!("CARGO_PKG_VERSION").to_string()),
        generation_tool: Some(format!("msqs fmu-build {}", env!("CARGO_PKG_VERSION"))),
        generation_date_and_time: Some(generation_date_and_time()),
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
            outputs,
            initial_unknowns,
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
