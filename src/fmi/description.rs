//! The FMU's modelDescription.xml, from the variable table ([`super::variables`]: the same
//! function the FMU's library runs at fmi2Instantiate) and the node graph
//! ([`super::structure`]). `msqs fmu` writes it into the FMU with `fmu_build::package`.

use model_description as md;

use super::instance::{build_system_reporting, DECK_WARNING_CATEGORY};
use super::structure;
use super::variables::{self, Binding, BuildOptions, Causality, InputMode, VarType, UNITS};

/// `msqs VERSION (COMMIT)`: the generationTool of every FMU this build writes.
pub fn generation_tool() -> String {
    format!(
        "msqs {} ({})",
        env!("CARGO_PKG_VERSION"),
        env!("MSQS_COMMIT")
    )
}

/// One row of the variable table as a ScalarVariable.
fn scalar_variable(v: &variables::Variable) -> md::ScalarVariable {
    let (causality, variability, initial) = match (v.causality, v.binding) {
        // What a failed step returns may change between steps.
        (Causality::Parameter, Binding::OnFailure) => (
            md::Causality::Parameter,
            md::Variability::Tunable,
            Some(md::Initial::Exact),
        ),
        (Causality::Parameter, _) => (
            md::Causality::Parameter,
            md::Variability::Fixed,
            Some(md::Initial::Exact),
        ),
        (Causality::Input, _) => (md::Causality::Input, md::Variability::Continuous, None),
        (Causality::Output, _) => (
            md::Causality::Output,
            if v.is_continuous_output() {
                md::Variability::Continuous
            } else {
                md::Variability::Discrete
            },
            Some(md::Initial::Calculated),
        ),
    };
    let kind = match v.kind {
        VarType::Real => md::VariableKind::Real {
            unit: (!v.unit.is_empty()).then(|| v.unit.to_string()),
            display_unit: v.display_unit().map(str::to_string),
            start: v.start,
        },
        VarType::Integer => md::VariableKind::Integer {
            start: v.start.map(|x| x as i32),
            min: (v.binding == Binding::OnFailure).then_some(1),
            max: (v.binding == Binding::OnFailure).then_some(2),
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
    let (year, month, day) = crate::utc::civil_date(days as i64);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

/// The FMU's modelIdentifier: the binary is binaries/linux64/msqs.so.
pub const MODEL_IDENTIFIER: &str = "msqs";

/// The modelDescription of `deck_text` built with `options` (`options.library`: the digest of
/// the library that goes into the FMU, part of the GUID), and the deck's warnings, as
/// fmi2Instantiate logs them.
pub fn model_description(
    deck_text: &str,
    options: &BuildOptions,
    model_name: &str,
) -> Result<(md::ModelDescription, Vec<String>), String> {
    let parsed = crate::deck::parse(deck_text).map_err(|e| e.to_string())?;
    let mut warnings: Vec<String> = parsed.warnings.iter().map(|w| w.to_string()).collect();
    let system = build_system_reporting(&parsed.deck, options, &mut warnings)?;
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
        (
            DECK_WARNING_CATEGORY,
            "The deck's warnings (at fmi2Instantiate, status fmi2OK)",
        ),
        ("logInfo", "Information (with debug logging on)"),
    ]
    .iter()
    .map(|(name, description)| md::LogCategory {
        name: name.to_string(),
        description: Some(description.to_string()),
    })
    .collect();
    let description = md::ModelDescription {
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
        generation_tool: Some(generation_tool()),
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
    };
    Ok((description, warnings))
}
