//! One FMU instance, in safe Rust: the state machine, the values of the variables, and the
//! solves behind them. `export.rs` turns C calls into calls of these methods; nothing here
//! knows about pointers.
//!
//! Behaviour: outputs always reflect the latest inputs (direct feedthrough: reading an output
//! after fmi2SetReal re-solves if needed); nothing is recomputed that is not needed (no re-solve
//! when inputs did not change; the stiffness only when a `K` output or a directional derivative
//! is read). A pose that cannot be solved keeps the last good solution (the next step starts
//! from it) and sets `solver.ok` false; fmi2DoStep then returns fmi2Discard and sets
//! fmi2Terminated (`solver.on_failure` = 1, stop) or fmi2Warning (2, hold), and reading the
//! outputs stays fmi2OK (fmi2Warning when the read itself made the failed solve), so no master
//! loses its results or retries for ever. Bad arguments and calls in the wrong state are
//! fmi2Error, logged, and change nothing: the instance stays in its state and keeps working.
#![allow(non_snake_case)]

use std::path::{Path, PathBuf};

use super::variables::{
    self, Binding, BuildOptions, Causality, InputMode, LineQuantity, OnFailure, VarType, Variable,
};
use crate::body::{body_loads, place_bodies, CoupledStiffness};
use crate::deck::{self, Deck};
use crate::equilibrium::{Equilibrium, Solution, WarmState};
use crate::model::{EnvironmentSettings, System};
use crate::stiffness::NodeStiffness;
use crate::vessel::Pose;

/// Where the instance is in the FMI 2.0 co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    /// Initialized: stepping (also after a discarded step, which kept the last good state).
    StepComplete,
    Terminated,
}

impl Phase {
    fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::Terminated => "terminated",
        }
    }

    fn code(self) -> u8 {
        self as u8
    }

    fn from_code(code: u8) -> Option<Phase> {
        [
            Phase::Instantiated,
            Phase::InitializationMode,
            Phase::StepComplete,
            Phase::Terminated,
        ]
        .get(code as usize)
        .copied()
    }
}

/// The status of a call, before it becomes an fmi2Status (in `export.rs`, one place).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
}

/// A call that did not succeed: fmi2Discard or fmi2Error, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub status: Status,
    pub message: String,
}

impl Failure {
    /// The failure with the name of the function it happened in before its message.
    pub(super) fn named(self, function: &str) -> Failure {
        Failure {
            message: format!("{function}: {}", self.message),
            ..self
        }
    }

    pub(super) fn error(message: impl Into<String>) -> Failure {
        Failure {
            status: Status::Error,
            message: message.into(),
        }
    }
}

/// The master's logger: (status, category, message).
pub type Logger = Box<dyn FnMut(Status, &str, &str) + Send>;

/// The log category of the deck's warnings, logged at fmi2Instantiate with status fmi2OK.
pub const DECK_WARNING_CATEGORY: &str = "logWarning";

/// The line forces at each node and each body's 6-DOF load.
pub(super) type Loads = (Vec<[f64; 3]>, Vec<[f64; 6]>);

/// The linearisation at the current solution, computed on demand, each part when first needed.
#[derive(Default)]
pub(super) struct Linearization {
    /// K_nodes (and, if asked for, the node and length rates).
    pub(super) nodes: Option<NodeStiffness>,
    /// The coupled body stiffness (pose inputs only): its non-zero 6x6 blocks.
    pub(super) body: Option<CoupledStiffness>,
}

/// What of the linearisation a read needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Need {
    /// K_nodes.
    Nodes,
    /// The coupled body stiffness.
    Bodies,
}

/// A saved FMU state (fmi2GetFMUstate): everything that determines what happens next.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The GUID of the FMU that saved it (a state restores only into the same FMU).
    pub guid: String,
    pub phase: Phase,
    pub time: f64,
    /// Value of every parameter and input, by value reference - 1 (outputs: unused).
    pub values: Vec<f64>,
    pub warm: WarmState,
    pub solution: Option<Solution>,
    /// The solution reflects the current values.
    pub solved: bool,
    /// Each body's reference point (at zero pose) and pose the solution was solved at.
    pub solved_poses: Vec<([f64; 3], Pose)>,
}

/// Where the inputs sit among the variables (fixed by the variable table).
#[derive(Clone)]
pub(super) struct InputIndex {
    /// The Vessel nodes, in deck order.
    pub(super) vessel_nodes: Vec<usize>,
    /// Per Vessel node, the variable indices of its x, y, z inputs (nodes mode).
    node_inputs: Vec<[usize; 3]>,
    /// Per body, the variable indices of its pose inputs x, y, z, roll, pitch, yaw (pose mode).
    pose: Vec<[Option<usize>; 6]>,
    /// Per body, the variable indices of its reference point parameters (pose mode).
    reference: Vec<[Option<usize>; 3]>,
    /// Per node, the body it belongs to (Vessel nodes).
    pub(super) owner: Vec<Option<usize>>,
}

impl InputIndex {
    fn new(system: &System, variables: &[Variable]) -> InputIndex {
        let vessel_nodes = system.vessel_nodes();
        let mut node_inputs = vec![[0; 3]; vessel_nodes.len()];
        let n_bodies = system.bodies.len();
        let mut pose = vec![[None; 6]; n_bodies];
        let mut reference = vec![[None; 3]; n_bodies];
        let mut owner = vec![None; system.nodes.len()];
        for (b, body) in system.bodies.iter().enumerate() {
            for &k in &body.nodes {
                owner[k] = Some(b);
            }
        }
        for (i, v) in variables.iter().enumerate() {
            match v.binding {
                Binding::VesselPosition { node, axis } => {
                    if let Some(k) = vessel_nodes.iter().position(|&n| n == node) {
                        node_inputs[k][axis] = i;
                    }
                }
                Binding::Pose { dof } => pose[dof / 6][dof % 6] = Some(i),
                Binding::Reference { axis } => reference[axis / 3][axis % 3] = Some(i),
                _ => {}
            }
        }
        InputIndex {
            vessel_nodes,
            node_inputs,
            pose,
            reference,
            owner,
        }
    }
}

pub struct Instance {
    pub(super) name: String,
    /// The FMU's GUID (checked at fmi2Instantiate; saved states carry it).
    pub(super) guid: String,
    pub(super) index: InputIndex,
    pub(super) logger: Logger,
    pub(super) logging_on: bool,
    pub(super) phase: Phase,
    pub(super) deck: Deck,
    pub(super) options: BuildOptions,
    pub(super) variables: Vec<Variable>,
    pub(super) values: Vec<f64>,
    pub(super) equilibrium: Equilibrium,
    /// Whether warm solves use the first-order predictor (see [`Instance::set_predictor`]).
    pub(super) predictor: bool,
    /// The last good solution.
    pub(super) solution: Option<Solution>,
    /// `solution` reflects the current inputs and parameters.
    pub(super) solved: bool,
    /// Parameters changed: the system must be rebuilt before the next solve.
    pub(super) rebuild: bool,
    pub(super) linearization: Option<Linearization>,
    /// Line forces at each node and each body's load of the current solution, computed at
    /// the first read after each solve.
    pub(super) loads: Option<Loads>,
    /// Each body's reference point and pose at which `solution` was solved: moments, the body
    /// stiffness and directional derivatives belong to them, not to inputs that could not be
    /// solved.
    pub(super) solved_poses: Vec<([f64; 3], Pose)>,
    /// The current inputs were tried and could not be solved (cleared when an input changes).
    pub(super) failed: Option<String>,
    pub(super) time: f64,
    /// A step failed with `solver.on_failure` = stop: fmi2Terminated is true, and
    /// fmi2LastSuccessfulTime is the start of that step (cleared by a solved step).
    pub(super) terminated: bool,
    /// Outer tolerance override for internal re-solves (central differences).
    pub(super) tolerance: Option<f64>,
}

/// fmuResourceLocation (a `file:` URI; fmpy sends `file:///.../resources`, other masters add a
/// trailing slash or a `localhost` host, and may percent-encode) -> a directory.
pub fn resource_directory(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file:")
        .ok_or_else(|| format!("fmuResourceLocation {uri:?} is not a file: URI"))?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        // file://host/path: only an empty host or localhost is local.
        let slash = after.find('/').unwrap_or(after.len());
        let (host, path) = after.split_at(slash);
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!("fmuResourceLocation {uri:?} names a remote host"));
        }
        path
    } else {
        rest
    };
    let mut bytes = Vec::with_capacity(path.len());
    let raw = path.as_bytes();
    let mut i = 0;
    while i < raw.len() {
        if raw[i] == b'%' && i + 2 < raw.len() {
            let hex = std::str::from_utf8(&raw[i + 1..i + 3]).unwrap_or("");
            if let Ok(b) = u8::from_str_radix(hex, 16) {
                bytes.push(b);
                i += 3;
                continue;
            }
        }
        bytes.push(raw[i]);
        i += 1;
    }
    let decoded = String::from_utf8(bytes)
        .map_err(|_| format!("fmuResourceLocation {uri:?} is not UTF-8 after decoding"))?;
    if decoded.is_empty() {
        return Err(format!("fmuResourceLocation {uri:?} has no path"));
    }
    Ok(PathBuf::from(decoded))
}

/// What fmi2Instantiate reads from resources/: the deck's text, the parsed deck, the build
/// options and the deck's warnings (as `msqs solve` prints them).
pub struct Resources {
    pub text: String,
    pub deck: Deck,
    pub options: BuildOptions,
    pub warnings: Vec<String>,
}

/// Reads resources/build.txt and the deck, and builds the system with the build options.
pub fn load_resources(directory: &Path) -> Result<Resources, String> {
    let read = |name: &str| {
        let path = directory.join(name);
        std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))
    };
    let options = BuildOptions::from_text(&read(variables::BUILD_OPTIONS_FILE)?)?;
    let path = directory.join(&options.deck_file);
    let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    // Bytes that are not UTF-8 are an error at their line and column, as in the msqs CLI.
    let located = |e: deck::DeckError| format!("{}: {e}", options.deck_file);
    let text = deck::utf8(&bytes).map_err(located)?.to_string();
    let parsed = deck::parse(&text).map_err(located)?;
    let warnings = parsed.warnings.iter().map(|w| w.to_string()).collect();
    Ok(Resources {
        text,
        deck: parsed.deck,
        options,
        warnings,
    })
}

/// The system of a deck with explicit environment values.
pub fn build_system(deck: &Deck, options: &BuildOptions) -> Result<System, String> {
    build_system_reporting(deck, options, &mut Vec::new())
}

/// [`build_system`], adding the conversion's warnings (solver options msqs does not use, ...)
/// to `warnings`, each as `warning: ...` (a parse warning reads `deck line L, column C:
/// warning: ...`).
pub fn build_system_reporting(
    deck: &Deck,
    options: &BuildOptions,
    warnings: &mut Vec<String>,
) -> Result<System, String> {
    let env = EnvironmentSettings {
        depth: options.depth,
        rho: options.rho,
        g: options.g,
    };
    let mut found = Vec::new();
    let system = System::from_deck(deck, &env, &mut found).map_err(|e| e.to_string())?;
    warnings.extend(found.into_iter().map(|w| format!("warning: {w}")));
    Ok(system)
}

impl Instance {
    /// fmi2Instantiate for co-simulation: reads the resources, rebuilds the variable table and
    /// checks that its GUID is the one the master read from modelDescription.xml.
    pub fn instantiate(
        name: &str,
        guid: &str,
        resources: &Path,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Instance, String> {
        let Resources {
            text,
            deck,
            options,
            mut warnings,
        } = load_resources(resources)?;
        let system = build_system_reporting(&deck, &options, &mut warnings)?;
        let variables = variables::variables(&system, &options);
        let expected = variables::guid(&text, &options, &variables);
        if expected != guid {
            return Err(format!(
                "GUID mismatch: modelDescription.xml says {guid} but the resources give \
                 {expected} (the FMU's files do not belong together)"
            ));
        }
        let values = variables.iter().map(|v| v.start.unwrap_or(0.0)).collect();
        let solved_poses = zero_poses(&system);
        let mut logger = logger;
        // The deck's warnings, as `msqs fmu` and `msqs solve` print them: status fmi2OK (the
        // instance is usable), category logWarning, whatever the debug logging says, so that
        // the master's log shows what the model may not be doing as the deck's author meant.
        for warning in &warnings {
            logger(
                Status::Ok,
                DECK_WARNING_CATEGORY,
                &format!("{}: {warning}", options.deck_file),
            );
        }
        Ok(Instance {
            index: InputIndex::new(&system, &variables),
            name: name.to_string(),
            guid: guid.to_string(),
            logger,
            logging_on,
            phase: Phase::Instantiated,
            deck,
            options,
            variables,
            values,
            equilibrium: Equilibrium::new(system),
            predictor: true,
            solution: None,
            solved: false,
            rebuild: false,
            linearization: None,
            loads: None,
            solved_poses,
            failed: None,
            time: 0.0,
            terminated: false,
            tolerance: None,
        })
    }

    /// Switches the first-order predictor of the warm re-solves (on by default). Not an FMI
    /// variable: `msqs bench` turns it off to measure what it saves.
    #[doc(hidden)]
    pub fn set_predictor(&mut self, on: bool) {
        self.predictor = on;
        self.equilibrium.set_predictor(on);
    }

    /// Sets the outer and element solver tolerances (default: the deck's and 1e-9). Not an
    /// FMI variable: tests set it to difference the FMU's outputs to more digits.
    #[doc(hidden)]
    pub fn set_tolerance(&mut self, tolerance: f64) {
        self.tolerance = Some(tolerance);
        let mut settings = self.equilibrium.system().settings;
        settings.tolerance = tolerance;
        self.equilibrium.set_solver_settings(settings);
        self.equilibrium
            .set_element_options(crate::element::ElementOptions {
                tolerance,
                ..Default::default()
            });
    }

    /// The instance name given at fmi2Instantiate.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Logs through the master's logger: errors, discards and warnings always; the rest only
    /// with debug logging on.
    pub fn log(&mut self, status: Status, message: &str) {
        let category = match status {
            Status::Ok => "logInfo",
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Error => "logStatusError",
        };
        if status != Status::Ok || self.logging_on {
            (self.logger)(status, category, message);
        }
    }

    pub fn set_debug_logging(&mut self, on: bool) -> Result<Status, Failure> {
        self.logging_on = on;
        Ok(Status::Ok)
    }

    fn require(&self, function: &str, allowed: &[Phase]) -> Result<(), Failure> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "{function} is not allowed in the {} state",
                self.phase.name()
            )))
        }
    }

    pub fn setup_experiment(&mut self, start_time: f64) -> Result<Status, Failure> {
        self.require("fmi2SetupExperiment", &[Phase::Instantiated])?;
        if !start_time.is_finite() {
            return Err(Failure::error(format!(
                "fmi2SetupExperiment: startTime {start_time} is not finite"
            )));
        }
        self.time = start_time;
        Ok(Status::Ok)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<Status, Failure> {
        self.require("fmi2EnterInitializationMode", &[Phase::Instantiated])?;
        self.phase = Phase::InitializationMode;
        Ok(Status::Ok)
    }

    /// Leaves initialization with a solved system: a deck that cannot be solved at the start
    /// values is an error here.
    pub fn exit_initialization_mode(&mut self) -> Result<Status, Failure> {
        self.require("fmi2ExitInitializationMode", &[Phase::InitializationMode])?;
        match self.ensure_solved("fmi2ExitInitializationMode") {
            Ok(_) => {}
            Err(f) => {
                return Err(Failure::error(f.message));
            }
        }
        self.phase = Phase::StepComplete;
        Ok(Status::Ok)
    }

    pub fn terminate(&mut self) -> Result<Status, Failure> {
        self.require("fmi2Terminate", &[Phase::StepComplete])?;
        self.phase = Phase::Terminated;
        Ok(Status::Ok)
    }

    /// fmi2Reset: back to the start values, as after fmi2Instantiate.
    pub fn reset(&mut self) -> Result<Status, Failure> {
        let system = build_system(&self.deck, &self.options).map_err(Failure::error)?;
        self.values = self
            .variables
            .iter()
            .map(|v| v.start.unwrap_or(0.0))
            .collect();
        self.solved_poses = zero_poses(&system);
        self.equilibrium = Equilibrium::new(system);
        self.equilibrium.set_predictor(self.predictor);
        if let Some(tolerance) = self.tolerance {
            self.set_tolerance(tolerance);
        }
        self.solution = None;
        self.solved = false;
        self.rebuild = false;
        self.linearization = None;
        self.loads = None;
        self.failed = None;
        self.time = 0.0;
        self.terminated = false;
        self.phase = Phase::Instantiated;
        Ok(Status::Ok)
    }

    pub(super) fn variable(&self, function: &str, vr: u32) -> Result<&Variable, Failure> {
        vr.checked_sub(1)
            .and_then(|i| self.variables.get(i as usize))
            .ok_or_else(|| {
                Failure::error(format!(
                    "{function}: value reference {vr} is not a variable of this FMU (1..={})",
                    self.variables.len()
                ))
            })
    }

    /// fmi2SetReal: all values are checked (finite, settable now) before any is applied.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Status, Failure> {
        self.set_values("fmi2SetReal", VarType::Real, vrs, values)
    }

    /// fmi2SetInteger (`solver.on_failure`).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<Status, Failure> {
        let values: Vec<f64> = values.iter().map(|&v| v as f64).collect();
        self.set_values("fmi2SetInteger", VarType::Integer, vrs, &values)
    }

    /// fmi2SetBoolean: this FMU has no Boolean parameter or input.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<Status, Failure> {
        let values: Vec<f64> = values.iter().map(|&v| v as u8 as f64).collect();
        self.set_values("fmi2SetBoolean", VarType::Boolean, vrs, &values)
    }

    fn set_values(
        &mut self,
        function: &str,
        kind: VarType,
        vrs: &[u32],
        values: &[f64],
    ) -> Result<Status, Failure> {
        let F = function;
        self.require(
            F,
            &[
                Phase::Instantiated,
                Phase::InitializationMode,
                Phase::StepComplete,
            ],
        )?;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.variable_of(F, vr, kind)?;
            let tunable = v.binding == Binding::OnFailure;
            match v.causality {
                Causality::Output => {
                    return Err(Failure::error(format!(
                        "{F}: {} is an output and cannot be set",
                        v.name
                    )))
                }
                Causality::Parameter if self.phase == Phase::StepComplete && !tunable => {
                    return Err(Failure::error(format!(
                        "{F}: {} is a fixed parameter; it can be set only before \
                         fmi2ExitInitializationMode",
                        v.name
                    )))
                }
                _ => {}
            }
            if !value.is_finite() {
                return Err(Failure::error(format!(
                    "{F}: {} = {value} is not finite; the value was refused and nothing changed",
                    v.name
                )));
            }
            if let Err(message) = check_parameter(v, value) {
                return Err(Failure::error(format!("{F}: {message}")));
            }
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let index = vr as usize - 1;
            if self.values[index] != value {
                self.values[index] = value;
                if self.variables[index].binding == Binding::OnFailure {
                    continue; // changes what a failed step returns, not the solution
                }
                self.solved = false;
                self.failed = None;
                if self.variables[index].causality == Causality::Parameter {
                    self.rebuild = true;
                }
            }
        }
        Ok(Status::Ok)
    }

    /// The variable with value reference `vr`, which must be of type `kind`.
    fn variable_of(&self, function: &str, vr: u32, kind: VarType) -> Result<&Variable, Failure> {
        let v = self.variable(function, vr)?;
        if v.kind != kind {
            return Err(Failure::error(format!(
                "{function}: value reference {vr} is {} ({:?}), not a {kind:?} variable",
                v.name, v.kind
            )));
        }
        Ok(v)
    }

    /// What a failed pose does (`solver.on_failure`).
    pub fn on_failure(&self) -> OnFailure {
        self.values
            .iter()
            .zip(&self.variables)
            .find(|(_, v)| v.binding == Binding::OnFailure)
            .and_then(|(&x, _)| OnFailure::from_code(x))
            .unwrap_or(OnFailure::Stop)
    }

    /// The system with the current parameter values.
    pub(super) fn rebuild_system(&mut self) -> Result<(), Failure> {
        let mut options = self.options.clone();
        let mut lengths = Vec::new();
        let mut references = Vec::new();
        for (v, &value) in self.variables.iter().zip(&self.values) {
            match v.binding {
                Binding::Depth => options.depth = Some(value),
                Binding::Rho => options.rho = Some(value),
                Binding::Gravity => options.g = Some(value),
                Binding::Length { element } => lengths.push((element, value)),
                Binding::Reference { axis } => references.push((axis, value)),
                _ => {}
            }
        }
        let mut system = build_system(&self.deck, &options)
            .map_err(|e| Failure::error(format!("the parameters give no valid system: {e}")))?;
        for (element, L) in lengths {
            system.elements[element].properties.L = L;
        }
        // The bodies' reference points: where place_bodies turns them and their moments are.
        for (axis, value) in references {
            system.bodies[axis / 3].reference[axis % 3] = value;
        }
        self.equilibrium = Equilibrium::new(system);
        self.equilibrium.set_predictor(self.predictor);
        if let Some(tolerance) = self.tolerance {
            self.set_tolerance(tolerance);
        }
        self.rebuild = false;
        Ok(())
    }

    /// Places the Vessel nodes where the inputs put them: each one at its input (nodes mode),
    /// or each body's nodes by its pose about its reference point (pose mode, place_bodies;
    /// `poses` from [`Instance::poses`]).
    fn place_vessels(&mut self, function: &str, poses: &[([f64; 3], Pose)]) -> Result<(), Failure> {
        let located =
            |e: crate::equilibrium::SolveError| Failure::error(format!("{function}: {e}"));
        match self.options.input_mode {
            InputMode::Nodes => {
                let index = &self.index;
                let positions: Vec<(usize, [f64; 3])> = index
                    .vessel_nodes
                    .iter()
                    .zip(&index.node_inputs)
                    .map(|(&v, inputs)| (v, inputs.map(|i| self.values[i])))
                    .collect();
                for (node, p) in positions {
                    self.equilibrium.set_position(node, p).map_err(located)?;
                }
            }
            InputMode::Pose => {
                let poses: Vec<Pose> = poses.iter().map(|&(_, p)| p).collect();
                place_bodies(&mut self.equilibrium, &poses).map_err(located)?;
            }
        }
        Ok(())
    }

    /// Each body's reference point (at zero pose, from its parameters) and pose (its inputs);
    /// in nodes mode the deck's reference points and zero poses.
    fn poses(&self) -> Vec<([f64; 3], Pose)> {
        let value = |i: Option<usize>| i.map_or(0.0, |i| self.values[i]);
        let system = self.equilibrium.system();
        system
            .bodies
            .iter()
            .enumerate()
            .map(|(b, body)| {
                let (Some(pose), Some(reference)) =
                    (self.index.pose.get(b), self.index.reference.get(b))
                else {
                    return (body.reference, Pose::default());
                };
                let reference =
                    [0, 1, 2].map(|a| reference[a].map_or(body.reference[a], |i| self.values[i]));
                (
                    reference,
                    Pose {
                        translation: [pose[0], pose[1], pose[2]].map(value),
                        rotation: [pose[3], pose[4], pose[5]].map(value),
                    },
                )
            })
            .collect()
    }

    /// Each body's reference point at its solved pose (its moments are about it).
    pub(super) fn references_now(&self) -> Vec<[f64; 3]> {
        self.solved_poses
            .iter()
            .map(|(reference, pose)| [0, 1, 2].map(|i| reference[i] + pose.translation[i]))
            .collect()
    }

    /// Solves for the current inputs unless the last solution already reflects them. On
    /// failure the last good solution stays and the result is Discard (Error if there is none).
    fn ensure_solved(&mut self, function: &str) -> Result<Status, Failure> {
        if self.solved {
            return Ok(Status::Ok);
        }
        if let Some(reason) = &self.failed {
            // Already tried at these inputs: say so again, without solving again.
            return Err(Failure {
                status: Status::Discard,
                message: format!(
                    "{function}: the outputs are the last good solution's; the current inputs \
                     could not be solved ({reason})"
                ),
            });
        }
        if self.rebuild {
            self.rebuild_system().map_err(|f| f.named(function))?;
        }
        let poses = self.poses();
        self.place_vessels(function, &poses)?;
        match self.equilibrium.solve() {
            Ok(s) => {
                self.solution = Some(s);
                self.solved = true;
                self.linearization = None;
                self.loads = None;
                self.solved_poses = poses;
                Ok(Status::Ok)
            }
            Err(e) => {
                if let Some(good) = &self.solution {
                    self.failed = Some(e.to_string());
                    // Put the vessel back where the kept solution has it, so the equilibrium
                    // (its warm start, the stiffness) is that solution's.
                    for node in self.equilibrium.system().vessel_nodes() {
                        let p = good.positions[node];
                        self.equilibrium
                            .set_position(node, p)
                            .map_err(|e| Failure::error(format!("{function}: {e}")))?;
                    }
                }
                let kept = if self.solution.is_some() {
                    "; the last good solution is kept"
                } else {
                    ""
                };
                Err(Failure {
                    status: if self.solution.is_some() {
                        Status::Discard
                    } else {
                        Status::Error
                    },
                    message: format!("{function}: the mooring could not be solved: {e}{kept}"),
                })
            }
        }
    }

    /// The part `need` of the linearisation at the last good solution, unless already there.
    pub(super) fn linearize(&mut self, function: &str, need: Need) -> Result<(), Failure> {
        let l = self
            .linearization
            .get_or_insert_with(Linearization::default);
        let missing = match need {
            Need::Nodes => l.nodes.is_none(),
            Need::Bodies => l.body.is_none(),
        };
        if !missing {
            return Ok(());
        }
        if self.solution.is_none() {
            return Err(Failure::error(format!(
                "{function}: there is no solution yet"
            )));
        }
        let stiffness = |e: crate::equilibrium::SolveError| {
            Failure::error(format!("{function}: stiffness: {e}"))
        };
        // The equilibrium's converged state is the last good solution's.
        match need {
            Need::Nodes => {
                let nodes = self
                    .equilibrium
                    .linearise()
                    .and_then(|l| l.node_stiffness())
                    .map_err(stiffness)?;
                self.linearization
                    .get_or_insert_with(Default::default)
                    .nodes = Some(nodes);
            }
            Need::Bodies => {
                let references = self.references_now();
                let body = self
                    .equilibrium
                    .linearise()
                    .and_then(|l| l.coupled_stiffness(&references))
                    .map_err(stiffness)?;
                self.linearization.get_or_insert_with(Default::default).body = Some(body);
            }
        }
        Ok(())
    }

    /// fmi2GetReal. Parameters and inputs read back their values; outputs come from a solve
    /// at the current inputs (made now if needed). If the current inputs cannot be solved, the
    /// outputs are the last good solution's with `solver.ok` false: fmi2Warning (logged) when
    /// this read made the failed solve, fmi2OK when the failure was already reported.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<Status, Failure> {
        self.read_values("fmi2GetReal", VarType::Real, vrs, out)
    }

    /// fmi2GetInteger (`solver.on_failure`, `solver.iterations`).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<Status, Failure> {
        let mut values = vec![0.0; vrs.len()];
        let status = self.read_values("fmi2GetInteger", VarType::Integer, vrs, &mut values)?;
        for (slot, v) in out.iter_mut().zip(values) {
            *slot = v.clamp(i32::MIN as f64, i32::MAX as f64) as i32;
        }
        Ok(status)
    }

    /// fmi2GetBoolean (`solver.ok`).
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<Status, Failure> {
        let mut values = vec![0.0; vrs.len()];
        let status = self.read_values("fmi2GetBoolean", VarType::Boolean, vrs, &mut values)?;
        for (slot, v) in out.iter_mut().zip(values) {
            *slot = v != 0.0;
        }
        Ok(status)
    }

    fn read_values(
        &mut self,
        function: &str,
        kind: VarType,
        vrs: &[u32],
        out: &mut [f64],
    ) -> Result<Status, Failure> {
        let F = function;
        self.require(
            F,
            &[
                Phase::InitializationMode,
                Phase::StepComplete,
                Phase::Terminated,
            ],
        )?;
        let mut needs_solution = false;
        let mut needs_stiffness = false;
        for &vr in vrs {
            let v = self.variable_of(F, vr, kind)?;
            if v.causality == Causality::Output {
                needs_solution = true;
                needs_stiffness |= matches!(v.binding, Binding::Stiffness { .. });
            }
        }
        let mut status = Status::Ok;
        if needs_solution && self.phase != Phase::Terminated {
            status = self.solve_for_read(F)?;
        }
        if needs_solution && self.solution.is_none() {
            return Err(Failure::error(format!("{F}: there is no solution yet")));
        }
        if needs_stiffness {
            let need = match self.options.input_mode {
                InputMode::Nodes => Need::Nodes,
                InputMode::Pose => Need::Bodies,
            };
            self.linearize(F, need)?;
        }
        let needs_loads = vrs.iter().any(|&vr| {
            matches!(
                self.variables[vr as usize - 1].binding,
                Binding::VesselLoad { .. } | Binding::BodyLoad { .. }
            )
        });
        if needs_loads && self.loads.is_none() {
            let s = self.solution.as_ref().expect("checked above");
            let system = self.equilibrium.system();
            let forces = s.line_forces(system);
            let bodies = if self.options.input_mode == InputMode::Pose {
                body_loads(s, system, &self.references_now())
            } else {
                Vec::new()
            };
            self.loads = Some((forces, bodies));
        }
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            *slot = self.value(vr as usize - 1);
        }
        Ok(status)
    }

    /// Solves at the current inputs for a read (fmi2Get*, directional derivatives): Ok, or
    /// Warning (logged) if this solve failed and the last good solution stands in; Ok again
    /// on later reads of the same failed inputs (`solver.ok` says it); Error if there is no
    /// good solution at all.
    pub(super) fn solve_for_read(&mut self, function: &str) -> Result<Status, Failure> {
        let reported = self.failed.is_some();
        match self.ensure_solved(function) {
            Ok(status) => Ok(status),
            Err(f) if f.status == Status::Error => Err(f),
            Err(_) if reported => Ok(Status::Ok),
            Err(f) => {
                let message = format!("{}; solver.ok is false", f.message);
                self.log(Status::Warning, &message);
                Ok(Status::Warning)
            }
        }
    }

    /// The value of variable `index` (0-based) from the values and the last solution.
    fn value(&self, index: usize) -> f64 {
        let v = &self.variables[index];
        if v.causality != Causality::Output {
            return self.values[index];
        }
        let s = self.solution.as_ref().expect("checked by get_real");
        match v.binding {
            Binding::VesselLoad { node, axis } => {
                self.loads.as_ref().expect("computed by get_real").0[node][axis]
            }
            Binding::Line { element, quantity } => {
                let x = &s.elements[element].solution;
                match quantity {
                    LineQuantity::FairleadTension => x.fairlead_tension(),
                    LineQuantity::AnchorTension => x.anchor_tension(),
                    LineQuantity::H => x.H,
                    LineQuantity::V => x.V,
                    LineQuantity::LayLength => x.LB,
                }
            }
            Binding::NodePosition { node, axis } => s.positions[node][axis],
            Binding::SolvedLength { element } => s.elements[element].L,
            Binding::Stiffness { row, col } => {
                let l = self.linearization.as_ref().expect("checked by get_real");
                match (&l.body, &l.nodes) {
                    (Some(body), _) if self.options.input_mode == InputMode::Pose => {
                        body.entry(row, col)
                    }
                    (_, Some(nodes)) => nodes.matrix[row][col],
                    _ => unreachable!("linearized by get_real"),
                }
            }
            Binding::BodyLoad { dof } => {
                self.loads.as_ref().expect("computed by get_real").1[dof / 6][dof % 6]
            }
            Binding::Iterations => s.iterations as f64,
            Binding::Residual => s.residual,
            Binding::Ok => (self.solved && self.failed.is_none()) as u8 as f64,
            _ => self.values[index],
        }
    }

    /// fmi2DoStep: the quasi-static mooring has no state of its own in time; each step solves
    /// at the current inputs (warm-started), unless they did not change. A pose that cannot be
    /// solved: with `solver.on_failure` = stop, fmi2Discard with fmi2Terminated set and the
    /// last successful time at the start of this step; with hold, fmi2Warning and the step
    /// completes. Either way the outputs hold the last good solution and `solver.ok` is false.
    pub fn do_step(&mut self, current: f64, step: f64) -> Result<Status, Failure> {
        const F: &str = "fmi2DoStep";
        self.require(F, &[Phase::StepComplete])?;
        if !(current.is_finite() && step.is_finite() && step >= 0.0) {
            return Err(Failure::error(format!(
                "{F}: currentCommunicationPoint {current} and communicationStepSize {step} \
                 must be finite, the step >= 0"
            )));
        }
        match self.ensure_solved(F) {
            Ok(status) => {
                self.terminated = false;
                self.time = current + step;
                Ok(status)
            }
            Err(f) if f.status == Status::Error => Err(f),
            Err(f) => match self.on_failure() {
                OnFailure::Stop => {
                    self.terminated = true;
                    self.time = current;
                    Err(Failure {
                        status: Status::Discard,
                        message: format!(
                            "{} (step from t = {current} s); solver.on_failure = 1 (stop): \
                             fmi2Terminated is set, the last successful time is {current} s",
                            f.message
                        ),
                    })
                }
                OnFailure::Hold => {
                    self.terminated = false;
                    self.time = current + step;
                    self.log(
                        Status::Warning,
                        &format!(
                            "{} (step from t = {current} s); solver.on_failure = 2 (hold): the \
                             outputs hold the last good solution, solver.ok is false",
                            f.message
                        ),
                    );
                    Ok(Status::Warning)
                }
            },
        }
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): whether a step failed with on_failure = stop.
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime) [s].
    pub fn last_successful_time(&self) -> f64 {
        self.time
    }

    /// fmi2GetFMUstate.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            guid: self.guid.clone(),
            phase: self.phase,
            time: self.time,
            values: self.values.clone(),
            warm: self.equilibrium.warm_state(),
            solution: self.solution.clone(),
            solved: self.solved,
            solved_poses: self.solved_poses.clone(),
        }
    }

    /// fmi2SetFMUstate: everything as it was, including the state-machine phase (masters may
    /// restore into a fresh instance).
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<Status, Failure> {
        if snapshot.guid != self.guid {
            return Err(Failure::error(format!(
                "fmi2SetFMUstate: the state belongs to another FMU (saved by GUID {}, this FMU \
                 is {})",
                snapshot.guid, self.guid
            )));
        }
        if !self.fits(snapshot) {
            return Err(Failure::error(
                "fmi2SetFMUstate: the state's arrays do not fit this FMU",
            ));
        }
        if snapshot.values.len() != self.values.len() {
            return Err(Failure::error(
                "fmi2SetFMUstate: the state belongs to a different FMU (variable count differs)",
            ));
        }
        let parameters_differ = self
            .variables
            .iter()
            .zip(self.values.iter().zip(&snapshot.values))
            .any(|(v, (a, b))| v.causality == Causality::Parameter && a != b);
        self.values = snapshot.values.clone();
        if parameters_differ || self.rebuild {
            self.rebuild_system()
                .map_err(|f| f.named("fmi2SetFMUstate"))?;
        }
        self.equilibrium.restore(snapshot.warm.clone());
        self.phase = snapshot.phase;
        self.time = snapshot.time;
        self.solution = snapshot.solution.clone();
        self.solved = snapshot.solved;
        self.solved_poses = snapshot.solved_poses.clone();
        self.failed = None;
        self.terminated = false;
        self.linearization = None;
        self.loads = None;
        Ok(Status::Ok)
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Checks that a snapshot's arrays fit this instance (for deserialized states).
    pub fn fits(&self, snapshot: &Snapshot) -> bool {
        let system = self.equilibrium.system();
        snapshot.values.len() == self.values.len()
            && snapshot.warm.positions.len() == system.nodes.len()
            && snapshot.warm.lengths.len() == system.elements.len()
            && snapshot.warm.guesses.len() == system.elements.len()
            && snapshot.solved_poses.len() == system.bodies.len()
            && snapshot
                .solution
                .as_ref()
                .is_none_or(|s| s.elements.len() == system.elements.len())
    }

    /// The FMU's GUID.
    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// The code of a phase, for serialization.
    pub fn phase_code(phase: Phase) -> u8 {
        phase.code()
    }

    /// A phase from its code.
    pub fn phase_from_code(code: u8) -> Option<Phase> {
        Phase::from_code(code)
    }
}

/// The global angular-velocity axis of Euler angle `k` (0 roll, 1 pitch, 2 yaw) for
/// R = Rz(yaw) Ry(pitch) Rx(roll): roll turns about Rz Ry e_x, pitch about Rz e_y, yaw about e_z.
pub(super) fn euler_rate_axis(pose: &Pose, k: usize) -> [f64; 3] {
    let [_, pitch, yaw] = pose.rotation;
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    match k {
        0 => [cy * cp, sy * cp, -sp],
        1 => [-sy, cy, 0.0],
        _ => [0.0, 0.0, 1.0],
    }
}

/// Each body's reference point from the deck and a zero pose.
fn zero_poses(system: &System) -> Vec<([f64; 3], Pose)> {
    system
        .bodies
        .iter()
        .map(|b| (b.reference, Pose::default()))
        .collect()
}

/// Physical limits of parameters that would otherwise fail deep in the solver.
fn check_parameter(v: &Variable, value: f64) -> Result<(), String> {
    match v.binding {
        Binding::Depth | Binding::Rho | Binding::Gravity | Binding::Length { .. }
            if value <= 0.0 =>
        {
            Err(format!("{} must be positive, got {value}", v.name))
        }
        Binding::OnFailure if OnFailure::from_code(value).is_none() => Err(format!(
            "{} must be 1 (stop) or 2 (hold), got {value}",
            v.name
        )),
        _ => Ok(()),
    }
}
