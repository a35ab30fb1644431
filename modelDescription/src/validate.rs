//! FMI 2.0 rules beyond the XSD.

use std::collections::{HashMap, HashSet};
use std::fmt;

use crate::{
    Causality, Initial, ModelDescription, ScalarVariable, Unit, Unknown, Variability, VariableKind,
};

/// One problem found by [`ModelDescription::validate`].
///
/// Variables are named by their `name`; `list` is `"Outputs"` or
/// `"InitialUnknowns"`; indices are the 1-based ModelStructure indices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ValidationError {
    /// `fmi_version` is not `"2.0"`.
    FmiVersion(String),
    /// A Real `start` that is NaN or infinite.
    NonFiniteStart {
        /// The variable.
        variable: String,
    },
    /// A NaN or infinite number elsewhere (`DefaultExperiment`, `BaseUnit`,
    /// `DisplayUnit`).
    NonFiniteValue {
        /// Where, e.g. `"DefaultExperiment stopTime"` or
        /// `"DisplayUnit factor of \"kN\" in unit \"N\""`.
        context: String,
    },
    /// Two variables, or two units, share a name.
    DuplicateName {
        /// `"variable"` or `"unit"`.
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// Two variables of the same type share a value reference (aliases are
    /// legal in FMI 2.0, but msqs does not use them).
    DuplicateValueReference {
        /// `"Real"`, `"Integer"`, `"Boolean"` or `"String"`.
        type_name: &'static str,
        /// The repeated value reference.
        value_reference: u32,
        /// The variable that used it first.
        first: String,
        /// The variable that used it again.
        second: String,
    },
    /// A variable's causality, variability and explicit `initial` are not a
    /// legal combination of the FMI 2.0 table (e.g. a continuous parameter,
    /// or `initial` on an input).
    IllegalCombination {
        /// The variable.
        variable: String,
    },
    /// A non-Real variable with variability `continuous`.
    ContinuousNonReal {
        /// The variable.
        variable: String,
    },
    /// A variable that needs a start value (an input, or `initial` exact or
    /// approx) has none.
    MissingStart {
        /// The variable.
        variable: String,
    },
    /// A variable that must not have a start value (`initial` calculated, or
    /// the independent variable) has one.
    UnexpectedStart {
        /// The variable.
        variable: String,
    },
    /// A Real variable's `unit` is not in `UnitDefinitions`.
    UndefinedUnit {
        /// The variable.
        variable: String,
        /// The unit it names.
        unit: String,
    },
    /// A Real variable has a `displayUnit` but no `unit`.
    DisplayUnitWithoutUnit {
        /// The variable.
        variable: String,
        /// The display unit it names.
        display_unit: String,
    },
    /// A Real variable's `displayUnit` is not one of the `DisplayUnit`s of its
    /// unit. (Not reported when the unit itself is undefined: that is
    /// [`UndefinedUnit`](Self::UndefinedUnit).)
    UndefinedDisplayUnit {
        /// The variable.
        variable: String,
        /// Its unit.
        unit: String,
        /// The display unit it names.
        display_unit: String,
    },
    /// Two `DisplayUnit`s of one unit share a name.
    DuplicateDisplayUnit {
        /// The unit.
        unit: String,
        /// The repeated display unit name.
        display_unit: String,
    },
    /// A `DisplayUnit` with `factor` 0 (values in it could not be converted
    /// back to the unit).
    ZeroDisplayUnitFactor {
        /// The unit.
        unit: String,
        /// The display unit.
        display_unit: String,
    },
    /// An Integer variable's `min` is greater than its `max`.
    MinAboveMax {
        /// The variable.
        variable: String,
        /// Its `min`.
        min: i32,
        /// Its `max`.
        max: i32,
    },
    /// An Integer variable's `start` is below its `min` or above its `max`.
    StartOutOfRange {
        /// The variable.
        variable: String,
        /// Its `start`.
        start: i32,
        /// Its `min`, if any.
        min: Option<i32>,
        /// Its `max`, if any.
        max: Option<i32>,
    },
    /// A ModelStructure `index` that is 0 or beyond the number of variables.
    IndexOutOfRange {
        /// `"Outputs"` or `"InitialUnknowns"`.
        list: &'static str,
        /// The index.
        index: u32,
    },
    /// A `dependencies` entry that is 0 or beyond the number of variables.
    DependencyOutOfRange {
        /// `"Outputs"` or `"InitialUnknowns"`.
        list: &'static str,
        /// The unknown's index.
        index: u32,
        /// The dependency.
        dependency: u32,
    },
    /// The same index listed twice in one list.
    DuplicateUnknown {
        /// `"Outputs"` or `"InitialUnknowns"`.
        list: &'static str,
        /// The index.
        index: u32,
    },
    /// An `Outputs` entry whose variable does not have causality `output`.
    NotAnOutput {
        /// The index.
        index: u32,
        /// The variable.
        variable: String,
    },
    /// A variable with causality `output` that is not listed in `Outputs`.
    OutputNotListed {
        /// The variable.
        variable: String,
    },
    /// A variable that must be in `InitialUnknowns` (an output with initial
    /// approx or calculated, or a calculated parameter) is not.
    InitialUnknownMissing {
        /// The variable.
        variable: String,
    },
    /// An `InitialUnknowns` entry whose variable is not one of those.
    NotAnInitialUnknown {
        /// The index.
        index: u32,
        /// The variable.
        variable: String,
    },
    /// A dependency that is not a known of the list: in `Outputs`, only
    /// inputs (and the independent variable) may be depended on; in
    /// `InitialUnknowns`, only inputs and variables with initial `exact`
    /// (parameters, ...).
    IllegalDependency {
        /// `"Outputs"` or `"InitialUnknowns"`.
        list: &'static str,
        /// The unknown's variable.
        variable: String,
        /// The variable it depends on.
        dependency: String,
    },
}

impl fmt::Display for ValidationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ValidationError::*;
        match self {
            FmiVersion(v) => write!(f, "fmiVersion is \"{v}\", not \"2.0\""),
            NonFiniteStart { variable } => {
                write!(f, "variable \"{variable}\" has a NaN or infinite start value")
            }
            NonFiniteValue { context } => write!(f, "{context} is NaN or infinite"),
            DuplicateName { what, name } => write!(f, "{what} name \"{name}\" is not unique"),
            DuplicateValueReference {
                type_name,
                value_reference,
                first,
                second,
            } => write!(
                f,
                "{type_name} variables \"{first}\" and \"{second}\" share the value reference {value_reference}"
            ),
            IllegalCombination { variable } => write!(
                f,
                "variable \"{variable}\" has an illegal combination of causality, variability and initial"
            ),
            ContinuousNonReal { variable } => write!(
                f,
                "variable \"{variable}\" is not Real but has variability \"continuous\""
            ),
            MissingStart { variable } => write!(f, "variable \"{variable}\" needs a start value"),
            UnexpectedStart { variable } => {
                write!(f, "variable \"{variable}\" must not have a start value")
            }
            UndefinedUnit { variable, unit } => write!(
                f,
                "variable \"{variable}\" has the unit \"{unit}\", which UnitDefinitions does not define"
            ),
            DisplayUnitWithoutUnit {
                variable,
                display_unit,
            } => write!(
                f,
                "variable \"{variable}\" has the display unit \"{display_unit}\" but no unit"
            ),
            UndefinedDisplayUnit {
                variable,
                unit,
                display_unit,
            } => write!(
                f,
                "variable \"{variable}\" has the display unit \"{display_unit}\", which the unit \"{unit}\" does not define"
            ),
            DuplicateDisplayUnit { unit, display_unit } => write!(
                f,
                "display unit name \"{display_unit}\" is not unique in the unit \"{unit}\""
            ),
            ZeroDisplayUnitFactor { unit, display_unit } => write!(
                f,
                "display unit \"{display_unit}\" of the unit \"{unit}\" has factor 0"
            ),
            MinAboveMax { variable, min, max } => write!(
                f,
                "variable \"{variable}\" has min {min} greater than max {max}"
            ),
            StartOutOfRange {
                variable,
                start,
                min,
                max,
            } => {
                let bound = |b: &Option<i32>| b.map_or_else(|| "-".to_string(), |x| x.to_string());
                write!(
                    f,
                    "variable \"{variable}\" has the start value {start} outside [min, max] = [{}, {}]",
                    bound(min),
                    bound(max)
                )
            }
            IndexOutOfRange { list, index } => {
                write!(f, "{list}: index {index} is not the index of a variable")
            }
            DependencyOutOfRange {
                list,
                index,
                dependency,
            } => write!(
                f,
                "{list}: the unknown {index} depends on {dependency}, which is not the index of a variable"
            ),
            DuplicateUnknown { list, index } => write!(f, "{list}: index {index} is listed twice"),
            NotAnOutput { index, variable } => write!(
                f,
                "Outputs: index {index} (\"{variable}\") does not have causality \"output\""
            ),
            OutputNotListed { variable } => {
                write!(f, "output \"{variable}\" is not listed in ModelStructure/Outputs")
            }
            InitialUnknownMissing { variable } => write!(
                f,
                "\"{variable}\" is an initial unknown but is not listed in ModelStructure/InitialUnknowns"
            ),
            NotAnInitialUnknown { index, variable } => write!(
                f,
                "InitialUnknowns: index {index} (\"{variable}\") is not an output with initial approx or calculated, nor a calculated parameter"
            ),
            IllegalDependency {
                list,
                variable,
                dependency,
            } => write!(
                f,
                "{list}: \"{variable}\" may not depend on \"{dependency}\""
            ),
        }
    }
}

impl std::error::Error for ValidationError {}

/// The default `initial` of the FMI 2.0 table (section 2.2.7), or `None`
/// where `initial` is not allowed or the combination is illegal.
pub(crate) fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Output | C::Local, V::Constant) => Some(Initial::Exact),
        (C::Parameter, V::Fixed | V::Tunable) => Some(Initial::Exact),
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => Some(Initial::Calculated),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(Initial::Calculated),
        _ => None,
    }
}

/// Whether (causality, variability, explicit initial) is legal.
fn legal(c: Causality, v: Variability, initial: Option<Initial>) -> bool {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    let combination_legal = matches!(
        (c, v),
        (C::Output | C::Local, V::Constant)
            | (
                C::Parameter | C::CalculatedParameter | C::Local,
                V::Fixed | V::Tunable
            )
            | (C::Input | C::Output | C::Local, V::Discrete | V::Continuous)
            | (C::Independent, V::Continuous)
    );
    if !combination_legal {
        return false;
    }
    let Some(i) = initial else { return true };
    match (c, v) {
        (C::Input | C::Independent, _) => false,
        (_, V::Constant) | (C::Parameter, _) => i == I::Exact,
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => i != I::Exact,
        _ => true,
    }
}

fn is_initial_unknown(v: &ScalarVariable) -> bool {
    match v.causality {
        Causality::CalculatedParameter => true,
        Causality::Output => matches!(
            v.effective_initial(),
            Some(Initial::Approx | Initial::Calculated)
        ),
        _ => false,
    }
}

pub(crate) fn validate(md: &ModelDescription) -> Vec<ValidationError> {
    use ValidationError as E;
    let mut problems = Vec::new();
    let vars = &md.model_variables;

    if md.fmi_version != "2.0" {
        problems.push(E::FmiVersion(md.fmi_version.clone()));
    }

    // Non-finite numbers.
    if let Some(de) = &md.default_experiment {
        for (key, value) in [
            ("startTime", de.start_time),
            ("stopTime", de.stop_time),
            ("tolerance", de.tolerance),
            ("stepSize", de.step_size),
        ] {
            if value.is_some_and(|x| !x.is_finite()) {
                problems.push(E::NonFiniteValue {
                    context: format!("DefaultExperiment {key}"),
                });
            }
        }
    }
    // Units by name (the first of a repeated name).
    let mut units: HashMap<&str, &Unit> = HashMap::new();
    for u in &md.unit_definitions {
        if units.contains_key(u.name.as_str()) {
            problems.push(E::DuplicateName {
                what: "unit",
                name: u.name.clone(),
            });
        } else {
            units.insert(u.name.as_str(), u);
        }
        if let Some(bu) = &u.base_unit {
            for (key, value) in [("factor", bu.factor), ("offset", bu.offset)] {
                if !value.is_finite() {
                    problems.push(E::NonFiniteValue {
                        context: format!("BaseUnit {key} of unit \"{}\"", u.name),
                    });
                }
            }
        }
        let mut display_names = HashSet::new();
        for du in &u.display_units {
            if !display_names.insert(du.name.as_str()) {
                problems.push(E::DuplicateDisplayUnit {
                    unit: u.name.clone(),
                    display_unit: du.name.clone(),
                });
            }
            for (key, value) in [("factor", du.factor), ("offset", du.offset)] {
                if !value.is_finite() {
                    problems.push(E::NonFiniteValue {
                        context: format!(
                            "DisplayUnit {key} of \"{}\" in unit \"{}\"",
                            du.name, u.name
                        ),
                    });
                }
            }
            if du.factor == 0.0 {
                problems.push(E::ZeroDisplayUnitFactor {
                    unit: u.name.clone(),
                    display_unit: du.name.clone(),
                });
            }
        }
    }

    // Variables one by one, and names and value references.
    let mut names = HashSet::new();
    let mut vrs: HashMap<(&str, u32), &str> = HashMap::new();
    for v in vars {
        let name = || v.name.clone();
        if !names.insert(v.name.as_str()) {
            problems.push(E::DuplicateName {
                what: "variable",
                name: name(),
            });
        }
        let type_name = v.kind.type_name();
        if let Some(first) = vrs.insert((type_name, v.value_reference), &v.name) {
            problems.push(E::DuplicateValueReference {
                type_name,
                value_reference: v.value_reference,
                first: first.to_string(),
                second: name(),
            });
            // Keep reporting against the first user.
            vrs.insert((type_name, v.value_reference), first);
        }
        if let VariableKind::Real { start: Some(s), .. } = &v.kind {
            if !s.is_finite() {
                problems.push(E::NonFiniteStart { variable: name() });
            }
        }
        if let VariableKind::Real {
            unit, display_unit, ..
        } = &v.kind
        {
            if let Some(u) = unit {
                if !units.contains_key(u.as_str()) {
                    problems.push(E::UndefinedUnit {
                        variable: name(),
                        unit: u.clone(),
                    });
                }
            }
            match (unit, display_unit) {
                (None, Some(du)) => problems.push(E::DisplayUnitWithoutUnit {
                    variable: name(),
                    display_unit: du.clone(),
                }),
                (Some(u), Some(du)) => {
                    if let Some(unit_def) = units.get(u.as_str()) {
                        if !unit_def.display_units.iter().any(|d| d.name == *du) {
                            problems.push(E::UndefinedDisplayUnit {
                                variable: name(),
                                unit: u.clone(),
                                display_unit: du.clone(),
                            });
                        }
                    }
                }
                _ => {}
            }
        }
        if let VariableKind::Integer { start, min, max } = v.kind {
            if let (Some(lo), Some(hi)) = (min, max) {
                if lo > hi {
                    problems.push(E::MinAboveMax {
                        variable: name(),
                        min: lo,
                        max: hi,
                    });
                }
            }
            if let Some(s) = start {
                if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
                    problems.push(E::StartOutOfRange {
                        variable: name(),
                        start: s,
                        min,
                        max,
                    });
                }
            }
        }
        if v.variability == Variability::Continuous && !matches!(v.kind, VariableKind::Real { .. })
        {
            problems.push(E::ContinuousNonReal { variable: name() });
        }
        if !legal(v.causality, v.variability, v.initial) {
            problems.push(E::IllegalCombination { variable: name() });
        }
        let initial = v.effective_initial();
        let needs_start = v.causality == Causality::Input
            || matches!(initial, Some(Initial::Exact | Initial::Approx));
        let forbids_start =
            v.causality == Causality::Independent || initial == Some(Initial::Calculated);
        if needs_start && !v.kind.has_start() {
            problems.push(E::MissingStart { variable: name() });
        }
        if forbids_start && v.kind.has_start() {
            problems.push(E::UnexpectedStart { variable: name() });
        }
    }

    // ModelStructure.
    let n = vars.len() as u32;
    let var_at =
        |i: u32| -> Option<&ScalarVariable> { (1..=n).contains(&i).then(|| &vars[i as usize - 1]) };
    let check_list = |list: &'static str,
                      unknowns: &[Unknown],
                      known: &dyn Fn(&ScalarVariable) -> bool,
                      problems: &mut Vec<ValidationError>|
     -> HashSet<u32> {
        let mut seen = HashSet::new();
        for u in unknowns {
            if !seen.insert(u.index) {
                problems.push(E::DuplicateUnknown {
                    list,
                    index: u.index,
                });
            }
            let Some(var) = var_at(u.index) else {
                problems.push(E::IndexOutOfRange {
                    list,
                    index: u.index,
                });
                continue;
            };
            for &d in u.dependencies.iter().flatten() {
                match var_at(d) {
                    None => problems.push(E::DependencyOutOfRange {
                        list,
                        index: u.index,
                        dependency: d,
                    }),
                    Some(dep) if !known(dep) => problems.push(E::IllegalDependency {
                        list,
                        variable: var.name.clone(),
                        dependency: dep.name.clone(),
                    }),
                    Some(_) => {}
                }
            }
        }
        seen
    };

    let ms = &md.model_structure;
    let output_known =
        |v: &ScalarVariable| matches!(v.causality, Causality::Input | Causality::Independent);
    let listed = check_list("Outputs", &ms.outputs, &output_known, &mut problems);
    for u in &ms.outputs {
        if let Some(v) = var_at(u.index) {
            if v.causality != Causality::Output {
                problems.push(E::NotAnOutput {
                    index: u.index,
                    variable: v.name.clone(),
                });
            }
        }
    }
    for (i, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output && !listed.contains(&(i as u32 + 1)) {
            problems.push(E::OutputNotListed {
                variable: v.name.clone(),
            });
        }
    }

    let initial_known = |v: &ScalarVariable| {
        v.causality == Causality::Input || v.effective_initial() == Some(Initial::Exact)
    };
    let listed = check_list(
        "InitialUnknowns",
        &ms.initial_unknowns,
        &initial_known,
        &mut problems,
    );
    for u in &ms.initial_unknowns {
        if let Some(v) = var_at(u.index) {
            if !is_initial_unknown(v) {
                problems.push(E::NotAnInitialUnknown {
                    index: u.index,
                    variable: v.name.clone(),
                });
            }
        }
    }
    for (i, v) in vars.iter().enumerate() {
        if is_initial_unknown(v) && !listed.contains(&(i as u32 + 1)) {
            problems.push(E::InitialUnknownMissing {
                variable: v.name.clone(),
            });
        }
    }

    problems
}
