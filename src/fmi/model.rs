//! The model behind an FMU instance, in safe Rust and without the FMI shell: the values of the
//! variables, the system and its last good solution, and the caches of what was computed from
//! it. It is plain data (`Clone`): the central differences of `derivatives.rs` re-solve a
//! copy. The shell (`instance.rs`) owns the phase, the logger and the name, and checks which
//! call is allowed when; the model only says what happened (`Failure`s, and `notes` for the
//! logger).
//!
//! Behaviour: outputs always reflect the latest inputs (direct feedthrough: reading an output
//! after fmi2SetReal re-solves if needed); nothing is recomputed that is not needed (no re-solve
//! when inputs did not change; the stiffness only when a `K` output or a directional derivative
//! is read). A pose that cannot be solved keeps the last good solution (the next step starts
//! from it) and sets `solver.ok` false; what fmi2DoStep returns then is `solver.on_failure`'s
//! ([`OnFailure`]). Bad arguments are fmi2Error and change nothing.

use super::phase::{Failure, Phase, Status};
use super::variables::{
    Binding, BuildOptions, Causality, InputMode, LineQuantity, OnFailure, VarType, Variability,
    Variable,
};
use crate::body::{body_loads, place_bodies, CoupledStiffness};
use crate::deck::Deck;
use crate::equilibrium::{Equilibrium, Solution, WarmState};
use crate::model::{EnvironmentSettings, System};
use crate::stiffness::NodeStiffness;
use crate::vessel::Pose;

/// The line forces at each node and each body's 6-DOF load.
pub(super) type Loads = (Vec<[f64; 3]>, Vec<[f64; 6]>);

/// The linearisation at the current solution, computed on demand, each part when first needed.
#[derive(Default, Clone)]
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

/// Every variable's start value (0 for outputs), by value reference - 1.
fn start_values(variables: &[Variable]) -> Vec<f64> {
    variables.iter().map(|v| v.start.unwrap_or(0.0)).collect()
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

/// A message for the master's logger: (status, category, text).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Note {
    pub(super) status: Status,
    pub(super) category: &'static str,
    pub(super) message: String,
}

/// The model: everything that determines the outputs.
#[derive(Clone)]
pub(super) struct Model {
    pub(super) index: InputIndex,
    pub(super) deck: Deck,
    pub(super) options: BuildOptions,
    pub(super) variables: Vec<Variable>,
    pub(super) values: Vec<f64>,
    pub(super) equilibrium: Equilibrium,
    /// Whether warm solves use the first-order predictor (see [`Model::set_predictor`]).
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
    /// The end of the last completed step, or the start of the step that failed [s].
    pub(super) time: f64,
    /// Outer tolerance override for internal re-solves (central differences).
    pub(super) tolerance: Option<f64>,
    /// What the shell is to log after the call.
    pub(super) notes: Vec<Note>,
}

impl Model {
    /// The model of `system` at the variables' start values.
    pub(super) fn new(
        deck: Deck,
        options: BuildOptions,
        system: System,
        variables: Vec<Variable>,
    ) -> Model {
        let values = start_values(&variables);
        Model {
            index: InputIndex::new(&system, &variables),
            deck,
            options,
            values,
            variables,
            solved_poses: zero_poses(&system),
            equilibrium: Equilibrium::new(system),
            predictor: true,
            solution: None,
            solved: false,
            rebuild: false,
            linearization: None,
            loads: None,
            failed: None,
            time: 0.0,
            tolerance: None,
            notes: Vec::new(),
        }
    }

    /// A message for the logger, sent by the shell after the call.
    pub(super) fn note(&mut self, status: Status, category: &'static str, message: String) {
        self.notes.push(Note {
            status,
            category,
            message,
        });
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

    /// fmi2Reset: back to the start values, as after fmi2Instantiate.
    pub(super) fn reset(&mut self) -> Result<Status, Failure> {
        let system = build_system(&self.deck, &self.options).map_err(Failure::error)?;
        let mut fresh = Model::new(
            self.deck.clone(),
            self.options.clone(),
            system,
            std::mem::take(&mut self.variables),
        );
        fresh.set_predictor(self.predictor);
        if let Some(tolerance) = self.tolerance {
            fresh.set_tolerance(tolerance);
        }
        *self = fresh;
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

    /// fmi2Set*: all values are checked (finite, settable in `phase`, within bounds) before
    /// any is applied. A fixed parameter is settable only before fmi2ExitInitializationMode.
    pub(super) fn set_values(
        &mut self,
        function: &str,
        kind: VarType,
        vrs: &[u32],
        values: &[f64],
        phase: Phase,
    ) -> Result<Status, Failure> {
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.variable_of(function, vr, kind)?;
            let fixed = v.variability == Variability::Fixed;
            match v.causality {
                Causality::Output => {
                    return Err(Failure::error(format!(
                        "{function}: {} is an output and cannot be set",
                        v.name
                    )))
                }
                Causality::Parameter if phase == Phase::StepComplete && fixed => {
                    return Err(Failure::error(format!(
                        "{function}: {} is a fixed parameter; it can be set only before \
                         fmi2ExitInitializationMode",
                        v.name
                    )))
                }
                _ => {}
            }
            if !value.is_finite() {
                return Err(Failure::error(format!(
                    "{function}: {} = {value} is not finite; the value was refused and nothing changed",
                    v.name
                )));
            }
            if let Err(message) = check_parameter(v, value) {
                return Err(Failure::error(format!("{function}: {message}")));
            }
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let index = vr as usize - 1;
            if self.values[index] != value {
                self.values[index] = value;
                if self.variables[index].variability == Variability::Tunable {
                    continue; // `solver.on_failure`: what a failed step returns, not the solution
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
        for (element, length) in lengths {
            system.elements[element].properties.L = length;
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
    pub(super) fn ensure_solved(&mut self, function: &str) -> Result<Status, Failure> {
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
        // The equilibrium's converged state is the last good solution's.
        let stiffness = |e: crate::equilibrium::SolveError| {
            Failure::error(format!("{function}: stiffness: {e}"))
        };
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

    /// fmi2Get*: parameters and inputs read back their values; outputs come from a solve at
    /// the current inputs (made now if needed and `solve`: not after fmi2Terminate). If the
    /// current inputs cannot be solved, the outputs are the last good solution's with
    /// `solver.ok` false (see [`Model::solve_for_read`]).
    pub(super) fn read_values(
        &mut self,
        function: &str,
        kind: VarType,
        vrs: &[u32],
        out: &mut [f64],
        solve: bool,
    ) -> Result<Status, Failure> {
        let mut needs_solution = false;
        let mut needs_stiffness = false;
        for &vr in vrs {
            let v = self.variable_of(function, vr, kind)?;
            if v.causality == Causality::Output {
                needs_solution = true;
                needs_stiffness |= matches!(v.binding, Binding::Stiffness { .. });
            }
        }
        let mut status = Status::Ok;
        if needs_solution && solve {
            status = self.solve_for_read(function)?;
        }
        if needs_solution && self.solution.is_none() {
            return Err(Failure::error(format!(
                "{function}: there is no solution yet"
            )));
        }
        if needs_stiffness {
            let need = match self.options.input_mode {
                InputMode::Nodes => Need::Nodes,
                InputMode::Pose => Need::Bodies,
            };
            self.linearize(function, need)?;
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
    /// Warning (logged) if this solve failed and the last good solution stands in (Ok, logged
    /// as a warning, with `solver.on_failure` = 3, hold quietly); Ok again on later reads of the
    /// same failed inputs (`solver.ok` says it); Error if there is no good solution at all.
    pub(super) fn solve_for_read(&mut self, function: &str) -> Result<Status, Failure> {
        let reported = self.failed.is_some();
        match self.ensure_solved(function) {
            Ok(status) => Ok(status),
            Err(f) if f.status == Status::Error => Err(f),
            Err(_) if reported => Ok(Status::Ok),
            Err(f) => {
                let message = format!("{}; solver.ok is false", f.message);
                let status = match self.on_failure() {
                    OnFailure::HoldQuietly => Status::Ok,
                    OnFailure::Stop | OnFailure::Hold => Status::Warning,
                };
                self.note(status, "logStatusWarning", message);
                Ok(status)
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

    /// fmi2DoStep from `current` over `step` [s]: the quasi-static mooring has no state of its
    /// own in time; each step solves at the current inputs (warm-started), unless they did not
    /// change. The step must start where the last one ended (within a relative 1e-9: masters
    /// add their times up differently). A pose that cannot be solved does what
    /// `solver.on_failure` says ([`Model::failed_step`]).
    pub(super) fn do_step(&mut self, current: f64, step: f64) -> Result<Status, Failure> {
        const F: &str = "fmi2DoStep";
        if !(current.is_finite() && step.is_finite() && step >= 0.0) {
            return Err(Failure::error(format!(
                "{F}: currentCommunicationPoint {current} and communicationStepSize {step} \
                 must be finite, the step >= 0"
            )));
        }
        let tolerance = 1e-9 * current.abs().max(self.time.abs()).max(step);
        if (current - self.time).abs() > tolerance {
            return Err(Failure::error(format!(
                "{F}: currentCommunicationPoint {current} s is not the end of the previous \
                 step, {} s (steps follow each other; to go back in time, restore a state with \
                 fmi2SetFMUstate)",
                self.time
            )));
        }
        match self.ensure_solved(F) {
            Ok(status) => {
                self.time = current + step;
                Ok(status)
            }
            Err(f) if f.status == Status::Error => Err(f),
            Err(f) => self.failed_step(f, current, step),
        }
    }

    /// A step whose pose could not be solved (`f`: why). Stop: fmi2Discard, the last successful
    /// time at the start of the step (the shell moves to StepFailed); hold: fmi2Warning, the
    /// step completes; hold quietly: fmi2OK, the step completes, the reason logged as a
    /// warning with status fmi2OK. The outputs hold the last good solution, `solver.ok` false.
    fn failed_step(&mut self, f: Failure, current: f64, step: f64) -> Result<Status, Failure> {
        let mode = self.on_failure();
        let why = format!(
            "{} (step from t = {current} s); solver.on_failure = {} ({})",
            f.message,
            mode as i32,
            mode.name()
        );
        if mode == OnFailure::Stop {
            self.time = current;
            return Err(Failure {
                status: Status::Discard,
                message: format!(
                    "{why}: fmi2Terminated is set, the last successful time is {current} s; \
                     fmi2DoStep is refused until fmi2SetFMUstate or fmi2Reset"
                ),
            });
        }
        self.time = current + step;
        let status = if mode == OnFailure::Hold {
            Status::Warning
        } else {
            Status::Ok
        };
        self.note(
            status,
            "logStatusWarning",
            format!("{why}: the outputs hold the last good solution, solver.ok is false"),
        );
        Ok(status)
    }

    /// A saved state (the shell adds its GUID and phase).
    pub(super) fn snapshot(&self, guid: &str, phase: Phase) -> Snapshot {
        Snapshot {
            guid: guid.to_string(),
            phase,
            time: self.time,
            values: self.values.clone(),
            warm: self.equilibrium.warm_state(),
            solution: self.solution.clone(),
            solved: self.solved,
            solved_poses: self.solved_poses.clone(),
        }
    }

    /// Everything as `snapshot` has it (its phase is the shell's); the system rebuilt if its
    /// parameters differ, or if `rebuild` (after a panic, nothing of the old one is kept).
    pub(super) fn restore(&mut self, snapshot: &Snapshot, rebuild: bool) -> Result<(), Failure> {
        if !self.fits(snapshot) {
            return Err(Failure::error(
                "fmi2SetFMUstate: the state's arrays do not fit this FMU",
            ));
        }
        let parameters_differ = self
            .variables
            .iter()
            .zip(self.values.iter().zip(&snapshot.values))
            .any(|(v, (a, b))| v.causality == Causality::Parameter && a != b);
        self.values = snapshot.values.clone();
        if parameters_differ || rebuild || self.rebuild {
            self.rebuild_system()
                .map_err(|f| f.named("fmi2SetFMUstate"))?;
        }
        self.equilibrium.restore(snapshot.warm.clone());
        self.time = snapshot.time;
        self.solution = snapshot.solution.clone();
        self.solved = snapshot.solved;
        self.solved_poses = snapshot.solved_poses.clone();
        self.failed = None;
        self.linearization = None;
        self.loads = None;
        self.notes.clear();
        Ok(())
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
        _ if v.min.is_some_and(|min| value < min) || v.max.is_some_and(|max| value > max) => {
            let range = match v.binding {
                Binding::OnFailure => OnFailure::CHOICES.to_string(),
                _ => format!(
                    "{} .. {}",
                    v.min.unwrap_or(f64::MIN),
                    v.max.unwrap_or(f64::MAX)
                ),
            };
            Err(format!("{} must be {range}, got {value}", v.name))
        }
        _ => Ok(()),
    }
}
