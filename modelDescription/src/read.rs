//! XML text -> `ModelDescription`.
//!
//! The document is first read into a small element tree (names, attributes
//! and byte offsets; text, comments and processing instructions dropped),
//! which is then mapped onto the model, ignoring what the model does not
//! cover.

use std::str::FromStr;

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, XmlVersion};

use crate::{
    parse_f64, BaseUnit, Causality, CoSimulation, DefaultExperiment, DisplayUnit, Initial,
    LogCategory, ModelDescription, ModelStructure, ParseError, ScalarVariable, Unit, Unknown,
    Variability, VariableKind,
};

/// One element of the document.
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
    /// Byte offset of the element's `<`.
    pos: usize,
}

fn err(message: impl Into<String>, position: usize) -> ParseError {
    ParseError {
        message: message.into(),
        position,
    }
}

fn node_from(e: &BytesStart<'_>, pos: usize) -> Result<Node, ParseError> {
    let name = e.name().as_ref().to_string();
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|x| err(format!("bad attribute in <{name}>: {x}"), pos))?;
        let value = a
            .normalized_value(XmlVersion::Explicit1_0)
            .map_err(|x| err(format!("bad attribute value in <{name}>: {x}"), pos))?;
        attrs.push((a.key.as_ref().to_string(), value.into_owned()));
    }
    Ok(Node {
        name,
        attrs,
        children: Vec::new(),
        pos,
    })
}

/// Parses `text` into its root element.
fn parse_tree(text: &str) -> Result<Node, ParseError> {
    let mut reader = Reader::from_str(text);
    reader.config_mut().trim_text(true);
    let mut stack: Vec<Node> = Vec::new();
    let mut root: Option<Node> = None;
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader
            .read_event()
            .map_err(|e| err(format!("XML error: {e}"), reader.error_position() as usize))?;
        // The event starts at the first '<' after what was read before.
        let pos = text[before..].find('<').map_or(before, |i| before + i);
        match event {
            Event::Start(_) | Event::Empty(_) if root.is_some() => {
                return Err(err("more than one root element", pos));
            }
            Event::Start(e) => stack.push(node_from(&e, pos)?),
            Event::Empty(e) => {
                let node = node_from(&e, pos)?;
                match stack.last_mut() {
                    Some(p) => p.children.push(node),
                    None => root = Some(node),
                }
            }
            Event::End(_) => {
                // quick-xml checks that the end tag matches the open one.
                let node = stack
                    .pop()
                    .ok_or_else(|| err("end tag without start tag", pos))?;
                match stack.last_mut() {
                    Some(p) => p.children.push(node),
                    None => root = Some(node),
                }
            }
            Event::Text(t) if stack.is_empty() && !t.as_ref().trim().is_empty() => {
                return Err(err("text outside the root element", pos));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(err(
            format!("unexpected end of document: <{}> is not closed", open.name),
            text.len(),
        ));
    }
    root.ok_or_else(|| err("no root element", text.len()))
}

impl Node {
    fn get(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn req(&self, key: &str) -> Result<&str, ParseError> {
        self.get(key).ok_or_else(|| {
            err(
                format!("<{}> lacks the required attribute {key}", self.name),
                self.pos,
            )
        })
    }

    fn bad(&self, key: &str, value: &str, what: &str) -> ParseError {
        err(
            format!(
                "attribute {key}=\"{value}\" of <{}> is not {what}",
                self.name
            ),
            self.pos,
        )
    }

    fn string(&self, key: &str) -> Option<String> {
        self.get(key).map(str::to_string)
    }

    fn parsed<T: FromStr>(&self, key: &str, what: &str) -> Result<Option<T>, ParseError> {
        self.get(key)
            .map(|v| v.trim().parse().map_err(|_| self.bad(key, v, what)))
            .transpose()
    }

    fn req_parsed<T: FromStr>(&self, key: &str, what: &str) -> Result<T, ParseError> {
        let v = self.req(key)?;
        v.trim().parse().map_err(|_| self.bad(key, v, what))
    }

    fn f64(&self, key: &str) -> Result<Option<f64>, ParseError> {
        self.get(key)
            .map(|v| parse_f64(v).ok_or_else(|| self.bad(key, v, "a number (xs:double)")))
            .transpose()
    }

    fn bool(&self, key: &str) -> Result<Option<bool>, ParseError> {
        self.get(key)
            .map(|v| match v.trim() {
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                _ => Err(self.bad(key, v, "a boolean (true or false)")),
            })
            .transpose()
    }

    fn flag(&self, key: &str) -> Result<bool, ParseError> {
        Ok(self.bool(key)?.unwrap_or(false))
    }

    fn enumerated<T>(
        &self,
        key: &str,
        parse: fn(&str) -> Option<T>,
        what: &str,
    ) -> Result<Option<T>, ParseError> {
        self.get(key)
            .map(|v| parse(v.trim()).ok_or_else(|| self.bad(key, v, what)))
            .transpose()
    }

    fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }

    fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    fn required_child(&self, name: &str) -> Result<&Node, ParseError> {
        self.child(name).ok_or_else(|| {
            err(
                format!("<{}> lacks the required element <{name}>", self.name),
                self.pos,
            )
        })
    }
}

pub(crate) fn from_xml(text: &str) -> Result<ModelDescription, ParseError> {
    let root = parse_tree(text)?;
    if root.name != "fmiModelDescription" {
        return Err(err(
            format!(
                "the root element is <{}>, not <fmiModelDescription>",
                root.name
            ),
            root.pos,
        ));
    }
    let cs = root.child("CoSimulation").ok_or_else(|| {
        err(
            "<fmiModelDescription> has no <CoSimulation>: only co-simulation FMUs are supported",
            root.pos,
        )
    })?;

    let co_simulation = CoSimulation {
        model_identifier: cs.req("modelIdentifier")?.to_string(),
        needs_execution_tool: cs.flag("needsExecutionTool")?,
        can_handle_variable_communication_step_size: cs
            .flag("canHandleVariableCommunicationStepSize")?,
        can_interpolate_inputs: cs.flag("canInterpolateInputs")?,
        max_output_derivative_order: cs
            .parsed("maxOutputDerivativeOrder", "an unsigned integer")?
            .unwrap_or(0),
        can_run_asynchronuously: cs.flag("canRunAsynchronuously")?,
        can_be_instantiated_only_once_per_process: cs
            .flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_not_use_memory_management_functions: cs.flag("canNotUseMemoryManagementFunctions")?,
        can_get_and_set_fmu_state: cs.flag("canGetAndSetFMUstate")?,
        can_serialize_fmu_state: cs.flag("canSerializeFMUstate")?,
        provides_directional_derivative: cs.flag("providesDirectionalDerivative")?,
    };

    let mut unit_definitions = Vec::new();
    if let Some(ud) = root.child("UnitDefinitions") {
        for u in ud.children_named("Unit") {
            unit_definitions.push(read_unit(u)?);
        }
    }

    let mut log_categories = Vec::new();
    if let Some(lc) = root.child("LogCategories") {
        for c in lc.children_named("Category") {
            log_categories.push(LogCategory {
                name: c.req("name")?.to_string(),
                description: c.string("description"),
            });
        }
    }

    let default_experiment = root
        .child("DefaultExperiment")
        .map(|de| -> Result<_, ParseError> {
            Ok(DefaultExperiment {
                start_time: de.f64("startTime")?,
                stop_time: de.f64("stopTime")?,
                tolerance: de.f64("tolerance")?,
                step_size: de.f64("stepSize")?,
            })
        })
        .transpose()?;

    let mut model_variables = Vec::new();
    for v in root
        .required_child("ModelVariables")?
        .children_named("ScalarVariable")
    {
        model_variables.push(read_variable(v)?);
    }

    let ms = root.required_child("ModelStructure")?;
    let read_list = |name: &str| -> Result<Vec<Unknown>, ParseError> {
        let mut list = Vec::new();
        if let Some(l) = ms.child(name) {
            for u in l.children_named("Unknown") {
                list.push(read_unknown(u)?);
            }
        }
        Ok(list)
    };
    let model_structure = ModelStructure {
        outputs: read_list("Outputs")?,
        initial_unknowns: read_list("InitialUnknowns")?,
    };

    Ok(ModelDescription {
        fmi_version: root.req("fmiVersion")?.to_string(),
        model_name: root.req("modelName")?.to_string(),
        guid: root.req("guid")?.to_string(),
        description: root.string("description"),
        author: root.string("author"),
        version: root.string("version"),
        generation_tool: root.string("generationTool"),
        generation_date_and_time: root.string("generationDateAndTime"),
        variable_naming_convention: root.string("variableNamingConvention"),
        number_of_event_indicators: root
            .parsed("numberOfEventIndicators", "an unsigned integer")?,
        co_simulation,
        unit_definitions,
        log_categories,
        default_experiment,
        model_variables,
        model_structure,
    })
}

fn read_unit(u: &Node) -> Result<Unit, ParseError> {
    let base_unit = u
        .child("BaseUnit")
        .map(|bu| -> Result<_, ParseError> {
            let exp = |key: &str| -> Result<i32, ParseError> {
                Ok(bu.parsed(key, "an integer")?.unwrap_or(0))
            };
            Ok(BaseUnit {
                kg: exp("kg")?,
                m: exp("m")?,
                s: exp("s")?,
                a: exp("A")?,
                k: exp("K")?,
                mol: exp("mol")?,
                cd: exp("cd")?,
                rad: exp("rad")?,
                factor: bu.f64("factor")?.unwrap_or(1.0),
                offset: bu.f64("offset")?.unwrap_or(0.0),
            })
        })
        .transpose()?;
    let display_units = u
        .children_named("DisplayUnit")
        .map(|du| -> Result<_, ParseError> {
            Ok(DisplayUnit {
                name: du.req("name")?.to_string(),
                factor: du.f64("factor")?.unwrap_or(1.0),
                offset: du.f64("offset")?.unwrap_or(0.0),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Unit {
        name: u.req("name")?.to_string(),
        base_unit,
        display_units,
    })
}

const TYPE_NAMES: [&str; 5] = ["Real", "Integer", "Boolean", "String", "Enumeration"];

fn read_variable(v: &Node) -> Result<ScalarVariable, ParseError> {
    let name = v.req("name")?.to_string();
    let mut types = v
        .children
        .iter()
        .filter(|c| TYPE_NAMES.contains(&c.name.as_str()));
    let t = types.next().ok_or_else(|| {
        err(
            format!(
                "variable \"{name}\" has no Real, Integer, Boolean, String or Enumeration element"
            ),
            v.pos,
        )
    })?;
    if let Some(extra) = types.next() {
        return Err(err(
            format!("variable \"{name}\" has more than one type element"),
            extra.pos,
        ));
    }
    let kind = match t.name.as_str() {
        "Real" => VariableKind::Real {
            unit: t.string("unit"),
            display_unit: t.string("displayUnit"),
            start: t.f64("start")?,
        },
        "Integer" => VariableKind::Integer {
            start: t.parsed("start", "an integer")?,
            min: t.parsed("min", "an integer")?,
            max: t.parsed("max", "an integer")?,
        },
        "Boolean" => VariableKind::Boolean {
            start: t.bool("start")?,
        },
        "String" => VariableKind::String {
            start: t.string("start"),
        },
        _ => {
            return Err(err(
                format!("variable \"{name}\": Enumeration variables are not supported"),
                t.pos,
            ))
        }
    };
    Ok(ScalarVariable {
        value_reference: v.req_parsed("valueReference", "an unsigned integer")?,
        description: v.string("description"),
        causality: v
            .enumerated("causality", Causality::from_xml_str, "a causality")?
            .unwrap_or(Causality::Local),
        variability: v
            .enumerated("variability", Variability::from_xml_str, "a variability")?
            .unwrap_or(Variability::Continuous),
        initial: v.enumerated("initial", Initial::from_xml_str, "an initial")?,
        kind,
        name,
    })
}

fn read_unknown(u: &Node) -> Result<Unknown, ParseError> {
    let index = u.req_parsed("index", "an unsigned integer")?;
    let dependencies = u
        .get("dependencies")
        .map(|d| {
            d.split_whitespace()
                .map(|i| {
                    i.parse()
                        .map_err(|_| u.bad("dependencies", d, "a list of unsigned integers"))
                })
                .collect::<Result<Vec<u32>, _>>()
        })
        .transpose()?;
    Ok(Unknown {
        index,
        dependencies,
    })
}
