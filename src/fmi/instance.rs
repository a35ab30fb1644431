//! The FMI shell of one FMU instance, in safe Rust: its name, GUID, logger and phase around
//! the [`Model`] (values, system, solution, caches). `export.rs` turns C calls into calls of
//! these methods; nothing here knows about pointers.
//!
//! Every call goes through [`Instance::run`]: the phase table (`phase.rs`) says whether the
//! call is allowed now (else fmi2Error, logged by `export.rs`, and nothing changes); the call
//! runs with panics caught (a panic is fmi2Error and puts the instance into the Error phase);
//! what the model noted goes to the master's logger; and the worst status of the call decides
//! the next phase (`Call::next`). A pose that cannot be solved keeps the last good solution
//! and sets `solver.ok` false; with `solver.on_failure` = 1 (stop) fmi2DoStep is then
//! fmi2Discard and the instance is in StepFailed (fmi2Terminated true, fmi2DoStep refused
//! until fmi2SetFMUstate or fmi2Reset); with 2 (hold) fmi2Warning and 3 (hold quietly) fmi2OK,
//! and the run goes on. Bad arguments are fmi2Error, logged, and change nothing.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

pub use super::model::{build_system, build_system_reporting, Snapshot};
use super::model::{Model, Note};
use super::phase::Outcome;
pub use super::phase::{Call, Failure, Phase, Status};
use super::variables::{self, BuildOptions, OnFailure, VarType};
use crate::deck::{self, Deck};

/// The master's logger: (status, category, message).
pub type Logger = Box<dyn FnMut(Status, &str, &str) + Send>;

/// The log category of the deck's warnings, logged at fmi2Instantiate with status fmi2OK.
pub const DECK_WARNING_CATEGORY: &str = "logWarning";

/// What a call hands back, and the status that decides the next phase.
pub trait Reported {
    fn status(&self) -> Status;
}

impl Reported for Status {
    fn status(&self) -> Status {
        *self
    }
}

impl Reported for Snapshot {
    fn status(&self) -> Status {
        Status::Ok
    }
}

pub struct Instance {
    name: String,
    /// The FMU's GUID (checked at fmi2Instantiate; saved states carry it).
    guid: String,
    logger: Logger,
    logging_on: bool,
    phase: Phase,
    /// The start of the step that failed in stop mode [s]: fmi2Terminated is true, and
    /// fmi2DoStep is refused naming it (cleared by fmi2SetFMUstate and fmi2Reset).
    failed_step: Option<f64>,
    pub(super) model: Model,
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
        let mut logger = logger;
        // The deck's warnings, as `msqs fmu` and `msqs solve` print them: status fmi2OK (the
        // instance is usable), category logWarning. A message with status fmi2OK is debug
        // logging in FMI 2.0, so only with loggingOn: a master that did not ask for it may
        // not be ready for a logger call at fmi2Instantiate (fmpy 0.3.32's default callbacks
        // forward to the Python logger registered last in the process, which may be freed).
        if logging_on {
            for warning in &warnings {
                logger(
                    Status::Ok,
                    DECK_WARNING_CATEGORY,
                    &format!("{}: {warning}", options.deck_file),
                );
            }
        }
        Ok(Instance {
            name: name.to_string(),
            guid: guid.to_string(),
            logger,
            logging_on,
            phase: Phase::Instantiated,
            failed_step: None,
            model: Model::new(deck, options, system, variables),
        })
    }

    /// Runs `body` as fmi2 function `call`: refused (fmi2Error, nothing changed) if the phase
    /// table does not allow it now; panics caught (fmi2Error, and the instance is in the Error
    /// phase); the model's notes logged; the phase moved on by the outcome. Public for tests
    /// (a call that panics); the entry points are the methods below.
    #[doc(hidden)]
    pub fn run<R: Reported>(
        &mut self,
        call: Call,
        body: impl FnOnce(&mut Instance) -> Result<R, Failure>,
    ) -> Result<R, Failure> {
        if !call.allowed_in(self.phase) {
            return Err(self.refusal(call));
        }
        let result = catch_unwind(AssertUnwindSafe(|| body(&mut *self)));
        for note in std::mem::take(&mut self.model.notes) {
            self.log_note(note);
        }
        match result {
            Ok(result) => {
                let status = result.as_ref().map_or_else(|f| f.status, R::status);
                self.phase = call.next(self.phase, Outcome::Returned(status));
                result
            }
            Err(_) => {
                self.phase = call.next(self.phase, Outcome::Panicked);
                Err(Failure::error(format!(
                    "{}: internal error (a bug in msqs; please report it); the instance is in \
                     the error state: fmi2SetFMUstate, fmi2Reset or fmi2FreeInstance",
                    call.name()
                )))
            }
        }
    }

    /// Why `call` is refused in the current phase.
    fn refusal(&self, call: Call) -> Failure {
        let mut message = format!(
            "{} is not allowed in the {} state",
            call.name(),
            self.phase.name()
        );
        if let (Phase::StepFailed, Some(t)) = (self.phase, self.failed_step) {
            message.push_str(&format!(
                ": the step from t = {t} s failed (solver.on_failure = 1, stop); restore a state \
                 with fmi2SetFMUstate or call fmi2Reset"
            ));
        }
        Failure::error(message)
    }

    /// Puts the instance into the Error phase (a panic caught outside [`Instance::run`]).
    pub(super) fn fail(&mut self) {
        self.phase = Phase::Error;
    }

    /// Switches the first-order predictor of the warm re-solves (on by default). Not an FMI
    /// variable: `msqs bench` turns it off to measure what it saves.
    #[doc(hidden)]
    pub fn set_predictor(&mut self, on: bool) {
        self.model.set_predictor(on);
    }

    /// Sets the outer and element solver tolerances (default: the deck's and 1e-9). Not an
    /// FMI variable: tests set it to difference the FMU's outputs to more digits.
    #[doc(hidden)]
    pub fn set_tolerance(&mut self, tolerance: f64) {
        self.model.set_tolerance(tolerance);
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
        self.log_note(Note {
            status,
            category,
            message: message.to_string(),
        });
    }

    /// Logs a note of the model: always, unless it is plain information (`logInfo`) and debug
    /// logging is off. A warning of hold-quietly mode has status fmi2OK and is logged.
    fn log_note(&mut self, note: Note) {
        if note.status != Status::Ok || note.category != "logInfo" || self.logging_on {
            (self.logger)(note.status, note.category, &note.message);
        }
    }

    pub fn set_debug_logging(&mut self, on: bool) -> Result<Status, Failure> {
        self.run(Call::SetDebugLogging, |i| {
            i.logging_on = on;
            Ok(Status::Ok)
        })
    }

    pub fn setup_experiment(&mut self, start_time: f64) -> Result<Status, Failure> {
        self.run(Call::SetupExperiment, |i| {
            if !start_time.is_finite() {
                return Err(Failure::error(format!(
                    "fmi2SetupExperiment: startTime {start_time} is not finite"
                )));
            }
            i.model.time = start_time;
            Ok(Status::Ok)
        })
    }

    pub fn enter_initialization_mode(&mut self) -> Result<Status, Failure> {
        self.run(Call::EnterInitializationMode, |_| Ok(Status::Ok))
    }

    /// Leaves initialization with a solved system: a deck that cannot be solved at the start
    /// values is an error here.
    pub fn exit_initialization_mode(&mut self) -> Result<Status, Failure> {
        self.run(Call::ExitInitializationMode, |i| {
            i.model
                .ensure_solved("fmi2ExitInitializationMode")
                .map_err(|f| Failure::error(f.message))
        })
    }

    pub fn terminate(&mut self) -> Result<Status, Failure> {
        self.run(Call::Terminate, |_| Ok(Status::Ok))
    }

    /// fmi2Reset: back to the start values, as after fmi2Instantiate.
    pub fn reset(&mut self) -> Result<Status, Failure> {
        self.run(Call::Reset, |i| {
            i.failed_step = None;
            i.model.reset()
        })
    }

    /// fmi2SetReal: all values are checked (finite, settable now) before any is applied.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Status, Failure> {
        self.set_values(Call::SetReal, VarType::Real, vrs, values)
    }

    /// fmi2SetInteger (`solver.on_failure`).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<Status, Failure> {
        let values: Vec<f64> = values.iter().map(|&v| v as f64).collect();
        self.set_values(Call::SetInteger, VarType::Integer, vrs, &values)
    }

    /// fmi2SetBoolean: this FMU has no Boolean parameter or input.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<Status, Failure> {
        let values: Vec<f64> = values.iter().map(|&v| v as u8 as f64).collect();
        self.set_values(Call::SetBoolean, VarType::Boolean, vrs, &values)
    }

    fn set_values(
        &mut self,
        call: Call,
        kind: VarType,
        vrs: &[u32],
        values: &[f64],
    ) -> Result<Status, Failure> {
        self.run(call, |i| {
            let phase = i.phase;
            i.model.set_values(call.name(), kind, vrs, values, phase)
        })
    }

    /// fmi2GetReal. Parameters and inputs read back their values; outputs come from a solve
    /// at the current inputs (made now if needed). If the current inputs cannot be solved, the
    /// outputs are the last good solution's with `solver.ok` false: fmi2Warning (logged) when
    /// this read made the failed solve (fmi2OK in hold-quietly mode), fmi2OK when the failure
    /// was already reported.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<Status, Failure> {
        self.read_values(Call::GetReal, VarType::Real, vrs, out)
    }

    /// fmi2GetInteger (`solver.on_failure`, `solver.iterations`).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<Status, Failure> {
        let mut values = vec![0.0; vrs.len()];
        let status = self.read_values(Call::GetInteger, VarType::Integer, vrs, &mut values)?;
        for (slot, v) in out.iter_mut().zip(values) {
            *slot = v.clamp(i32::MIN as f64, i32::MAX as f64) as i32;
        }
        Ok(status)
    }

    /// fmi2GetBoolean (`solver.ok`).
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<Status, Failure> {
        let mut values = vec![0.0; vrs.len()];
        let status = self.read_values(Call::GetBoolean, VarType::Boolean, vrs, &mut values)?;
        for (slot, v) in out.iter_mut().zip(values) {
            *slot = v != 0.0;
        }
        Ok(status)
    }

    /// Reads values; after fmi2Terminate without solving again.
    fn read_values(
        &mut self,
        call: Call,
        kind: VarType,
        vrs: &[u32],
        out: &mut [f64],
    ) -> Result<Status, Failure> {
        self.run(call, |i| {
            let solve = i.phase != Phase::Terminated;
            i.model.read_values(call.name(), kind, vrs, out, solve)
        })
    }

    /// What a failed pose does (`solver.on_failure`).
    pub fn on_failure(&self) -> OnFailure {
        self.model.on_failure()
    }

    /// fmi2DoStep (see [`Model::do_step`]): fmi2Discard in stop mode leaves the instance in
    /// StepFailed.
    pub fn do_step(&mut self, current: f64, step: f64) -> Result<Status, Failure> {
        self.run(Call::DoStep, |i| {
            let outcome = i.model.do_step(current, step);
            if matches!(&outcome, Err(f) if f.status == Status::Discard) {
                i.failed_step = Some(current);
            }
            outcome
        })
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): whether a step failed with on_failure = stop
    /// (and no state was restored since).
    pub fn terminated(&self) -> bool {
        self.failed_step.is_some()
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime) [s]: the end of the last step, or the start
    /// of the step that failed.
    pub fn last_successful_time(&self) -> f64 {
        self.model.time
    }

    /// fmi2GetFMUstate.
    pub fn snapshot(&mut self) -> Result<Snapshot, Failure> {
        self.run(Call::GetFMUstate, |i| {
            Ok(i.model.snapshot(&i.guid, i.phase))
        })
    }

    /// fmi2SetFMUstate: everything as it was, including the state-machine phase (masters may
    /// restore into a fresh instance). From the Error phase the system is rebuilt anew.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<Status, Failure> {
        self.run(Call::SetFMUstate, |i| {
            if snapshot.guid != i.guid {
                return Err(Failure::error(format!(
                    "fmi2SetFMUstate: the state belongs to another FMU (saved by GUID {}, this \
                     FMU is {})",
                    snapshot.guid, i.guid
                )));
            }
            let after_panic = i.phase == Phase::Error;
            i.model.restore(snapshot, after_panic)?;
            i.phase = snapshot.phase;
            i.failed_step = (snapshot.phase == Phase::StepFailed).then_some(snapshot.time);
            Ok(Status::Ok)
        })
    }

    /// fmi2GetDirectionalDerivative (see `derivatives.rs`).
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<Status, Failure> {
        self.run(Call::GetDirectionalDerivative, |i| {
            let phase = i.phase;
            i.model
                .directional_derivative(unknowns, knowns, dv_known, dv_unknown, phase)
        })
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Checks that a snapshot's arrays fit this instance (for deserialized states).
    pub fn fits(&self, snapshot: &Snapshot) -> bool {
        self.model.fits(snapshot)
    }

    /// The FMU's GUID.
    pub fn guid(&self) -> &str {
        &self.guid
    }
}
