//! The FMI 2.0 C entry points: the ONLY file with `unsafe` and `extern "C"`.
//!
//! Each fmi2* function converts its pointers, then calls one safe method of
//! [`Instance`](super::instance::Instance) inside `catch_unwind` (no panic crosses the C
//! boundary); [`status`] turns the outcome into an fmi2Status in one place and logs every
//! failure through the master's logger, naming the function. Signatures are checked at compile
//! time against fmi-sys's typedefs (the `const _: fmi2XxxTYPE = Some(fmi2Xxx)` lines).
//!
//! Every instance and every FMU state handed to the master is recorded in a registry of live
//! pointers: a call with a freed or foreign fmi2Component (a double fmi2FreeInstance, a call
//! after it) or fmi2FMUstate is refused with fmi2Error instead of touching freed memory. (An
//! address that the allocator has since reused for a new instance cannot be told apart.)
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)] // the FMI 2.0 standard is the contract of every function

use std::collections::HashSet;
use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::sync::{LazyLock, RwLock};

use fmi_sys::fmi2::*;

use super::instance::{resource_directory, Failure, Instance, Snapshot, Status};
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

/// Runs `body` on the instance behind `c`, catching panics: a panic is reported as fmi2Error
/// with a message (a bug in msqs), never unwound into the master.
unsafe fn with_instance(
    c: fmi2Component,
    function: &str,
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
            instance.log(
                Status::Error,
                &format!("{function}: internal error (a bug in msqs; please report it)"),
            );
            fmi2Status_fmi2Error
        }
    }
}

/// A slice from a C array, empty for n = 0 (the pointer may then be null).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], Failure> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(Failure {
            status: Status::Error,
            message: "a null array pointer with a non-zero length".to_string(),
        })
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(Failure {
            status: Status::Error,
            message: "a null array pointer with a non-zero length".to_string(),
        })
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

fn failure(function: &str, message: &str) -> Failure {
    Failure {
        status: Status::Error,
        message: format!("{function}: {message}"),
    }
}

fn named(function: &'static str, f: Failure) -> Failure {
    Failure {
        message: format!("{function}: {}", f.message),
        ..f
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
const _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetVersion() -> *const std::os::raw::c_char {
    fmi2Version.as_ptr() as *const _
}
const _: fmi2GetVersionTYPE = Some(fmi2GetVersion);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    _nCategories: usize,
    _categories: *const fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2SetDebugLogging", |i| {
        i.set_debug_logging(loggingOn != 0)
    })
}
const _: fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);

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
const _: fmi2InstantiateTYPE = Some(fmi2Instantiate);

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // Only a live instance is freed: a second fmi2FreeInstance of the same pointer is ignored.
    if !c.is_null() && unregister(&LIVE_INSTANCES, c) {
        let _ = catch_unwind(|| drop(Box::from_raw(c as *mut Instance)));
    }
}
const _: fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    _stopTimeDefined: fmi2Boolean,
    _stopTime: fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2SetupExperiment", |i| i.setup_experiment(startTime))
}
const _: fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization_mode()
    })
}
const _: fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}
const _: fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2Terminate", |i| i.terminate())
}
const _: fmi2TerminateTYPE = Some(fmi2Terminate);

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2Reset", |i| i.reset())
}
const _: fmi2ResetTYPE = Some(fmi2Reset);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2GetReal", |i| {
        let vrs = slice(vr, nvr).map_err(|f| named("fmi2GetReal", f))?;
        let out = slice_mut(value, nvr).map_err(|f| named("fmi2GetReal", f))?;
        i.get_real(vrs, out)
    })
}
const _: fmi2GetRealTYPE = Some(fmi2GetReal);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2SetReal", |i| {
        let vrs = slice(vr, nvr).map_err(|f| named("fmi2SetReal", f))?;
        let values = slice(value, nvr).map_err(|f| named("fmi2SetReal", f))?;
        i.set_real(vrs, values)
    })
}
const _: fmi2SetRealTYPE = Some(fmi2SetReal);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetInteger";
    with_instance(c, F, |i| {
        let vrs = slice(vr, nvr).map_err(|f| named(F, f))?;
        let out = slice_mut(value, nvr).map_err(|f| named(F, f))?;
        i.get_integer(vrs, out)
    })
}
const _: fmi2GetIntegerTYPE = Some(fmi2GetInteger);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBoolean";
    with_instance(c, F, |i| {
        let vrs = slice(vr, nvr).map_err(|f| named(F, f))?;
        let out = slice_mut(value, nvr).map_err(|f| named(F, f))?;
        let mut values = vec![false; nvr];
        let status = i.get_boolean(vrs, &mut values)?;
        for (slot, v) in out.iter_mut().zip(values) {
            *slot = v as fmi2Boolean; // fmi2True = 1, fmi2False = 0
        }
        Ok(status)
    })
}
const _: fmi2GetBooleanTYPE = Some(fmi2GetBoolean);

/// This FMU has no String variables: any value reference is wrong.
fn no_variables(function: &str, n: usize) -> Result<Status, Failure> {
    if n == 0 {
        Ok(Status::Ok)
    } else {
        Err(failure(function, "this FMU has no String variables"))
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *mut fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2GetString", |_| no_variables("fmi2GetString", nvr))
}
const _: fmi2GetStringTYPE = Some(fmi2GetString);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2SetInteger";
    with_instance(c, F, |i| {
        let vrs = slice(vr, nvr).map_err(|f| named(F, f))?;
        let values = slice(value, nvr).map_err(|f| named(F, f))?;
        i.set_integer(vrs, values)
    })
}
const _: fmi2SetIntegerTYPE = Some(fmi2SetInteger);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2SetBoolean";
    with_instance(c, F, |i| {
        let vrs = slice(vr, nvr).map_err(|f| named(F, f))?;
        let values = slice(value, nvr).map_err(|f| named(F, f))?;
        let values: Vec<bool> = values.iter().map(|&v| v != 0).collect();
        i.set_boolean(vrs, &values)
    })
}
const _: fmi2SetBooleanTYPE = Some(fmi2SetBoolean);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *const fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2SetString", |_| no_variables("fmi2SetString", nvr))
}
const _: fmi2SetStringTYPE = Some(fmi2SetString);

// ---- FMU states ------------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    with_instance(c, F, |i| {
        if FMUstate.is_null() {
            return Err(failure(F, "FMUstate is null"));
        }
        let snapshot = i.snapshot();
        if (*FMUstate).is_null() {
            *FMUstate = new_state(snapshot);
        } else {
            // Overwrite the state the master passed back in.
            *live_state(F, *FMUstate)? = snapshot;
        }
        Ok(Status::Ok)
    })
}
const _: fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    with_instance(c, F, |i| i.restore(live_state(F, FMUstate)?))
}
const _: fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    with_instance(c, F, |_| {
        if FMUstate.is_null() || (*FMUstate).is_null() {
            return Ok(Status::Ok); // nothing to free
        }
        if !unregister(&LIVE_STATES, *FMUstate) {
            return Err(failure(
                F,
                "FMUstate is not a live state of this FMU (freed already?): nothing was freed",
            ));
        }
        drop(Box::from_raw(*FMUstate as *mut Snapshot));
        *FMUstate = ptr::null_mut();
        Ok(Status::Ok)
    })
}
const _: fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    with_instance(c, F, |_| {
        if size.is_null() {
            return Err(failure(F, "size is null"));
        }
        *size = state::serialize(live_state(F, FMUstate)?).len();
        Ok(Status::Ok)
    })
}
const _: fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    with_instance(c, F, |_| {
        let bytes = state::serialize(live_state(F, FMUstate)?);
        if size < bytes.len() {
            return Err(failure(
                F,
                &format!(
                    "the buffer holds {size} bytes, the state needs {}",
                    bytes.len()
                ),
            ));
        }
        let out = slice_mut(serializedState as *mut u8, bytes.len()).map_err(|f| named(F, f))?;
        out.copy_from_slice(&bytes);
        Ok(Status::Ok)
    })
}
const _: fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    with_instance(c, F, |i| {
        if FMUstate.is_null() {
            return Err(failure(F, "FMUstate is null"));
        }
        let bytes = slice(serializedState as *const u8, size).map_err(|f| named(F, f))?;
        let snapshot = state::deserialize(bytes, i.guid())
            .map_err(|e| failure(F, &format!("the state was refused: {e}")))?;
        if !i.fits(&snapshot) {
            return Err(failure(
                F,
                "the state was refused: its arrays do not fit this FMU",
            ));
        }
        if (*FMUstate).is_null() {
            *FMUstate = new_state(snapshot);
        } else {
            *live_state(F, *FMUstate)? = snapshot;
        }
        Ok(Status::Ok)
    })
}
const _: fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);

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
    const F: &str = "fmi2GetDirectionalDerivative";
    with_instance(c, F, |i| {
        let unknowns = slice(vUnknown_ref, nUnknown).map_err(|f| named(F, f))?;
        let knowns = slice(vKnown_ref, nKnown).map_err(|f| named(F, f))?;
        let dv_known = slice(dvKnown, nKnown).map_err(|f| named(F, f))?;
        let dv_unknown = slice_mut(dvUnknown, nUnknown).map_err(|f| named(F, f))?;
        i.directional_derivative(unknowns, knowns, dv_known, dv_unknown)
    })
}
const _: fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);

// ---- Co-simulation ---------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    with_instance(c, F, |_| {
        if nvr == 0 {
            Ok(Status::Ok)
        } else {
            Err(failure(
                F,
                "input derivatives are not supported (canInterpolateInputs = false)",
            ))
        }
    })
}
const _: fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    with_instance(c, F, |_| {
        if nvr == 0 {
            Ok(Status::Ok)
        } else {
            Err(failure(
                F,
                "output derivatives are not provided (maxOutputDerivativeOrder = 0)",
            ))
        }
    })
}
const _: fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2DoStep", |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    })
}
const _: fmi2DoStepTYPE = Some(fmi2DoStep);

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2CancelStep", |_| {
        Err(failure(
            "fmi2CancelStep",
            "steps are not asynchronous here: nothing to cancel",
        ))
    })
}
const _: fmi2CancelStepTYPE = Some(fmi2CancelStep);

/// A status kind this FMU does not provide: fmi2Discard (FMI 2.0 section 4.2.3).
fn unavailable(function: &str, what: &str) -> Result<Status, Failure> {
    Err(Failure {
        status: Status::Discard,
        message: format!("{function}: {what} is not available"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2Status,
) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    with_instance(c, F, |_| {
        unavailable(F, "no status (steps never return fmi2Pending)")
    })
}
const _: fmi2GetStatusTYPE = Some(fmi2GetStatus);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    with_instance(c, F, |i| {
        if s != fmi2StatusKind_fmi2LastSuccessfulTime {
            return unavailable(F, "only fmi2LastSuccessfulTime; this status kind");
        }
        if value.is_null() {
            return Err(failure(F, "value is null"));
        }
        *value = i.last_successful_time();
        Ok(Status::Ok)
    })
}
const _: fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetIntegerStatus";
    with_instance(c, F, |_| unavailable(F, "no integer status"))
}
const _: fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    with_instance(c, F, |i| {
        if s != fmi2StatusKind_fmi2Terminated {
            return unavailable(F, "only fmi2Terminated; this status kind");
        }
        if value.is_null() {
            return Err(failure(F, "value is null"));
        }
        // True after a step that failed with solver.on_failure = 1 (stop).
        *value = i.terminated() as fmi2Boolean;
        Ok(Status::Ok)
    })
}
const _: fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetStringStatus";
    with_instance(c, F, |_| {
        unavailable(F, "no string status (steps never pend)")
    })
}
const _: fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
