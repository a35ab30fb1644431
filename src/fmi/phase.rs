//! The FMI 2.0 co-simulation state machine as data: the phases an instance can be in, every
//! fmi2 function that takes an instance, the table of which function is allowed in which phase
//! (FMI 2.0 section 4.2.4, without the asynchronous StepInProgress and StepCanceled, which
//! this FMU never enters), and the phase a call leaves the instance in, decided by the call
//! and the worst status it returned. [`Instance`](super::instance::Instance) checks the table
//! for every call in one place; the fuzz target uses the same table as its oracle.

/// Where the instance is in the FMI 2.0 co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    /// Initialized and stepping (also after a step that failed in hold mode).
    StepComplete,
    /// A step failed with `solver.on_failure` = 1 (stop): fmi2DoStep is refused until
    /// fmi2SetFMUstate or fmi2Reset.
    StepFailed,
    Terminated,
    /// A call panicked (a bug in msqs): only a restore, a reset or freeing the instance.
    Error,
}

/// Every phase, in code order (the codes of saved states).
pub const PHASES: [Phase; 6] = [
    Phase::Instantiated,
    Phase::InitializationMode,
    Phase::StepComplete,
    Phase::Terminated,
    Phase::StepFailed,
    Phase::Error,
];

impl Phase {
    /// How messages name the phase ("fmi2DoStep is not allowed in the terminated state").
    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::StepFailed => "step failed",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
        }
    }

    /// The code of the phase in a serialized state (states saved before StepFailed and Error
    /// existed keep their codes).
    pub fn code(self) -> u8 {
        PHASES.iter().position(|&p| p == self).expect("listed") as u8
    }

    pub fn from_code(code: u8) -> Option<Phase> {
        PHASES.get(code as usize).copied()
    }

    fn bit(self) -> u8 {
        1 << self.code()
    }
}

/// The fmi2 functions that take an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    FreeInstance,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

/// Every call, for the fuzz target and the tests.
pub const CALLS: [Call; 31] = [
    Call::SetDebugLogging,
    Call::SetupExperiment,
    Call::EnterInitializationMode,
    Call::ExitInitializationMode,
    Call::Terminate,
    Call::Reset,
    Call::FreeInstance,
    Call::GetReal,
    Call::GetInteger,
    Call::GetBoolean,
    Call::GetString,
    Call::SetReal,
    Call::SetInteger,
    Call::SetBoolean,
    Call::SetString,
    Call::GetFMUstate,
    Call::SetFMUstate,
    Call::FreeFMUstate,
    Call::SerializedFMUstateSize,
    Call::SerializeFMUstate,
    Call::DeSerializeFMUstate,
    Call::GetDirectionalDerivative,
    Call::SetRealInputDerivatives,
    Call::GetRealOutputDerivatives,
    Call::DoStep,
    Call::CancelStep,
    Call::GetStatus,
    Call::GetRealStatus,
    Call::GetIntegerStatus,
    Call::GetBooleanStatus,
    Call::GetStringStatus,
];

const I: u8 = 1 << 0; // Instantiated
const N: u8 = 1 << 1; // InitializationMode
const C: u8 = 1 << 2; // StepComplete
const T: u8 = 1 << 3; // Terminated
const F: u8 = 1 << 4; // StepFailed
const E: u8 = 1 << 5; // Error

impl Call {
    /// The C name of the function.
    pub fn name(self) -> &'static str {
        match self {
            Call::SetDebugLogging => "fmi2SetDebugLogging",
            Call::SetupExperiment => "fmi2SetupExperiment",
            Call::EnterInitializationMode => "fmi2EnterInitializationMode",
            Call::ExitInitializationMode => "fmi2ExitInitializationMode",
            Call::Terminate => "fmi2Terminate",
            Call::Reset => "fmi2Reset",
            Call::FreeInstance => "fmi2FreeInstance",
            Call::GetReal => "fmi2GetReal",
            Call::GetInteger => "fmi2GetInteger",
            Call::GetBoolean => "fmi2GetBoolean",
            Call::GetString => "fmi2GetString",
            Call::SetReal => "fmi2SetReal",
            Call::SetInteger => "fmi2SetInteger",
            Call::SetBoolean => "fmi2SetBoolean",
            Call::SetString => "fmi2SetString",
            Call::GetFMUstate => "fmi2GetFMUstate",
            Call::SetFMUstate => "fmi2SetFMUstate",
            Call::FreeFMUstate => "fmi2FreeFMUstate",
            Call::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Call::SerializeFMUstate => "fmi2SerializeFMUstate",
            Call::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Call::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Call::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Call::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Call::DoStep => "fmi2DoStep",
            Call::CancelStep => "fmi2CancelStep",
            Call::GetStatus => "fmi2GetStatus",
            Call::GetRealStatus => "fmi2GetRealStatus",
            Call::GetIntegerStatus => "fmi2GetIntegerStatus",
            Call::GetBooleanStatus => "fmi2GetBooleanStatus",
            Call::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The phases the call is allowed in, as bits of [`Phase::code`]. Values are read from
    /// initialization mode on (not in Error: after a panic they may be broken); inputs and
    /// parameters are set only before a step fails; states are saved in any regular phase and
    /// restored in any phase, Error included (FMI 2.0: the way back from an error); the status
    /// kinds once stepping has begun; fmi2CancelStep never, since no step is asynchronous.
    fn mask(self) -> u8 {
        match self {
            Call::SetDebugLogging | Call::Reset | Call::FreeInstance => I | N | C | F | T | E,
            Call::SetupExperiment | Call::EnterInitializationMode => I,
            Call::ExitInitializationMode => N,
            Call::Terminate => C | F,
            Call::GetReal | Call::GetInteger | Call::GetBoolean | Call::GetString => N | C | F | T,
            Call::GetDirectionalDerivative => N | C | F | T,
            Call::SetReal | Call::SetInteger | Call::SetBoolean | Call::SetString => I | N | C,
            Call::SetRealInputDerivatives => I | N | C,
            Call::GetFMUstate => I | N | C | F | T,
            Call::SetFMUstate
            | Call::FreeFMUstate
            | Call::SerializedFMUstateSize
            | Call::SerializeFMUstate
            | Call::DeSerializeFMUstate => I | N | C | F | T | E,
            Call::GetRealOutputDerivatives => C | F | T,
            Call::DoStep => C,
            Call::CancelStep => 0,
            Call::GetStatus
            | Call::GetRealStatus
            | Call::GetIntegerStatus
            | Call::GetBooleanStatus
            | Call::GetStringStatus => C | F | T,
        }
    }

    /// Whether the table allows the call in `phase`.
    pub fn allowed_in(self, phase: Phase) -> bool {
        self.mask() & phase.bit() != 0
    }

    /// The phase after the call returned `outcome` in `phase`. A call that succeeds (fmi2OK or
    /// fmi2Warning) moves the state machine on; fmi2Discard from fmi2DoStep is a failed step;
    /// any other Discard and every Error (a refused argument or call) change nothing; a panic
    /// is the Error phase. fmi2SetFMUstate's phase is the saved state's, which the restore
    /// itself puts in `phase`.
    pub fn next(self, phase: Phase, outcome: Outcome) -> Phase {
        match outcome {
            Outcome::Panicked => Phase::Error,
            Outcome::Returned(Status::Error) => phase,
            Outcome::Returned(Status::Discard) if self == Call::DoStep => Phase::StepFailed,
            Outcome::Returned(Status::Discard) => phase,
            Outcome::Returned(Status::Ok | Status::Warning) => match self {
                Call::EnterInitializationMode => Phase::InitializationMode,
                Call::ExitInitializationMode | Call::DoStep => Phase::StepComplete,
                Call::Terminate => Phase::Terminated,
                Call::Reset => Phase::Instantiated,
                _ => phase,
            },
        }
    }
}

/// How a call ended, for [`Call::next`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// It returned this status (the worst of the call).
    Returned(Status),
    /// It panicked (caught; reported as fmi2Error).
    Panicked,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_keep_the_old_ones() {
        for p in PHASES {
            assert_eq!(Phase::from_code(p.code()), Some(p));
        }
        assert_eq!(Phase::Terminated.code(), 3);
        assert_eq!(Phase::from_code(6), None);
    }

    #[test]
    fn a_failed_step_allows_only_what_fmi_allows() {
        let allowed: Vec<&str> = CALLS
            .iter()
            .filter(|c| c.allowed_in(Phase::StepFailed))
            .map(|c| c.name())
            .collect();
        assert!(!allowed.contains(&"fmi2DoStep"));
        assert!(!allowed.contains(&"fmi2SetReal"));
        for name in [
            "fmi2Terminate",
            "fmi2Reset",
            "fmi2SetFMUstate",
            "fmi2GetReal",
        ] {
            assert!(allowed.contains(&name), "{name}");
        }
        let error: Vec<Call> = CALLS
            .iter()
            .copied()
            .filter(|c| c.allowed_in(Phase::Error))
            .collect();
        assert!(error.contains(&Call::SetFMUstate) && error.contains(&Call::Reset));
        assert!(!error.contains(&Call::GetReal) && !error.contains(&Call::DoStep));
    }

    #[test]
    fn the_worst_status_decides_the_phase() {
        let step = Call::DoStep;
        let c = Phase::StepComplete;
        assert_eq!(step.next(c, Outcome::Returned(Status::Ok)), c);
        assert_eq!(step.next(c, Outcome::Returned(Status::Warning)), c);
        assert_eq!(
            step.next(c, Outcome::Returned(Status::Discard)),
            Phase::StepFailed
        );
        assert_eq!(step.next(c, Outcome::Returned(Status::Error)), c);
        assert_eq!(step.next(c, Outcome::Panicked), Phase::Error);
        assert_eq!(
            Call::GetRealStatus.next(c, Outcome::Returned(Status::Discard)),
            c
        );
        assert_eq!(
            Call::Reset.next(Phase::Error, Outcome::Returned(Status::Ok)),
            Phase::Instantiated
        );
    }
}
