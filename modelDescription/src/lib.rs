//! The FMI 2.0 co-simulation `modelDescription.xml` of the msqs FMU.
//!
//! [`ModelDescription`] is a plain-data model of the subset of
//! `fmi2ModelDescription.xsd` that msqs uses. The packaging tool fills one in
//! and writes it with [`ModelDescription::to_xml`]; tests read it back with
//! [`ModelDescription::from_xml`]. The FMU itself never reads the XML: at
//! `fmi2Instantiate` it rebuilds the variable table from its resources (the deck
//! and the build options) and compares that table's GUID with the one the
//! master passes in. [`ModelDescription::validate`] checks the rules of the FMI
//! 2.0 standard that the schema alone does not express.
//!
//! What is written follows the element order fixed by the XSD:
//! `fmiModelDescription` holds `CoSimulation`, `UnitDefinitions?`,
//! `LogCategories?`, `DefaultExperiment?`, `ModelVariables`, `ModelStructure`;
//! `ModelStructure` holds `Outputs?` then `InitialUnknowns?`, and neither is
//! written when it has no entries.
//!
//! Floating-point values are written in their shortest form that parses back
//! to the same bits (Rust's `{}` formatting, or `{:e}` for very large or very
//! small magnitudes, so `1e-300` is written as `1e-300`, not as 300 digits).
//! Non-finite values are written with the XML Schema spellings `NaN`, `INF`
//! and `-INF`; the FMI standard does not allow them as start values, and
//! [`ModelDescription::validate`] reports them.
//!
//! ```
//! use model_description::*;
//!
//! let md = ModelDescription {
//!     model_name: "msqs".into(),
//!     guid: "{8c4e810f-3df3-4a00-8276-176fa3c9f000}".into(),
//!     co_simulation: CoSimulation { model_identifier: "msqs".into(), ..Default::default() },
//!     model_variables: vec![ScalarVariable {
//!         name: "Fx".into(),
//!         value_reference: 0,
//!         description: None,
//!         causality: Causality::Output,
//!         variability: Variability::Continuous,
//!         initial: None,
//!         kind: VariableKind::Real {
//!             unit: Some("N".into()),
//!             display_unit: Some("kN".into()),
//!             start: None,
//!         },
//!     }],
//!     model_structure: ModelStructure {
//!         outputs: vec![Unknown { index: 1, dependencies: Some(vec![]) }],
//!         initial_unknowns: vec![Unknown { index: 1, dependencies: Some(vec![]) }],
//!     },
//!     unit_definitions: vec![Unit {
//!         name: "N".into(),
//!         base_unit: Some(BaseUnit { kg: 1, m: 1, s: -2, ..Default::default() }),
//!         display_units: vec![DisplayUnit { name: "kN".into(), factor: 1e-3, offset: 0.0 }],
//!     }],
//!     ..Default::default()
//! };
//! let xml = md.to_xml();
//! assert!(xml.contains(r#"<BaseUnit kg="1" m="1" s="-2"/>"#));
//! assert!(xml.contains(r#"<DisplayUnit name="kN" factor="0.001"/>"#));
//! assert!(xml.contains(r#"<Real unit="N" displayUnit="kN"/>"#));
//! assert_eq!(ModelDescription::from_xml(&xml).unwrap(), md);
//! assert!(md.validate().is_ok());
//! ```

mod read;
mod validate;
mod write;

pub use validate::ValidationError;

use std::fmt;

/// The root element `fmiModelDescription`, restricted to a co-simulation FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    /// Attribute `fmiVersion`; `"2.0"` for this standard.
    pub fmi_version: String,
    /// Attribute `modelName`.
    pub model_name: String,
    /// Attribute `guid`: the fingerprint the importer passes to `fmi2Instantiate`.
    pub guid: String,
    /// Attribute `description`.
    pub description: Option<String>,
    /// Attribute `author`.
    pub author: Option<String>,
    /// Attribute `version` (of the model, not of FMI).
    pub version: Option<String>,
    /// Attribute `generationTool`.
    pub generation_tool: Option<String>,
    /// Attribute `generationDateAndTime` (xs:dateTime, e.g. `2024-01-31T12:00:00Z`).
    pub generation_date_and_time: Option<String>,
    /// Attribute `variableNamingConvention`: `"flat"` (the XSD default) or `"structured"`.
    pub variable_naming_convention: Option<String>,
    /// Attribute `numberOfEventIndicators` (model exchange only; usually `None`).
    pub number_of_event_indicators: Option<u32>,
    /// Element `CoSimulation`.
    pub co_simulation: CoSimulation,
    /// Element `UnitDefinitions` (omitted when empty).
    pub unit_definitions: Vec<Unit>,
    /// Element `LogCategories` (omitted when empty).
    pub log_categories: Vec<LogCategory>,
    /// Element `DefaultExperiment`.
    pub default_experiment: Option<DefaultExperiment>,
    /// Element `ModelVariables`; [`Unknown::index`] counts these from 1.
    pub model_variables: Vec<ScalarVariable>,
    /// Element `ModelStructure`.
    pub model_structure: ModelStructure,
}

impl Default for ModelDescription {
    /// An empty description with `fmi_version` `"2.0"`.
    fn default() -> Self {
        ModelDescription {
            fmi_version: "2.0".to_string(),
            model_name: String::new(),
            guid: String::new(),
            description: None,
            author: None,
            version: None,
            generation_tool: None,
            generation_date_and_time: None,
            variable_naming_convention: None,
            number_of_event_indicators: None,
            co_simulation: CoSimulation::default(),
            unit_definitions: Vec::new(),
            log_categories: Vec::new(),
            default_experiment: None,
            model_variables: Vec::new(),
            model_structure: ModelStructure::default(),
        }
    }
}

/// Element `CoSimulation`. Every field is written as an attribute; when
/// reading, absent booleans are `false` and an absent
/// `maxOutputDerivativeOrder` is 0 (the XSD defaults).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CoSimulation {
    /// Attribute `modelIdentifier`: the name of the shared library in `binaries/<platform>/`.
    pub model_identifier: String,
    /// Attribute `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// Attribute `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// Attribute `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// Attribute `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: u32,
    /// Attribute `canRunAsynchronuously` (sic: the XSD spells it so).
    pub can_run_asynchronuously: bool,
    /// Attribute `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// Attribute `canNotUseMemoryManagementFunctions`.
    pub can_not_use_memory_management_functions: bool,
    /// Attribute `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// Attribute `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// Attribute `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
}

/// Element `UnitDefinitions/Unit`: its optional `BaseUnit`, then its
/// `DisplayUnit`s (the order of `fmi2Unit.xsd`).
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// Attribute `name`, e.g. `"N"` or `"N.m"`.
    pub name: String,
    /// Child `BaseUnit`; with no display units either, `None` writes
    /// `<Unit name=".."/>`.
    pub base_unit: Option<BaseUnit>,
    /// Children `DisplayUnit`, written after `BaseUnit` in this order. Their
    /// names must be unique within the unit.
    pub display_units: Vec<DisplayUnit>,
}

/// Element `Unit/DisplayUnit`: a unit for showing values of its [`Unit`],
/// value in display unit = `factor` * value in unit + `offset` (FMI 2.0,
/// section 2.2.2). `factor` is written only when it is not 1 and `offset`
/// only when it is not 0 (compared bitwise, as for [`BaseUnit`]); when
/// reading, absent ones are 1 and 0 (the XSD defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnit {
    /// Attribute `name`, e.g. `"kN"` or `"deg"`; unique within its unit.
    pub name: String,
    /// Attribute `factor`; 1.0 when absent.
    pub factor: f64,
    /// Attribute `offset`; 0.0 when absent.
    pub offset: f64,
}

/// Element `BaseUnit`: value in SI = `factor` * value + `offset`, with the
/// unit kg^kg * m^m * s^s * A^a * K^k * mol^mol * cd^cd * rad^rad.
/// Only nonzero exponents are written, `factor` only when it is not 1 and
/// `offset` only when it is not 0.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kilogram (attribute `kg`).
    pub kg: i32,
    /// Exponent of metre (attribute `m`).
    pub m: i32,
    /// Exponent of second (attribute `s`).
    pub s: i32,
    /// Exponent of ampere (attribute `A`).
    pub a: i32,
    /// Exponent of kelvin (attribute `K`).
    pub k: i32,
    /// Exponent of mole (attribute `mol`).
    pub mol: i32,
    /// Exponent of candela (attribute `cd`).
    pub cd: i32,
    /// Exponent of radian (attribute `rad`).
    pub rad: i32,
    /// Attribute `factor`; 1.0 by default.
    pub factor: f64,
    /// Attribute `offset`; 0.0 by default.
    pub offset: f64,
}

impl Default for BaseUnit {
    /// Dimensionless, `factor` 1, `offset` 0.
    fn default() -> Self {
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// Element `LogCategories/Category`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogCategory {
    /// Attribute `name`, the category passed to the logger callback.
    pub name: String,
    /// Attribute `description`.
    pub description: Option<String>,
}

/// Element `DefaultExperiment`; each field is an optional attribute.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DefaultExperiment {
    /// Attribute `startTime` in seconds.
    pub start_time: Option<f64>,
    /// Attribute `stopTime` in seconds.
    pub stop_time: Option<f64>,
    /// Attribute `tolerance`.
    pub tolerance: Option<f64>,
    /// Attribute `stepSize` in seconds.
    pub step_size: Option<f64>,
}

/// Attribute `causality` of a `ScalarVariable`. Read as `Local` when absent
/// (the XSD default); always written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    /// `parameter`: set by the importer before initialization.
    Parameter,
    /// `calculatedParameter`: computed from parameters.
    CalculatedParameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local`.
    Local,
    /// `independent`: the time variable.
    Independent,
}

impl Causality {
    /// The XML spelling, e.g. `"calculatedParameter"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }

    /// Parses the XML spelling.
    pub fn from_xml_str(s: &str) -> Option<Self> {
        Some(match s {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            _ => return None,
        })
    }
}

/// Attribute `variability` of a `ScalarVariable`. Read as `Continuous` when
/// absent (the XSD default); always written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    /// `constant`.
    Constant,
    /// `fixed`: changes only before initialization ends.
    Fixed,
    /// `tunable`: may change at event instants.
    Tunable,
    /// `discrete`.
    Discrete,
    /// `continuous` (Real variables only).
    Continuous,
}

impl Variability {
    /// The XML spelling, e.g. `"tunable"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }

    /// Parses the XML spelling.
    pub fn from_xml_str(s: &str) -> Option<Self> {
        Some(match s {
            "constant" => Variability::Constant,
            "fixed" => Variability::Fixed,
            "tunable" => Variability::Tunable,
            "discrete" => Variability::Discrete,
            "continuous" => Variability::Continuous,
            _ => return None,
        })
    }
}

/// Attribute `initial` of a `ScalarVariable`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    /// `exact`: the start value is the initial value.
    Exact,
    /// `approx`: the start value is an iteration start.
    Approx,
    /// `calculated`: computed during initialization; no start value.
    Calculated,
}

impl Initial {
    /// The XML spelling, e.g. `"exact"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }

    /// Parses the XML spelling.
    pub fn from_xml_str(s: &str) -> Option<Self> {
        Some(match s {
            "exact" => Initial::Exact,
            "approx" => Initial::Approx,
            "calculated" => Initial::Calculated,
            _ => return None,
        })
    }
}

/// Element `ModelVariables/ScalarVariable`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    /// Attribute `name`, unique in the description.
    pub name: String,
    /// Attribute `valueReference`, unique among variables of the same type.
    pub value_reference: u32,
    /// Attribute `description`.
    pub description: Option<String>,
    /// Attribute `causality`.
    pub causality: Causality,
    /// Attribute `variability`.
    pub variability: Variability,
    /// Attribute `initial`; `None` means the default for the causality and
    /// variability (see [`ScalarVariable::effective_initial`]).
    pub initial: Option<Initial>,
    /// The single type child (`Real`, `Integer`, `Boolean` or `String`) and
    /// its modelled attributes.
    pub kind: VariableKind,
}

impl ScalarVariable {
    /// The `initial` that applies: the explicit one, or the default of the
    /// FMI 2.0 table for this causality and variability (`None` where
    /// `initial` is not allowed: inputs, the independent variable, and
    /// illegal combinations).
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial
            .or_else(|| validate::default_initial(self.causality, self.variability))
    }
}

/// The type child of a `ScalarVariable`. Modelled are `unit`, `displayUnit`
/// and `start` of `Real`, and `min`, `max` and `start` of `Integer`; other
/// attributes (`declaredType`, `quantity`, a Real's `min`, `max`,
/// `nominal`, ...) are ignored when reading. `Enumeration` variables are not
/// supported ([`ModelDescription::from_xml`] reports an error).
#[derive(Debug, Clone, PartialEq)]
pub enum VariableKind {
    /// `<Real unit=".." displayUnit=".." start=".."/>`.
    Real {
        /// Attribute `unit`, the name of a [`Unit`].
        unit: Option<String>,
        /// Attribute `displayUnit`, the name of one of the
        /// [`Unit::display_units`] of `unit` (so it requires `unit`).
        display_unit: Option<String>,
        /// Attribute `start`.
        start: Option<f64>,
    },
    /// `<Integer min=".." max=".." start=".."/>`.
    Integer {
        /// Attribute `start`.
        start: Option<i32>,
        /// Attribute `min`; with `max`, `min <= start <= max` must hold.
        min: Option<i32>,
        /// Attribute `max`.
        max: Option<i32>,
    },
    /// `<Boolean start=".."/>`, written `true`/`false`.
    Boolean {
        /// Attribute `start`.
        start: Option<bool>,
    },
    /// `<String start=".."/>`.
    String {
        /// Attribute `start`.
        start: Option<String>,
    },
}

impl VariableKind {
    /// The element name: `"Real"`, `"Integer"`, `"Boolean"` or `"String"`.
    pub fn type_name(&self) -> &'static str {
        match self {
            VariableKind::Real { .. } => "Real",
            VariableKind::Integer { .. } => "Integer",
            VariableKind::Boolean { .. } => "Boolean",
            VariableKind::String { .. } => "String",
        }
    }

    /// Whether a `start` attribute is present.
    pub fn has_start(&self) -> bool {
        match self {
            VariableKind::Real { start, .. } => start.is_some(),
            VariableKind::Integer { start, .. } => start.is_some(),
            VariableKind::Boolean { start } => start.is_some(),
            VariableKind::String { start } => start.is_some(),
        }
    }
}

/// Element `ModelStructure`. `Derivatives` (model exchange) is not modelled.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ModelStructure {
    /// `Outputs/Unknown`: one entry per variable with causality `output`.
    /// The element is omitted when this is empty.
    pub outputs: Vec<Unknown>,
    /// `InitialUnknowns/Unknown`: outputs with initial `approx` or
    /// `calculated`, and calculated parameters. Omitted when empty.
    pub initial_unknowns: Vec<Unknown>,
}

/// Element `Unknown` of `Outputs` or `InitialUnknowns`.
/// The `dependenciesKind` attribute is not modelled (ignored when reading).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unknown {
    /// Attribute `index`: 1-based index into [`ModelDescription::model_variables`].
    pub index: u32,
    /// Attribute `dependencies`, 1-based indices separated by spaces.
    /// `None` omits the attribute (the unknown may depend on all knowns);
    /// `Some(vec![])` writes `dependencies=""` (it depends on none).
    pub dependencies: Option<Vec<u32>>,
}

/// Why [`ModelDescription::from_xml`] failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseError {
    /// What is wrong.
    pub message: String,
    /// Byte offset in the input where the problem was found (for a problem
    /// with an element or one of its attributes: the element's `<`).
    pub position: usize,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "modelDescription.xml: {} (at byte {})",
            self.message, self.position
        )
    }
}

impl std::error::Error for ParseError {}

impl ModelDescription {
    /// Writes the document: UTF-8, with the declaration
    /// `<?xml version="1.0" encoding="UTF-8"?>`, 2-space indentation and a
    /// final newline. Does not call [`validate`](Self::validate).
    pub fn to_xml(&self) -> String {
        write::to_xml(self)
    }

    /// Reads a document written by [`to_xml`](Self::to_xml), or any FMI 2.0
    /// co-simulation model description: elements and attributes that are not
    /// modelled (`ModelExchange`, `TypeDefinitions`, `VendorAnnotations`,
    /// `Derivatives`, a Real's `min`/`max`, ...) are ignored. Fails on
    /// XML that is not well-formed, on a root other than
    /// `fmiModelDescription`, without `CoSimulation`, `ModelVariables` or
    /// `ModelStructure`, on a missing required attribute, on a value that
    /// does not parse, and on `Enumeration` variables.
    pub fn from_xml(text: &str) -> Result<ModelDescription, ParseError> {
        read::from_xml(text)
    }

    /// The variable named `name`, if any.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables.iter().find(|v| v.name == name)
    }

    /// The 1-based index (as used by [`Unknown::index`]) of the variable
    /// named `name`, if any.
    pub fn index_of(&self, name: &str) -> Option<u32> {
        self.model_variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| i as u32 + 1)
    }

    /// Checks the FMI 2.0 rules that the XSD does not: see
    /// [`ValidationError`] for the list. Returns every problem found.
    pub fn validate(&self) -> Result<(), Vec<ValidationError>> {
        let problems = validate::validate(self);
        if problems.is_empty() {
            Ok(())
        } else {
            Err(problems)
        }
    }
}

/// Formats `x` so that `x.to_string().parse::<f64>()` gives back the same
/// bits, as a valid `xs:double`: Rust's shortest round-trip digits, in plain
/// notation for magnitudes in [1e-5, 1e16) and exponent notation (`1e-300`,
/// `-2.5e21`) otherwise; `NaN`, `INF`, `-INF` for non-finite values.
pub fn format_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "INF" } else { "-INF" }.to_string()
    } else if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Parses an `xs:double` as written by [`format_f64`] (also accepts `INF`,
/// `-INF`, `+INF`, `NaN`, and anything `str::parse::<f64>` accepts).
pub fn parse_f64(s: &str) -> Option<f64> {
    match s.trim() {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        t => t.parse().ok(),
    }
}
