//! Random sequences of fmi2 calls through the C entry points, with the phase table of
//! `msqs::fmi::phase` as the oracle. Shared by the `fmi_calls` fuzz target (nightly) and by
//! tests/fmu_instance.rs (a fixed number of seeded sequences on stable).
//!
//! The bytes choose each call and its arguments: value references in and out of range, values
//! among NaN, infinities and unsolvable poses, null pointers for every array and out-argument,
//! FMU states live, freed or never made, serialized states intact or with a byte changed, a
//! freed instance, times on and off the last step's end. Checked after every call:
//!
//! - no panic escapes (an escaping panic aborts the process: the fuzzer reports it);
//! - a call the table forbids in the current phase returns fmi2Error;
//! - the instance's phase afterwards is the one `Call::next` gives for the status it returned
//!   (fmi2SetFMUstate: the saved state's phase), so a caught panic (the Error phase) or a phase
//!   changed by a refused call is found;
//! - fmi2Instantiate succeeds exactly for a co-simulation request with the right GUID and
//!   resources; a freed instance and a freed or foreign state are refused with fmi2Error;
//! - fmi2LastSuccessfulTime is the end of the last completed step (the start of a failed one),
//!   fmi2Terminated is true exactly in StepFailed (and after a failed step's fmi2Terminate);
//! - a step from the last step's end with a valid size is never fmi2Error; a changed
//!   serialized state is refused.
#![allow(clippy::missing_safety_doc, non_upper_case_globals)]

use std::ffi::CString;
use std::ptr;
use std::sync::OnceLock;

use fmi_sys::fmi2::*;
use msqs::fmi::export::*;
use msqs::fmi::instance::{build_system, Instance};
use msqs::fmi::phase::{Call, Outcome, Phase, Status, CALLS};
use msqs::fmi::variables::{self, BuildOptions, InputMode, BUILD_OPTIONS_FILE};

const DECK: &str = include_str!("../tests/data/decks/OC3Hywind_MAP.dat");

/// The OC3 pose FMU's resources in a temporary directory, its GUID and value references.
struct Fixture {
    resources: CString,
    guid: CString,
    /// Value references the calls pick from: real, integer and boolean variables, and
    /// references that are no variable at all.
    reals: Vec<u32>,
    integers: Vec<u32>,
    booleans: Vec<u32>,
    outputs: Vec<u32>,
    knowns: Vec<u32>,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let options = BuildOptions {
            input_mode: InputMode::Pose,
            depth: Some(320.0),
            rho: None,
            g: Some(9.80665),
            deck_file: "OC3Hywind_MAP.dat".to_string(),
            library: String::new(),
        };
        let directory = std::env::temp_dir().join(format!("msqs-fmi-calls-{}", std::process::id()));
        std::fs::create_dir_all(&directory).expect("resources directory");
        std::fs::write(directory.join(&options.deck_file), DECK).expect("deck");
        std::fs::write(directory.join(BUILD_OPTIONS_FILE), options.to_text()).expect("options");
        let deck = msqs::deck::parse(DECK).expect("the OC3 deck").deck;
        let system = build_system(&deck, &options).expect("the OC3 system");
        let table = variables::variables(&system, &options);
        let guid = variables::guid(DECK, &options, &table);
        let vr = |name: &str| {
            table
                .iter()
                .find(|v| v.name == name)
                .unwrap_or_else(|| panic!("{name}"))
                .value_reference
        };
        let none = [0, table.len() as u32 + 1, u32::MAX];
        Fixture {
            resources: CString::new(format!("file://{}", directory.display())).unwrap(),
            guid: CString::new(guid).unwrap(),
            reals: [
                vr("platform.x"),
                vr("platform.z"),
                vr("platform.yaw"),
                vr("env.depth"),
                vr("line[1].T_fair"),
                vr("K[1,1]"),
                vr("solver.residual"),
            ]
            .into_iter()
            .chain(none)
            .collect(),
            integers: [
                vr("solver.on_failure"),
                vr("solver.iterations"),
                vr("platform.x"),
            ]
            .into_iter()
            .chain(none)
            .collect(),
            booleans: [vr("solver.ok"), vr("solver.on_failure")]
                .into_iter()
                .chain(none)
                .collect(),
            outputs: [
                vr("line[1].T_fair"),
                vr("platform.Fx"),
                vr("K[1,1]"),
                vr("solver.ok"),
            ]
            .into_iter()
            .chain(none)
            .collect(),
            knowns: [
                vr("platform.x"),
                vr("platform.pitch"),
                vr("env.depth"),
                vr("line[1].H"),
            ]
            .into_iter()
            .chain(none)
            .collect(),
        }
    })
}

/// Reals the calls set: ordinary poses, one the mooring cannot solve, and values that must be
/// refused.
const REALS: [f64; 12] = [
    0.0,
    5.0,
    -400.0,
    f64::NAN,
    f64::INFINITY,
    1.0,
    0.1,
    -1e300,
    1e-300,
    320.0,
    -2.0,
    f64::NEG_INFINITY,
];
const INTEGERS: [i32; 7] = [1, 2, 3, 0, 4, -1, i32::MAX];

/// The fuzzer's bytes as decisions (zeros once they run out).
struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }

    fn done(&self) -> bool {
        self.at >= self.data.len()
    }

    fn pick<T: Copy>(&mut self, from: &[T]) -> T {
        from[self.byte() as usize % from.len()]
    }

    /// True with probability about 1/n.
    fn one_in(&mut self, n: u8) -> bool {
        self.byte().is_multiple_of(n)
    }
}

/// An FMU state the sequence made, and what the oracle knows of it.
struct State {
    pointer: fmi2FMUstate,
    /// Not freed (nor its address reused by a later state).
    live: bool,
    phase: Phase,
    time: f64,
    terminated: bool,
}

/// A serialized state and the phase and time of the state it was made from.
struct Serialized {
    bytes: Vec<u8>,
    phase: Phase,
    time: f64,
    terminated: bool,
}

/// What the oracle expects of the instance.
struct Expected {
    phase: Phase,
    /// fmi2LastSuccessfulTime [s].
    time: f64,
    terminated: bool,
}

struct Run {
    component: fmi2Component,
    freed: Vec<fmi2Component>,
    expected: Expected,
    states: Vec<State>,
    serialized: Vec<Serialized>,
    calls: usize,
    in_phase: [usize; 6],
}

fn status_of(s: fmi2Status) -> Status {
    match s {
        fmi2Status_fmi2OK => Status::Ok,
        fmi2Status_fmi2Warning => Status::Warning,
        fmi2Status_fmi2Discard => Status::Discard,
        fmi2Status_fmi2Error => Status::Error,
        other => panic!("an fmi2Status this FMU never returns: {other}"),
    }
}

/// What a sequence did: how many fmi2 calls, and how many of them were checked in each phase
/// (by [`Phase::code`]).
#[derive(Debug, Default, Clone, Copy)]
pub struct Summary {
    pub calls: usize,
    pub in_phase: [usize; 6],
}

/// Runs the sequence the bytes describe.
pub fn check_calls(data: &[u8]) -> Summary {
    let mut b = Bytes { data, at: 0 };
    let mut run = Run {
        component: ptr::null_mut(),
        freed: Vec::new(),
        expected: Expected {
            phase: Phase::Instantiated,
            time: 0.0,
            terminated: false,
        },
        states: Vec::new(),
        serialized: Vec::new(),
        calls: 0,
        in_phase: [0; 6],
    };
    unsafe {
        run.instantiate(&mut b, true);
        while !b.done() && run.calls < 400 {
            run.one(&mut b);
        }
        run.finish();
    }
    Summary {
        calls: run.calls,
        in_phase: run.in_phase,
    }
}

impl Run {
    unsafe fn instantiate(&mut self, b: &mut Bytes, valid: bool) {
        let f = fixture();
        let right_type = valid || !b.one_in(4);
        let right_guid = valid || !b.one_in(4);
        let right_resources = valid || !b.one_in(4);
        let bad = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let elsewhere = CString::new("file:///nonexistent/resources").unwrap();
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: ptr::null_mut(),
        };
        let with_callbacks = valid || !b.one_in(3);
        let c = fmi2Instantiate(
            c"fuzz".as_ptr(),
            if right_type {
                fmi2Type_fmi2CoSimulation
            } else {
                fmi2Type_fmi2ModelExchange
            },
            if right_guid {
                f.guid.as_ptr()
            } else {
                bad.as_ptr()
            },
            if right_resources {
                f.resources.as_ptr()
            } else {
                elsewhere.as_ptr()
            },
            if with_callbacks {
                &callbacks
            } else {
                ptr::null()
            },
            0,
            b.byte() as i32 % 2,
        );
        self.calls += 1;
        let ok = right_type && right_guid && right_resources;
        assert_eq!(!c.is_null(), ok, "fmi2Instantiate");
        if ok {
            if !self.component.is_null() {
                fmi2FreeInstance(self.component);
                self.freed.push(self.component);
            }
            self.freed.retain(|&p| p != c); // an address the allocator reused
            self.component = c;
            self.expected = Expected {
                phase: Phase::Instantiated,
                time: 0.0,
                terminated: false,
            };
        }
    }

    /// One call, chosen by the bytes, checked against the oracle.
    unsafe fn one(&mut self, b: &mut Bytes) {
        let choice = b.byte() as usize % (CALLS.len() + 3);
        if choice == CALLS.len() {
            let valid = !b.one_in(3);
            return self.instantiate(b, valid);
        }
        if choice == CALLS.len() + 1 {
            return self.on_freed_instance(b);
        }
        if self.component.is_null() {
            return self.instantiate(b, true);
        }
        if choice == CALLS.len() + 2 {
            return self.initialize_and_step(b);
        }
        let call = CALLS[choice];
        if call == Call::FreeInstance {
            fmi2FreeInstance(self.component);
            self.calls += 1;
            self.freed.push(self.component);
            self.component = ptr::null_mut();
            return;
        }
        let before = self.expected.phase;
        self.in_phase[before.code() as usize] += 1;
        let allowed = call.allowed_in(before);
        let (status, restored) = self.call(b, call);
        let status = status_of(status);
        self.calls += 1;
        assert!(
            allowed || status == Status::Error,
            "{} was accepted ({status:?}) in the {} phase, which the table forbids",
            call.name(),
            before.name()
        );
        let mut next = call.next(before, Outcome::Returned(status));
        if let (Call::SetFMUstate, Some(state), Status::Ok) = (call, restored, status) {
            next = state.phase;
            self.expected.time = state.time;
            // A restored state is a failed step's exactly when it was saved in StepFailed.
            self.expected.terminated = state.phase == Phase::StepFailed;
        }
        if call == Call::Reset && status == Status::Ok {
            self.expected.time = 0.0;
            self.expected.terminated = false;
        }
        self.expected.phase = next;
        let instance = &*(self.component as *const Instance);
        assert_eq!(
            instance.phase(),
            next,
            "after {} ({status:?}) in the {} phase",
            call.name(),
            before.name()
        );
        assert_eq!(
            instance.terminated(),
            self.expected.terminated,
            "fmi2Terminated"
        );
        assert_eq!(
            instance.last_successful_time().to_bits(),
            self.expected.time.to_bits(),
            "fmi2LastSuccessfulTime after {}",
            call.name()
        );
    }

    /// A call on an instance already freed: refused, nothing touched.
    unsafe fn on_freed_instance(&mut self, b: &mut Bytes) {
        let Some(&c) = self.freed.last() else {
            return;
        };
        if c == self.component {
            return;
        }
        let status = match b.byte() % 4 {
            0 => fmi2DoStep(c, 0.0, 0.1, 1),
            1 => fmi2Reset(c),
            2 => {
                let mut v = 0.0;
                let vr = fixture().reals[0];
                fmi2GetReal(c, &vr, 1, &mut v)
            }
            _ => fmi2Terminate(c),
        };
        self.calls += 1;
        assert_eq!(status, fmi2Status_fmi2Error, "a call on a freed instance");
        fmi2FreeInstance(c); // a second free is ignored
    }

    /// Drives the instance to stepping and takes steps from the right time: the sequences
    /// reach StepComplete and StepFailed often.
    unsafe fn initialize_and_step(&mut self, b: &mut Bytes) {
        let c = self.component;
        let track = |run: &mut Run, call: Call, s: fmi2Status| {
            run.calls += 1;
            let before = run.expected.phase;
            let status = status_of(s);
            assert!(call.allowed_in(before) || status == Status::Error);
            run.expected.phase = call.next(before, Outcome::Returned(status));
        };
        if self.expected.phase == Phase::Instantiated {
            let s = fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
            if s == fmi2Status_fmi2OK {
                self.expected.time = 0.0;
            }
            track(self, Call::SetupExperiment, s);
            let s = fmi2EnterInitializationMode(c);
            track(self, Call::EnterInitializationMode, s);
        }
        if self.expected.phase == Phase::InitializationMode {
            let s = fmi2ExitInitializationMode(c);
            track(self, Call::ExitInitializationMode, s);
        }
        if self.expected.phase == Phase::StepComplete {
            let vr = fixture().reals[b.byte() as usize % 3];
            let value = b.pick(&[0.0, 2.0, -400.0, 1.0]);
            let s = fmi2SetReal(c, &vr, 1, &value);
            track(self, Call::SetReal, s);
            self.step(b, self.expected.time, 0.1);
        }
        let instance = &*(c as *const Instance);
        assert_eq!(instance.phase(), self.expected.phase);
    }

    /// fmi2DoStep, with the oracle's time bookkeeping.
    unsafe fn step(&mut self, _b: &mut Bytes, current: f64, h: f64) -> fmi2Status {
        let before = self.expected.phase;
        let s = fmi2DoStep(self.component, current, h, 1);
        self.calls += 1;
        let status = status_of(s);
        let on_time = current == self.expected.time && h.is_finite() && h >= 0.0;
        if before == Phase::StepComplete && on_time {
            assert_ne!(
                status,
                Status::Error,
                "a valid step from the last step's end"
            );
        }
        if before == Phase::StepComplete {
            match status {
                Status::Ok | Status::Warning => {
                    self.expected.time = current + h;
                    self.expected.terminated = false;
                }
                Status::Discard => {
                    self.expected.time = current;
                    self.expected.terminated = true;
                }
                Status::Error => {}
            }
        }
        self.expected.phase = Call::DoStep.next(before, Outcome::Returned(status));
        s
    }

    /// Makes `call` with arguments from the bytes. Returns its status and, for a restore, the
    /// state restored.
    unsafe fn call(&mut self, b: &mut Bytes, call: Call) -> (fmi2Status, Option<StateInfo>) {
        let c = self.component;
        let f = fixture();
        let null = b.one_in(5);
        let n = (b.byte() % 3) as usize;
        let status = match call {
            Call::SetDebugLogging => fmi2SetDebugLogging(c, b.byte() as i32 % 2, 0, ptr::null()),
            Call::SetupExperiment => {
                let start = b.pick(&[0.0, 1.0, f64::NAN, -5.0]);
                let s = fmi2SetupExperiment(c, 0, 0.0, start, 0, 0.0);
                if s == fmi2Status_fmi2OK {
                    self.expected.time = start;
                }
                s
            }
            Call::EnterInitializationMode => fmi2EnterInitializationMode(c),
            Call::ExitInitializationMode => fmi2ExitInitializationMode(c),
            Call::Terminate => fmi2Terminate(c),
            Call::Reset => fmi2Reset(c),
            Call::GetReal | Call::GetInteger | Call::GetBoolean | Call::GetString => {
                self.get(b, call, n, null)
            }
            Call::SetReal | Call::SetInteger | Call::SetBoolean | Call::SetString => {
                self.set(b, call, n, null)
            }
            Call::GetFMUstate => self.get_state(b),
            Call::SetFMUstate => {
                let (pointer, info) = self.some_state(b);
                return (fmi2SetFMUstate(c, pointer), info);
            }
            Call::FreeFMUstate => self.free_state(b),
            Call::SerializedFMUstateSize => {
                let (pointer, _) = self.some_state(b);
                let mut size = 0usize;
                fmi2SerializedFMUstateSize(
                    c,
                    pointer,
                    if null { ptr::null_mut() } else { &mut size },
                )
            }
            Call::SerializeFMUstate => self.serialize(b),
            Call::DeSerializeFMUstate => self.deserialize(b),
            Call::GetDirectionalDerivative => {
                let unknowns: Vec<u32> = (0..n).map(|_| b.pick(&f.outputs)).collect();
                let knowns: Vec<u32> = (0..n).map(|_| b.pick(&f.knowns)).collect();
                let dv: Vec<f64> = (0..n)
                    .map(|_| b.pick(&[1.0, 0.0, f64::NAN, -3.0]))
                    .collect();
                let mut out = vec![0.0; n];
                fmi2GetDirectionalDerivative(
                    c,
                    unknowns.as_ptr(),
                    n,
                    if null { ptr::null() } else { knowns.as_ptr() },
                    n,
                    dv.as_ptr(),
                    out.as_mut_ptr(),
                )
            }
            Call::SetRealInputDerivatives => {
                fmi2SetRealInputDerivatives(c, ptr::null(), n, ptr::null(), ptr::null())
            }
            Call::GetRealOutputDerivatives => {
                fmi2GetRealOutputDerivatives(c, ptr::null(), n, ptr::null(), ptr::null_mut())
            }
            Call::DoStep => {
                let current = if b.one_in(4) {
                    b.pick(&[0.0, -1.0, f64::NAN, 1e9, self.expected.time + 0.05])
                } else {
                    self.expected.time
                };
                let h = b.pick(&[0.1, 0.0, 1.0, -0.1, f64::INFINITY]);
                // `step` keeps the oracle's times; the phase is checked by the caller.
                let before = self.expected.phase;
                let s = self.step(b, current, h);
                self.expected.phase = before;
                s
            }
            Call::CancelStep => fmi2CancelStep(c),
            Call::GetStatus => {
                let mut v = fmi2Status_fmi2OK;
                fmi2GetStatus(
                    c,
                    b.byte() as u32 % 5,
                    if null { ptr::null_mut() } else { &mut v },
                )
            }
            Call::GetRealStatus => self.real_status(b, null),
            Call::GetIntegerStatus => {
                let mut v = 0;
                fmi2GetIntegerStatus(c, b.byte() as u32 % 5, &mut v)
            }
            Call::GetBooleanStatus => self.boolean_status(b, null),
            Call::GetStringStatus => {
                let mut v: fmi2String = ptr::null();
                fmi2GetStringStatus(c, b.byte() as u32 % 5, &mut v)
            }
            Call::FreeInstance => unreachable!("handled by the caller"),
        };
        (status, None)
    }

    unsafe fn get(&mut self, b: &mut Bytes, call: Call, n: usize, null: bool) -> fmi2Status {
        let c = self.component;
        let f = fixture();
        let from = match call {
            Call::GetInteger => &f.integers,
            Call::GetBoolean => &f.booleans,
            _ => &f.reals,
        };
        let vrs: Vec<u32> = (0..n).map(|_| b.pick(from)).collect();
        let vr = if null { ptr::null() } else { vrs.as_ptr() };
        match call {
            Call::GetReal => {
                let mut out = vec![0.0; n];
                fmi2GetReal(c, vr, n, out.as_mut_ptr())
            }
            Call::GetInteger => {
                let mut out = vec![0; n];
                fmi2GetInteger(c, vr, n, out.as_mut_ptr())
            }
            Call::GetBoolean => {
                let mut out = vec![0; n];
                fmi2GetBoolean(c, vr, n, out.as_mut_ptr())
            }
            _ => {
                let mut out = vec![ptr::null(); n];
                fmi2GetString(c, vr, n, out.as_mut_ptr())
            }
        }
    }

    unsafe fn set(&mut self, b: &mut Bytes, call: Call, n: usize, null: bool) -> fmi2Status {
        let c = self.component;
        let f = fixture();
        let from = match call {
            Call::SetInteger => &f.integers,
            Call::SetBoolean => &f.booleans,
            _ => &f.reals,
        };
        let vrs: Vec<u32> = (0..n).map(|_| b.pick(from)).collect();
        let vr = if null { ptr::null() } else { vrs.as_ptr() };
        match call {
            Call::SetReal => {
                let values: Vec<f64> = (0..n).map(|_| b.pick(&REALS)).collect();
                fmi2SetReal(c, vr, n, values.as_ptr())
            }
            Call::SetInteger => {
                let values: Vec<i32> = (0..n).map(|_| b.pick(&INTEGERS)).collect();
                fmi2SetInteger(c, vr, n, values.as_ptr())
            }
            Call::SetBoolean => {
                let values: Vec<i32> = (0..n).map(|_| b.byte() as i32 % 3).collect();
                fmi2SetBoolean(c, vr, n, values.as_ptr())
            }
            _ => {
                let text = c"text";
                let values = vec![text.as_ptr(); n];
                fmi2SetString(c, vr, n, values.as_ptr())
            }
        }
    }

    /// A state pointer to pass: one made (live or freed), null, or one never made.
    fn some_state(&mut self, b: &mut Bytes) -> (fmi2FMUstate, Option<StateInfo>) {
        let k = b.byte() as usize;
        if k.is_multiple_of(8) {
            return (ptr::null_mut(), None);
        }
        if k % 8 == 1 || self.states.is_empty() {
            // An address no state has (the registry refuses it without reading it).
            return (8usize as fmi2FMUstate, None);
        }
        let pointer = self.states[k % self.states.len()].pointer;
        // The live state at that address, if any (a freed state's address may be reused).
        let info = self
            .states
            .iter()
            .find(|s| s.pointer == pointer && s.live)
            .map(|s| StateInfo {
                phase: s.phase,
                time: s.time,
                terminated: s.terminated,
            });
        (pointer, info)
    }

    /// Records a state the FMU handed out at `pointer` with the instance's current phase.
    fn record(&mut self, pointer: fmi2FMUstate, info: StateInfo) {
        for s in self.states.iter_mut().filter(|s| s.pointer == pointer) {
            s.live = false; // the address was reused: the old entry is this new state
        }
        self.states.push(State {
            pointer,
            live: true,
            phase: info.phase,
            time: info.time,
            terminated: info.terminated,
        });
    }

    fn now(&self) -> StateInfo {
        StateInfo {
            phase: self.expected.phase,
            time: self.expected.time,
            terminated: self.expected.terminated,
        }
    }

    unsafe fn get_state(&mut self, b: &mut Bytes) -> fmi2Status {
        let c = self.component;
        if b.one_in(6) {
            return fmi2GetFMUstate(c, ptr::null_mut());
        }
        let overwrite = !b.one_in(3) && !self.states.is_empty();
        let (mut pointer, info) = if overwrite {
            self.some_state(b)
        } else {
            (ptr::null_mut(), None)
        };
        let given = pointer;
        let s = fmi2GetFMUstate(c, &mut pointer);
        if s == fmi2Status_fmi2OK {
            if given.is_null() {
                self.record(pointer, self.now());
            } else {
                assert!(info.is_some(), "a dead or foreign state was overwritten");
                assert_eq!(pointer, given);
                let now = self.now();
                for st in self
                    .states
                    .iter_mut()
                    .filter(|st| st.pointer == given && st.live)
                {
                    st.phase = now.phase;
                    st.time = now.time;
                    st.terminated = now.terminated;
                }
            }
        }
        s
    }

    unsafe fn free_state(&mut self, b: &mut Bytes) -> fmi2Status {
        let (mut pointer, info) = self.some_state(b);
        let given = pointer;
        let s = fmi2FreeFMUstate(self.component, &mut pointer);
        if s == fmi2Status_fmi2OK && !given.is_null() {
            assert!(info.is_some(), "a dead or foreign state was freed");
            assert!(pointer.is_null());
            for st in self.states.iter_mut().filter(|st| st.pointer == given) {
                st.live = false;
            }
        }
        s
    }

    unsafe fn serialize(&mut self, b: &mut Bytes) -> fmi2Status {
        let c = self.component;
        let (pointer, info) = self.some_state(b);
        let mut size = 0usize;
        let s = fmi2SerializedFMUstateSize(c, pointer, &mut size);
        self.calls += 1;
        if s != fmi2Status_fmi2OK {
            return fmi2SerializeFMUstate(c, pointer, ptr::null_mut(), 0);
        }
        let short = b.one_in(5);
        let mut buffer = vec![0 as fmi2Byte; size];
        let given = if short { size / 2 } else { size };
        let s = fmi2SerializeFMUstate(c, pointer, buffer.as_mut_ptr(), given);
        if s == fmi2Status_fmi2OK {
            assert!(!short, "a short buffer was accepted");
            let info = info.expect("a dead or foreign state was serialized");
            self.serialized.push(Serialized {
                bytes: buffer.iter().map(|&x| x as u8).collect(),
                phase: info.phase,
                time: info.time,
                terminated: info.terminated,
            });
        }
        s
    }

    unsafe fn deserialize(&mut self, b: &mut Bytes) -> fmi2Status {
        let c = self.component;
        let Some(k) = (!self.serialized.is_empty()).then(|| b.byte() as usize) else {
            let mut out = ptr::null_mut();
            return fmi2DeSerializeFMUstate(c, ptr::null(), 3, &mut out);
        };
        let source = &self.serialized[k % self.serialized.len()];
        let mut bytes = source.bytes.clone();
        let changed = b.one_in(3) && !bytes.is_empty();
        if changed {
            let at = b.byte() as usize * 7919 % bytes.len();
            bytes[at] ^= b.byte() | 1;
        }
        let info = StateInfo {
            phase: source.phase,
            time: source.time,
            terminated: source.terminated,
        };
        let mut out = ptr::null_mut();
        let s =
            fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut out);
        if s == fmi2Status_fmi2OK {
            assert!(!changed, "a changed serialized state was accepted");
            self.record(out, info);
        }
        s
    }

    unsafe fn real_status(&mut self, b: &mut Bytes, null: bool) -> fmi2Status {
        let kind = b.byte() as u32 % 5;
        let mut v = f64::NAN;
        let s = fmi2GetRealStatus(
            self.component,
            kind,
            if null { ptr::null_mut() } else { &mut v },
        );
        if s == fmi2Status_fmi2OK {
            assert_eq!(
                v.to_bits(),
                self.expected.time.to_bits(),
                "fmi2LastSuccessfulTime"
            );
        }
        s
    }

    unsafe fn boolean_status(&mut self, b: &mut Bytes, null: bool) -> fmi2Status {
        let kind = b.byte() as u32 % 5;
        let mut v = -1;
        let s = fmi2GetBooleanStatus(
            self.component,
            kind,
            if null { ptr::null_mut() } else { &mut v },
        );
        if s == fmi2Status_fmi2OK {
            assert_eq!(v != 0, self.expected.terminated, "fmi2Terminated");
        }
        s
    }

    /// Frees every live state and the instance (the fuzzer checks for leaks).
    unsafe fn finish(&mut self) {
        if self.component.is_null() {
            self.instantiate(&mut Bytes { data: &[], at: 0 }, true);
        }
        for s in self.states.iter_mut().filter(|s| s.live) {
            let mut p = s.pointer;
            let status = fmi2FreeFMUstate(self.component, &mut p);
            assert_eq!(status, fmi2Status_fmi2OK, "freeing a live state");
            s.live = false;
        }
        fmi2FreeInstance(self.component);
        self.component = ptr::null_mut();
    }
}

/// The phase, time and fmi2Terminated a state restores.
#[derive(Clone, Copy)]
struct StateInfo {
    phase: Phase,
    time: f64,
    terminated: bool,
}
