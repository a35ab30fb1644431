//! The FMI 2.0 C entry points: the ONLY file with `unsafe` and `extern "C"`.
//!
//! Each fmi2* function finds its instance ([`with_instance`]), converts its pointers
//! ([`with_arrays`], [`with_out_arrays`]) and calls one safe method of
//! [`Instance`](super::instance::Instance), or [`Instance::run`] with a closure: the phase table
//! and the panic guard are there, in one place; [`with_instance`] catches what panics outside
//! it (no panic crosses the C boundary); [`status`] turns the outcome into an fmi2Status in
//! one place and logs every failure through the master's logger, naming the function.
//! Signatures are checked at compile time against fmi-sys's typedefs ([`checked!`]).
//!
//! Every instance and every FMU state handed to the master is recorded in a registry of live
//! pointers: a call with a freed or foreign fmi2Component (a double fmi2FreeInstance, a call
//! after it) or fmi2FMUstate is refused with fmi2Error instead of touching freed memory. (An
//! address that the allocator has since reused for a new instance cannot be told apart.)
#![allow(non_snake_case)] // the FMI functions and their arguments, as the standard spells them
#![allow(clippy::missing_safety_doc)] // the FMI 2.0 standard is the contract of every function

use std::collections::HashSet;
use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::sync::{LazyLock, RwLock};

use fmi_sys::fmi2::*;

use super::instance::{resource_directory, Call, Failure, Instance, Snapshot, Status};
use super::state;

/// The master's logger callback and its environment, callable from the safe side.
struct MasterLogger {
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    name: CString,
}

// The FMI standard lets the FMU call the logger from the thread that called into it; the
// pointers are the master's and stay valid for the instance's life.
unsafe impl Send for MasterLogger {}

impl MasterLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else {
            return;
        };
        let category = CString::new(category).unwrap_or_default();
        // The logger is variadic and printf-like: pass the message as ("%s", message).
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        unsafe {
            logger(
                self.environment,
                self.name.as_ptr(),
                to_fmi(status),
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

fn to_fmi(status: Status) -> fmi2Status {
    match status {
        Status::Ok => fmi2Status_fmi2OK,
        Status::Warning => fmi2Status_fmi2Warning,
        Status::Discard => fmi2Status_fmi2Discard,
        Status::Error => fmi2Status_fmi2Error,
    }
}

/// The one place where outcomes become fmi2Status: failures are logged first.
fn status(instance: &mut Instance, outcome: Result<Status, Failure>) -> fmi2Status {
    match outcome {
        Ok(s) => to_fmi(s),
        Err(f) => {
            instance.log(f.status, &f.message);
            to_fmi(f.status)
        }
    }
}

/// The addresses of the live instances and of the live FMU states.
static LIVE_INSTANCES: LazyLock<RwLock<HashSet<usize>>> = LazyLock::new(Default::default);
static LIVE_STATES: LazyLock<RwLock<HashSet<usize>>> = LazyLock::new(Default::default);

fn is_live(registry: &RwLock<HashSet<usize>>, p: *const std::ffi::c_void) -> bool {
    registry
        .read()
        .map(|set| set.contains(&(p as usize)))
        .unwrap_or(false)
}

fn register(registry: &RwLock<HashSet<usize>>, p: *const std::ffi::c_void) {
    if let Ok(mut set) = registry.write() {
        set.insert(p as usize);
    }
}

/// Removes `p`; false if it was not live.
fn unregister(registry: &RwLock<HashSet<usize>>, p: *const std::ffi::c_void) -> bool {
    registry
        .write()
        .map(|mut set| set.remove(&(p as usize)))
        .unwrap_or(false)
}

/// A new FMU state for the master.
fn new_state(snapshot: Snapshot) -> fmi2FMUstate {
    let p = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate;
    register(&LIVE_STATES, p);
    p
}

/// The snapshot behind a state pointer the master passed in, if it is one of ours and live.
unsafe fn live_state<'a>(function: &str, p: fmi2FMUstate) -> Result<&'a mut Snapshot, Failure> {
    if p.is_null() {
        return Err(failure(function, "FMUstate is null"));
    }
    if !is_live(&LIVE_STATES, p) {
        return Err(failure(
            function,
            "FMUstate is not a live state of this FMU (freed already, or never made by \
             fmi2GetFMUstate / fmi2DeSerializeFMUstate)",
        ));
    }
    Ok(&mut *(p as *mut Snapshot))
}

/// Runs `body` on the instance behind `c` for fmi2 function `call`, catching panics: a panic
/// that [`Instance::run`] did not catch already is reported as fmi2Error with a message (a bug
/// in msqs) and puts the instance into the Error phase; it never unwinds into the master.
unsafe fn with_instance(
    c: fmi2Component,
    call: Call,
    body: impl FnOnce(&mut Instance) -> Result<Status, Failure>,
) -> fmi2Status {
    if c.is_null() || !is_live(&LIVE_INSTANCES, c) {
        // A null, freed or foreign instance: nothing to log through (its logger is gone).
        return fmi2Status_fmi2Error;
    }
    let instance = &mut *(c as *mut Instance);
    let outcome = catch_unwind(AssertUnwindSafe(|| body(instance)));
    match outcome {
        Ok(result) => status(instance, result),
        Err(_) => {
            instance.fail();
            instance.log(
                Status::Error,
                &format!(
                    "{}: internal error (a bug in msqs; please report it)",
                    call.name()
                ),
            );
            fmi2Status_fmi2Error
        }
    }
}

/// A slice from a C array, empty for n = 0 (the pointer may then be null).
unsafe fn slice<'a, T>(call: Call, p: *const T, n: usize) -> Result<&'a [T], Failure> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(failure(
            call.name(),
            "a null array pointer with a non-zero length",
        ))
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(call: Call, p: *mut T, n: usize) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(failure(
            call.name(),
            "a null array pointer with a non-zero length",
        ))
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

/// An fmi2Set* call: `body` gets the value references and the values, `nvr` of each.
unsafe fn with_arrays<T>(
    c: fmi2Component,
    call: Call,
    (vr, nvr, value): (*const fmi2ValueReference, usize, *const T),
    body: impl FnOnce(&mut Instance, &[u32], &[T]) -> Result<Status, Failure>,
) -> fmi2Status {
    with_instance(c, call, |i| {
        body(i, slice(call, vr, nvr)?, slice(call, value, nvr)?)
    })
}

/// An fmi2Get* call: `body` gets the value references and the `nvr` slots to fill.
unsafe fn with_out_arrays<T>(
    c: fmi2Component,
    call: Call,
    (vr, nvr, value): (*const fmi2ValueReference, usize, *mut T),
    body: impl FnOnce(&mut Instance, &[u32], &mut [T]) -> Result<Status, Failure>,
) -> fmi2Status {
    with_instance(c, call, |i| {
        body(i, slice(call, vr, nvr)?, slice_mut(call, value, nvr)?)
    })
}

/// A call this FMU has nothing to do for: the phase table's check, then `body`.
unsafe fn with_checked(
    c: fmi2Component,
    call: Call,
    body: impl FnOnce(&mut Instance) -> Result<Status, Failure>,
) -> fmi2Status {
    with_instance(c, call, |i| i.run(call, body))
}

/// The signature of an exported function checked at compile time against fmi-sys's typedef.
macro_rules! checked {
    ($function:ident, $typedef:ident) => {
        const _: $typedef = Some($function);
    };
}

fn failure(function: &str, message: &str) -> Failure {
    Failure {
        status: Status::Error,
        message: format!("{function}: {message}"),
    }
}

unsafe fn string<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        CStr::from_ptr(p).to_str().ok()
    }
}

// ---- Common functions ----------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const std::os::raw::c_char {
    fmi2TypesPlatform.as_ptr() as *const _
}
checked!(fmi2GetTypesPlatform, fmi2GetTypesPlatformTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetVersion() -> *const std::os::raw::c_char {
    fmi2Version.as_ptr() as *const _
}
checked!(fmi2GetVersion, fmi2GetVersionTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    _nCategories: usize,
    _categories: *const fmi2String,
) -> fmi2Status {
    with_instance(c, Call::SetDebugLogging, |i| {
        i.set_debug_logging(loggingOn != 0)
    })
}
checked!(fmi2SetDebugLogging, fmi2SetDebugLoggingTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let outcome = catch_unwind(|| {
        let name = string(instanceName).unwrap_or("msqs").to_string();
        let callbacks = if functions.is_null() {
            None
        } else {
            Some(*functions)
        };
        let logger = MasterLogger {
            logger: callbacks.and_then(|f| f.logger),
            environment: callbacks.map_or(ptr::null_mut(), |f| f.componentEnvironment),
            name: CString::new(name.clone()).unwrap_or_default(),
        };
        let fail = |message: String| {
            logger.log(
                Status::Error,
                "logStatusError",
                &format!("fmi2Instantiate: {message}"),
            );
            ptr::null_mut()
        };
        if fmuType != fmi2Type_fmi2CoSimulation {
            return fail(
                "this FMU supports co-simulation only (fmuType must be fmi2CoSimulation)".into(),
            );
        }
        let Some(guid) = string(fmuGUID) else {
            return fail("fmuGUID is null or not UTF-8".into());
        };
        let Some(location) = string(fmuResourceLocation) else {
            return fail("fmuResourceLocation is null or not UTF-8".into());
        };
        let directory = match resource_directory(location) {
            Ok(d) => d,
            Err(e) => return fail(e),
        };
        let guid = guid.to_string();
        let boxed_logger: super::instance::Logger =
            Box::new(move |status, category, message| logger.log(status, category, message));
        match Instance::instantiate(&name, &guid, &directory, boxed_logger, loggingOn != 0) {
            Ok(instance) => {
                let c = Box::into_raw(Box::new(instance)) as fmi2Component;
                register(&LIVE_INSTANCES, c);
                c
            }
            Err(message) => {
                // The logger moved into the failed instance's box; report through a new one.
                let again = MasterLogger {
                    logger: callbacks.and_then(|f| f.logger),
                    environment: callbacks.map_or(ptr::null_mut(), |f| f.componentEnvironment),
                    name: CString::new(name).unwrap_or_default(),
                };
                again.log(
                    Status::Error,
                    "logStatusError",
                    &format!("fmi2Instantiate: {message}"),
                );
                ptr::null_mut()
            }
        }
    });
    outcome.unwrap_or(ptr::null_mut())
}
checked!(fmi2Instantiate, fmi2InstantiateTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // Only a live instance is freed: a second fmi2FreeInstance of the same pointer is ignored.
    if !c.is_null() && unregister(&LIVE_INSTANCES, c) {
        let _ = catch_unwind(|| drop(Box::from_raw(c as *mut Instance)));
    }
}
checked!(fmi2FreeInstance, fmi2FreeInstanceTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    _stopTimeDefined: fmi2Boolean,
    _stopTime: fmi2Real,
) -> fmi2Status {
    with_instance(c, Call::SetupExperiment, |i| i.setup_experiment(startTime))
}
checked!(fmi2SetupExperiment, fmi2SetupExperimentTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, Call::EnterInitializationMode, |i| {
        i.enter_initialization_mode()
    })
}
checked!(fmi2EnterInitializationMode, fmi2EnterInitializationModeTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, Call::ExitInitializationMode, |i| {
        i.exit_initialization_mode()
    })
}
checked!(fmi2ExitInitializationMode, fmi2ExitInitializationModeTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with_instance(c, Call::Terminate, |i| i.terminate())
}
checked!(fmi2Terminate, fmi2TerminateTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with_instance(c, Call::Reset, |i| i.reset())
}
checked!(fmi2Reset, fmi2ResetTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_out_arrays(c, Call::GetReal, (vr, nvr, value), |i, vrs, out| {
        i.get_real(vrs, out)
    })
}
checked!(fmi2GetReal, fmi2GetRealTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    with_arrays(c, Call::SetReal, (vr, nvr, value), |i, vrs, values| {
        i.set_real(vrs, values)
    })
}
checked!(fmi2SetReal, fmi2SetRealTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    with_out_arrays(c, Call::GetInteger, (vr, nvr, value), |i, vrs, out| {
        i.get_integer(vrs, out)
    })
}
checked!(fmi2GetInteger, fmi2GetIntegerTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_out_arrays(c, Call::GetBoolean, (vr, nvr, value), |i, vrs, out| {
        let mut values = vec![false; vrs.len()];
        let status = i.get_boolean(vrs, &mut values)?;
        for (slot, v) in out.iter_mut().zip(values) {
            *slot = v as fmi2Boolean; // fmi2True = 1, fmi2False = 0
        }
        Ok(status)
    })
}
checked!(fmi2GetBoolean, fmi2GetBooleanTYPE);

/// This FMU has no String variables: any value reference is wrong.
fn no_variables(call: Call, n: usize) -> Result<Status, Failure> {
    if n == 0 {
        Ok(Status::Ok)
    } else {
        Err(failure(call.name(), "this FMU has no String variables"))
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *mut fmi2String,
) -> fmi2Status {
    with_checked(c, Call::GetString, |_| no_variables(Call::GetString, nvr))
}
checked!(fmi2GetString, fmi2GetStringTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    with_arrays(c, Call::SetInteger, (vr, nvr, value), |i, vrs, values| {
        i.set_integer(vrs, values)
    })
}
checked!(fmi2SetInteger, fmi2SetIntegerTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    with_arrays(c, Call::SetBoolean, (vr, nvr, value), |i, vrs, values| {
        let values: Vec<bool> = values.iter().map(|&v| v != 0).collect();
        i.set_boolean(vrs, &values)
    })
}
checked!(fmi2SetBoolean, fmi2SetBooleanTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *const fmi2String,
) -> fmi2Status {
    with_checked(c, Call::SetString, |_| no_variables(Call::SetString, nvr))
}
checked!(fmi2SetString, fmi2SetStringTYPE);

// ---- FMU states ------------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: Call = Call::GetFMUstate;
    with_instance(c, F, |i| {
        if FMUstate.is_null() {
            return Err(failure(F.name(), "FMUstate is null"));
        }
        let snapshot = i.snapshot()?;
        if (*FMUstate).is_null() {
            *FMUstate = new_state(snapshot);
        } else {
            // Overwrite the state the master passed back in.
            *live_state(F.name(), *FMUstate)? = snapshot;
        }
        Ok(Status::Ok)
    })
}
checked!(fmi2GetFMUstate, fmi2GetFMUstateTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    const F: Call = Call::SetFMUstate;
    with_instance(c, F, |i| i.restore(live_state(F.name(), FMUstate)?))
}
checked!(fmi2SetFMUstate, fmi2SetFMUstateTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: Call = Call::FreeFMUstate;
    with_checked(c, F, |_| {
        if FMUstate.is_null() || (*FMUstate).is_null() {
            return Ok(Status::Ok); // nothing to free
        }
        if !unregister(&LIVE_STATES, *FMUstate) {
            return Err(failure(
                F.name(),
                "FMUstate is not a live state of this FMU (freed already?): nothing was freed",
            ));
        }
        drop(Box::from_raw(*FMUstate as *mut Snapshot));
        *FMUstate = ptr::null_mut();
        Ok(Status::Ok)
    })
}
checked!(fmi2FreeFMUstate, fmi2FreeFMUstateTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const F: Call = Call::SerializedFMUstateSize;
    with_checked(c, F, |_| {
        if size.is_null() {
            return Err(failure(F.name(), "size is null"));
        }
        *size = state::serialize(live_state(F.name(), FMUstate)?).len();
        Ok(Status::Ok)
    })
}
checked!(fmi2SerializedFMUstateSize, fmi2SerializedFMUstateSizeTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: Call = Call::SerializeFMUstate;
    with_checked(c, F, |_| {
        let bytes = state::serialize(live_state(F.name(), FMUstate)?);
        if size < bytes.len() {
            return Err(failure(
                F.name(),
                &format!(
                    "the buffer holds {size} bytes, the state needs {}",
                    bytes.len()
                ),
            ));
        }
        let out = slice_mut(F, serializedState as *mut u8, bytes.len())?;
        out.copy_from_slice(&bytes);
        Ok(Status::Ok)
    })
}
checked!(fmi2SerializeFMUstate, fmi2SerializeFMUstateTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: Call = Call::DeSerializeFMUstate;
    with_checked(c, F, |i| {
        if FMUstate.is_null() {
            return Err(failure(F.name(), "FMUstate is null"));
        }
        let bytes = slice(F, serializedState as *const u8, size)?;
        let snapshot = state::deserialize(bytes, i.guid())
            .map_err(|e| failure(F.name(), &format!("the state was refused: {e}")))?;
        if !i.fits(&snapshot) {
            return Err(failure(
                F.name(),
                "the state was refused: its arrays do not fit this FMU",
            ));
        }
        if (*FMUstate).is_null() {
            *FMUstate = new_state(snapshot);
        } else {
            *live_state(F.name(), *FMUstate)? = snapshot;
        }
        Ok(Status::Ok)
    })
}
checked!(fmi2DeSerializeFMUstate, fmi2DeSerializeFMUstateTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    const F: Call = Call::GetDirectionalDerivative;
    with_instance(c, F, |i| {
        let unknowns = slice(F, vUnknown_ref, nUnknown)?;
        let knowns = slice(F, vKnown_ref, nKnown)?;
        let dv_known = slice(F, dvKnown, nKnown)?;
        let dv_unknown = slice_mut(F, dvUnknown, nUnknown)?;
        i.directional_derivative(unknowns, knowns, dv_known, dv_unknown)
    })
}
checked!(
    fmi2GetDirectionalDerivative,
    fmi2GetDirectionalDerivativeTYPE
);

// ---- Co-simulation ---------------------------------------------------------------------------

/// fmi2SetRealInputDerivatives and fmi2GetRealOutputDerivatives: nothing to do for no
/// variables, refused for any (`what` says why).
fn no_derivatives(call: Call, nvr: usize, what: &str) -> Result<Status, Failure> {
    if nvr == 0 {
        Ok(Status::Ok)
    } else {
        Err(failure(call.name(), what))
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    const F: Call = Call::SetRealInputDerivatives;
    with_checked(c, F, |_| {
        no_derivatives(
            F,
            nvr,
            "input derivatives are not supported (canInterpolateInputs = false)",
        )
    })
}
checked!(fmi2SetRealInputDerivatives, fmi2SetRealInputDerivativesTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    const F: Call = Call::GetRealOutputDerivatives;
    with_checked(c, F, |_| {
        no_derivatives(
            F,
            nvr,
            "output derivatives are not provided (maxOutputDerivativeOrder = 0)",
        )
    })
}
checked!(
    fmi2GetRealOutputDerivatives,
    fmi2GetRealOutputDerivativesTYPE
);

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    with_instance(c, Call::DoStep, |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    })
}
checked!(fmi2DoStep, fmi2DoStepTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // The phase table allows it nowhere: steps are never asynchronous here.
    with_checked(c, Call::CancelStep, |_| Ok(Status::Ok))
}
checked!(fmi2CancelStep, fmi2CancelStepTYPE);

/// A status kind this FMU does not provide: fmi2Discard (FMI 2.0 section 4.2.3).
fn unavailable(call: Call, what: &str) -> Result<Status, Failure> {
    Err(Failure {
        status: Status::Discard,
        message: format!("{}: {what} is not available", call.name()),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2Status,
) -> fmi2Status {
    const F: Call = Call::GetStatus;
    with_checked(c, F, |_| {
        unavailable(F, "no status (steps never return fmi2Pending)")
    })
}
checked!(fmi2GetStatus, fmi2GetStatusTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: Call = Call::GetRealStatus;
    with_checked(c, F, |i| {
        if s != fmi2StatusKind_fmi2LastSuccessfulTime {
            return unavailable(F, "only fmi2LastSuccessfulTime; this status kind");
        }
        if value.is_null() {
            return Err(failure(F.name(), "value is null"));
        }
        *value = i.last_successful_time();
        Ok(Status::Ok)
    })
}
checked!(fmi2GetRealStatus, fmi2GetRealStatusTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    const F: Call = Call::GetIntegerStatus;
    with_checked(c, F, |_| unavailable(F, "no integer status"))
}
checked!(fmi2GetIntegerStatus, fmi2GetIntegerStatusTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: Call = Call::GetBooleanStatus;
    with_checked(c, F, |i| {
        if s != fmi2StatusKind_fmi2Terminated {
            return unavailable(F, "only fmi2Terminated; this status kind");
        }
        if value.is_null() {
            return Err(failure(F.name(), "value is null"));
        }
        // True after a step that failed with solver.on_failure = 1 (stop).
        *value = i.terminated() as fmi2Boolean;
        Ok(Status::Ok)
    })
}
checked!(fmi2GetBooleanStatus, fmi2GetBooleanStatusTYPE);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    const F: Call = Call::GetStringStatus;
    with_checked(c, F, |_| {
        unavailable(F, "no string status (steps never pend)")
    })
}
checked!(fmi2GetStringStatus, fmi2GetStringStatusTYPE);
