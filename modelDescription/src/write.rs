//! `ModelDescription` -> XML text.

use std::io;

use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;

use crate::{format_f64, ModelDescription, ScalarVariable, Unit, Unknown, VariableKind};

type W = Writer<Vec<u8>>;

fn b(v: bool) -> &'static str {
    if v {
        "true"
    } else {
        "false"
    }
}

/// Attribute list builder: owned `(name, value)` pairs, optional ones
/// skipped. Values are escaped by quick-xml when written.
#[derive(Default)]
struct Attrs(Vec<(&'static str, String)>);

impl Attrs {
    fn req(mut self, key: &'static str, value: impl Into<String>) -> Self {
        self.0.push((key, value.into()));
        self
    }

    fn opt<T: AsRef<str>>(self, key: &'static str, value: Option<T>) -> Self {
        match value {
            Some(v) => self.req(key, v.as_ref()),
            None => self,
        }
    }

    fn opt_f64(self, key: &'static str, value: Option<f64>) -> Self {
        self.opt(key, value.map(format_f64))
    }

    fn pairs(&self) -> impl Iterator<Item = (&str, &str)> {
        self.0.iter().map(|(k, v)| (*k, v.as_str()))
    }
}

/// `attrs` with `factor` when it is not 1 and `offset` when it is not 0.
/// Bit comparisons, so that -0.0 (and NaN) are written, not dropped.
fn factor_offset(mut attrs: Attrs, factor: f64, offset: f64) -> Attrs {
    if factor.to_bits() != 1.0f64.to_bits() {
        attrs = attrs.req("factor", format_f64(factor));
    }
    if offset.to_bits() != 0.0f64.to_bits() {
        attrs = attrs.req("offset", format_f64(offset));
    }
    attrs
}

fn empty(w: &mut W, name: &str, attrs: Attrs) -> io::Result<()> {
    w.create_element(name)
        .with_attributes(attrs.pairs())
        .write_empty()?;
    Ok(())
}

fn parent<F>(w: &mut W, name: &str, attrs: Attrs, inner: F) -> io::Result<()>
where
    F: FnOnce(&mut W) -> io::Result<()>,
{
    w.create_element(name)
        .with_attributes(attrs.pairs())
        .write_inner_content(inner)?;
    Ok(())
}

pub(crate) fn to_xml(md: &ModelDescription) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    write_document(&mut w, md).expect("writing XML into a Vec cannot fail");
    let mut text = String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8 from &str");
    text.push('\n');
    text
}

fn write_document(w: &mut W, md: &ModelDescription) -> io::Result<()> {
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let attrs = Attrs::default()
        .req("fmiVersion", md.fmi_version.as_str())
        .req("modelName", md.model_name.as_str())
        .req("guid", md.guid.as_str())
        .opt("description", md.description.as_ref())
        .opt("author", md.author.as_ref())
        .opt("version", md.version.as_ref())
        .opt("generationTool", md.generation_tool.as_ref())
        .opt(
            "generationDateAndTime",
            md.generation_date_and_time.as_ref(),
        )
        .opt(
            "variableNamingConvention",
            md.variable_naming_convention.as_ref(),
        )
        .opt(
            "numberOfEventIndicators",
            md.number_of_event_indicators.map(|n| n.to_string()),
        );
    parent(w, "fmiModelDescription", attrs, |w| {
        write_co_simulation(w, md)?;
        if !md.unit_definitions.is_empty() {
            parent(w, "UnitDefinitions", Attrs::default(), |w| {
                md.unit_definitions
                    .iter()
                    .try_for_each(|u| write_unit(w, u))
            })?;
        }
        if !md.log_categories.is_empty() {
            parent(w, "LogCategories", Attrs::default(), |w| {
                md.log_categories.iter().try_for_each(|c| {
                    let attrs = Attrs::default()
                        .req("name", c.name.as_str())
                        .opt("description", c.description.as_ref());
                    empty(w, "Category", attrs)
                })
            })?;
        }
        if let Some(de) = &md.default_experiment {
            let attrs = Attrs::default()
                .opt_f64("startTime", de.start_time)
                .opt_f64("stopTime", de.stop_time)
                .opt_f64("tolerance", de.tolerance)
                .opt_f64("stepSize", de.step_size);
            empty(w, "DefaultExperiment", attrs)?;
        }
        if md.model_variables.is_empty() {
            empty(w, "ModelVariables", Attrs::default())?;
        } else {
            parent(w, "ModelVariables", Attrs::default(), |w| {
                md.model_variables
                    .iter()
                    .try_for_each(|v| write_variable(w, v))
            })?;
        }
        write_model_structure(w, md)
    })
}

fn write_co_simulation(w: &mut W, md: &ModelDescription) -> io::Result<()> {
    let cs = &md.co_simulation;
    let attrs = Attrs::default()
        .req("modelIdentifier", cs.model_identifier.as_str())
        .req("needsExecutionTool", b(cs.needs_execution_tool))
        .req(
            "canHandleVariableCommunicationStepSize",
            b(cs.can_handle_variable_communication_step_size),
        )
        .req("canInterpolateInputs", b(cs.can_interpolate_inputs))
        .req(
            "maxOutputDerivativeOrder",
            cs.max_output_derivative_order.to_string(),
        )
        .req("canRunAsynchronuously", b(cs.can_run_asynchronuously))
        .req(
            "canBeInstantiatedOnlyOncePerProcess",
            b(cs.can_be_instantiated_only_once_per_process),
        )
        .req(
            "canNotUseMemoryManagementFunctions",
            b(cs.can_not_use_memory_management_functions),
        )
        .req("canGetAndSetFMUstate", b(cs.can_get_and_set_fmu_state))
        .req("canSerializeFMUstate", b(cs.can_serialize_fmu_state))
        .req(
            "providesDirectionalDerivative",
            b(cs.provides_directional_derivative),
        );
    empty(w, "CoSimulation", attrs)
}

fn write_unit(w: &mut W, unit: &Unit) -> io::Result<()> {
    let attrs = Attrs::default().req("name", unit.name.as_str());
    if unit.base_unit.is_none() && unit.display_units.is_empty() {
        return empty(w, "Unit", attrs);
    }
    parent(w, "Unit", attrs, |w| {
        if let Some(bu) = &unit.base_unit {
            let mut attrs = Attrs::default();
            for (key, exp) in [
                ("kg", bu.kg),
                ("m", bu.m),
                ("s", bu.s),
                ("A", bu.a),
                ("K", bu.k),
                ("mol", bu.mol),
                ("cd", bu.cd),
                ("rad", bu.rad),
            ] {
                if exp != 0 {
                    attrs = attrs.req(key, exp.to_string());
                }
            }
            empty(w, "BaseUnit", factor_offset(attrs, bu.factor, bu.offset))?;
        }
        unit.display_units.iter().try_for_each(|du| {
            let attrs = Attrs::default().req("name", du.name.as_str());
            empty(w, "DisplayUnit", factor_offset(attrs, du.factor, du.offset))
        })
    })
}

fn write_variable(w: &mut W, v: &ScalarVariable) -> io::Result<()> {
    let attrs = Attrs::default()
        .req("name", v.name.as_str())
        .req("valueReference", v.value_reference.to_string())
        .opt("description", v.description.as_ref())
        .req("causality", v.causality.as_str())
        .req("variability", v.variability.as_str())
        .opt("initial", v.initial.map(|i| i.as_str()));
    parent(w, "ScalarVariable", attrs, |w| {
        let attrs = match &v.kind {
            // The order of fmi2ScalarVariable.xsd: declaredType quantity unit
            // displayUnit relativeQuantity min max nominal unbounded start ...
            VariableKind::Real {
                unit,
                display_unit,
                start,
            } => Attrs::default()
                .opt("unit", unit.as_ref())
                .opt("displayUnit", display_unit.as_ref())
                .opt_f64("start", *start),
            // declaredType quantity min max start.
            VariableKind::Integer { start, min, max } => Attrs::default()
                .opt("min", min.map(|x| x.to_string()))
                .opt("max", max.map(|x| x.to_string()))
                .opt("start", start.map(|x| x.to_string())),
            VariableKind::Boolean { start } => Attrs::default().opt("start", start.map(b)),
            VariableKind::String { start } => Attrs::default().opt("start", start.as_ref()),
        };
        empty(w, v.kind.type_name(), attrs)
    })
}

fn write_unknowns(w: &mut W, name: &str, unknowns: &[Unknown]) -> io::Result<()> {
    if unknowns.is_empty() {
        // The XSD requires at least one Unknown: omit the element instead.
        return Ok(());
    }
    parent(w, name, Attrs::default(), |w| {
        unknowns.iter().try_for_each(|u| {
            let deps = u.dependencies.as_ref().map(|d| {
                d.iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            });
            let attrs = Attrs::default()
                .req("index", u.index.to_string())
                .opt("dependencies", deps);
            empty(w, "Unknown", attrs)
        })
    })
}

fn write_model_structure(w: &mut W, md: &ModelDescription) -> io::Result<()> {
    let ms = &md.model_structure;
    if ms.outputs.is_empty() && ms.initial_unknowns.is_empty() {
        return empty(w, "ModelStructure", Attrs::default());
    }
    parent(w, "ModelStructure", Attrs::default(), |w| {
        write_unknowns(w, "Outputs", &ms.outputs)?;
        write_unknowns(w, "InitialUnknowns", &ms.initial_unknowns)
    })
}
