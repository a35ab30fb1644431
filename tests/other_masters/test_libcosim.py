"""The OC3 Hywind FMU run by OSP libcosim (libcosimpy), a master independent of fmpy: it parses
modelDescription.xml with FMI Library, unzips the FMU itself and drives the C ABI from C++.

1. Zero offset, 10 steps of 0.1 s: every line's H and fairlead tension equal MAP++'s OpenFAST
   r-test values (the same references tests/system_reference.rs checks the solver against).
2. A surge ramp fed through libcosim's override manipulator, 10 steps: the outputs after every
   step equal fmpy's for the same sequence of fmi2SetReal / fmi2DoStep calls.
3. The same ramp with a pose that cannot be solved (platform.z = -400 m, the fairleads below
   the seabed) from step 5: with solver.on_failure = 1 (stop) the execution ends in its error
   state at the last good step; with 2 (hold) and 3 (hold quietly, every call fmi2OK) it runs
   to the end with solver.ok false while the pose is unsolvable (see the tests' docstrings
   for exactly what libcosim does).
"""

import json
import math
import subprocess
import sys
import textwrap

import pytest

from libcosimpy.CosimEnums import CosimErrorCode, CosimExecutionState, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

STEP = 0.1  # s
STEPS = 10
NANOS = 1_000_000_000

# MAP++ r-test summary for OC3 Hywind at zero offset (line 1; all three lines are the same).
MAP_H = 736_939.290  # N
MAP_T_FAIR = 911_089.457  # N
# 40-digit single-line reference for H (single_line.json F01_OC3).
H_40_DIGIT = 736_939.290_139_502_5  # N

LINES = (1, 2, 3)
OUTPUTS = [f"line[{k}].{q}" for k in LINES for q in ("H", "V", "T_fair", "T_anch")] + [
    f"platform.{d}" for d in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
]


@pytest.fixture(autouse=True)
def quiet_libcosim():
    # libcosim logs every FMI Library call at debug level by default.
    log_output_level(CosimLogLevel.WARNING)


def close(a, b, rel):
    return math.isclose(a, b, rel_tol=rel, abs_tol=0.0)


def execution_with(fmu_path):
    execution = CosimExecution.from_step_size(step_size=int(STEP * NANOS))
    slave = CosimLocalSlave(fmu_path=str(fmu_path), instance_name="oc3")
    index = execution.add_local_slave(local_slave=slave)
    assert index == 0, f"add_local_slave returned {index}"
    references = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    # Keep the slave object alive as long as the execution.
    return execution, slave, index, references


def assert_success(execution, steps):
    status = execution.status()
    assert CosimErrorCode(status.error_code) == CosimErrorCode.SUCCESS, status
    assert status.current_time == steps * int(STEP * NANOS), status
    assert CosimExecutionState(status.state) == CosimExecutionState.STOPPED, status


def test_variables_seen_by_libcosim(oc3_pose_fmu):
    execution, _slave, index, references = execution_with(oc3_pose_fmu)
    for name in OUTPUTS + [f"platform.{d}" for d in ("x", "y", "z", "roll", "pitch", "yaw")]:
        assert name in references, f"libcosim does not list {name}"
    assert execution.num_slave_variables(index) == len(references)


def test_zero_offset_ten_steps_match_map_reference(oc3_pose_fmu):
    execution, _slave, index, references = execution_with(oc3_pose_fmu)
    observer = CosimObserver.create_time_series()
    assert execution.add_observer(observer=observer)
    watched = [f"line[{k}].{q}" for k in LINES for q in ("H", "T_fair")]
    for name in watched:
        assert observer.start_time_series(index, references[name], CosimVariableType.REAL)

    assert execution.simulate_until(target_time=STEPS * int(STEP * NANOS)), execution.status()
    assert_success(execution, STEPS)

    for name in watched:
        times, steps, values = observer.time_series_real_samples(
            index, references[name], from_step=1, sample_count=STEPS
        )
        assert list(steps) == list(range(1, STEPS + 1)), f"{name}: steps {steps}"
        assert list(times) == [k * int(STEP * NANOS) for k in range(1, STEPS + 1)], times
        reference = MAP_H if name.endswith(".H") else MAP_T_FAIR
        for step, value in zip(steps, values):
            assert close(value, reference, 1e-6), f"{name} at step {step}: {value} vs MAP++ {reference}"
            if name.endswith(".H"):
                assert close(value, H_40_DIGIT, 1e-9), f"{name} at step {step}: {value}"
        # Nothing moves: every step gives the same value.
        assert len(set(values)) == 1, f"{name}: {values}"


def surge(step):
    """Surge [m] set before step `step` (1-based): a ramp to 10 m."""
    return 1.0 * step


def fmpy_ramp(fmu_path, names):
    """fmpy's outputs after each step of the ramp: fmi2SetReal(platform.x) + fmi2DoStep +
    fmi2GetReal, starting from an initialization at zero pose."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    description = read_model_description(str(fmu_path))
    references = {v.name: v.valueReference for v in description.modelVariables}
    directory = extract(str(fmu_path))
    fmu = FMU2Slave(
        guid=description.guid,
        unzipDirectory=directory,
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="oc3_fmpy",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    rows = []
    for step in range(1, STEPS + 1):
        fmu.setReal([references["platform.x"]], [surge(step)])
        fmu.doStep(currentCommunicationPoint=(step - 1) * STEP, communicationStepSize=STEP)
        rows.append(fmu.getReal([references[n] for n in names]))
    fmu.terminate()
    fmu.freeInstance()
    return rows


def test_surge_ramp_equals_fmpy(oc3_pose_fmu):
    execution, _slave, index, references = execution_with(oc3_pose_fmu)
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    manipulator = CosimManipulator.create_override()
    assert execution.add_manipulator(manipulator=manipulator)

    output_references = [references[n] for n in OUTPUTS]
    libcosim_rows = []
    for step in range(1, STEPS + 1):
        assert manipulator.slave_real_values(index, [references["platform.x"]], [surge(step)])
        assert execution.step(), execution.status()
        assert observer.last_real_values(index, [references["platform.x"]]) == [surge(step)]
        libcosim_rows.append(observer.last_real_values(index, output_references))
    # Stepped with step(), not simulate_until: the execution is not stopped, only advanced.
    status = execution.status()
    assert CosimErrorCode(status.error_code) == CosimErrorCode.SUCCESS, status
    assert status.current_time == STEPS * int(STEP * NANOS), status

    fmpy_rows = fmpy_ramp(oc3_pose_fmu, OUTPUTS)
    for step, (ours, theirs) in enumerate(zip(libcosim_rows, fmpy_rows), start=1):
        for name, a, b in zip(OUTPUTS, ours, theirs):
            scale = max(abs(x) for x in theirs[:12]) if name.startswith("line") else max(
                abs(x) for x in theirs[12:]
            )
            assert abs(a - b) <= 1e-12 * max(abs(b), scale), (
                f"step {step} ({surge(step)} m surge), {name}: libcosim {a!r}, fmpy {b!r}"
            )

    # The ramp moves the platform towards line 1's anchor (+x): line 1 slackens step by step,
    # and the surge load restores the platform (-x) more and more.
    h1 = [row[OUTPUTS.index("line[1].H")] for row in libcosim_rows]
    fx = [row[OUTPUTS.index("platform.Fx")] for row in libcosim_rows]
    assert all(a > b for a, b in zip([MAP_H] + h1, h1)), h1
    assert all(a > b for a, b in zip([0.0] + fx, fx)), fx
    # At 10 m surge (the last step) line 1's H is the value msqs's own solver gives there
    # (fmu-build/tests/load_with_fmi_crate.rs checks the FMU against it to 1e-12).
    assert close(h1[-1], 523_648.149_880_638, 1e-9), h1[-1]


# ---- a pose that cannot be solved ----------------------------------------------------------

FAIL_STEP = 5  # platform.z = -400 m is set before this step (1-based) ...
BACK_STEP = 8  # ... and 0 again before this one (hold only)
Z_BAD = -400.0  # m
COSIM_ERRC_SIMULATION_ERROR = 11  # libcosimc's cosim_errc; libcosimpy 0.0.6's enum lacks it
TIMEOUT = 120  # s, for the subprocess (the runs take milliseconds)

# Run in a subprocess, so that a hang or a crash in libcosim fails the test instead of pytest.
# It prints one JSON line: per step the return of execution.step() (or, with "until", of
# simulate_until to the end), the execution status, libcosimc's last error and the observer's
# last values. libcosim logs at debug level, so that the FMU's own messages reach its log
# (libcosim logs an fmi2Discard from the FMU at debug level, an fmi2Warning at warning level).
RUN = textwrap.dedent(
    """
    import json, sys, time
    from ctypes import c_int
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy._internal import get_last_error_message, libcosimc, wrap_function

    fmu, on_failure, how, fail_step, back_step, z_bad = sys.argv[1:7]
    on_failure, fail_step, back_step, z_bad = int(on_failure), int(fail_step), int(back_step), float(z_bad)
    log_output_level(CosimLogLevel.DEBUG)
    last_error_code = wrap_function(lib=libcosimc(), funcname="cosim_last_error_code",
                                    argtypes=[], restype=c_int)
    step_ns = {step_ns}
    execution = CosimExecution.from_step_size(step_size=step_ns)
    slave = CosimLocalSlave(fmu_path=fmu, instance_name="oc3")
    index = execution.add_local_slave(local_slave=slave)
    refs = {{v.name.decode(): v.reference for v in execution.slave_variables(index)}}
    initial = (execution.integer_initial_value(index, refs["solver.on_failure"], on_failure)
               if on_failure else None)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=manipulator)
    reals = {reals}

    def status():
        st = execution.status()
        return {{"time": st.current_time, "state": st.state, "error_code": st.error_code}}

    def observed():
        return {{
            "real": dict(zip(reals, observer.last_real_values(index, [refs[n] for n in reals]))),
            "ok": [bool(b) for b in observer.last_boolean_values(index, [refs["solver.ok"]])],
            "integer": observer.last_integer_values(
                index, [refs["solver.on_failure"], refs["solver.iterations"]]),
        }}

    def inputs(step):
        manipulator.slave_real_values(index, [refs["platform.x"]], [1.0 * step])
        if step == fail_step:
            manipulator.slave_real_values(index, [refs["platform.z"]], [z_bad])
        if step == back_step:
            manipulator.slave_real_values(index, [refs["platform.z"]], [0.0])

    rows = []
    start = time.monotonic()
    if how == "step":
        for step in range(1, {steps} + 2):  # one step past the end: what a failed run does next
            inputs(step)
            ok = execution.step()
            row = {{"step": step, "ok": ok, "status": status(), "observed": observed()}}
            if not ok:
                row["error"] = [last_error_code(), get_last_error_message()]
            rows.append(row)
    else:
        # simulate_until to the failure's step, then (the failed pose set) to the end
        inputs(fail_step - 1)
        ok = execution.simulate_until(target_time=(fail_step - 1) * step_ns)
        rows.append({{"step": fail_step - 1, "ok": ok, "status": status(), "observed": observed()}})
        inputs(fail_step)
        ok = execution.simulate_until(target_time={steps} * step_ns)
        row = {{"step": {steps}, "ok": ok, "status": status(), "observed": observed()}}
        if not ok:
            row["error"] = [last_error_code(), get_last_error_message()]
        rows.append(row)
    elapsed = time.monotonic() - start
    print("RESULT " + json.dumps({{"initial": initial, "rows": rows, "elapsed": elapsed}}))
    """
)
WATCHED = [f"line[{k}].{q}" for k in LINES for q in ("H", "T_fair")] + [
    "platform.Fx", "platform.Mz", "platform.x", "platform.z", "solver.residual"]


def run_failure(fmu_path, on_failure, how="step"):
    """(the JSON of RUN, libcosim's log) for `on_failure` (0: not set, the start value)."""
    script = RUN.format(step_ns=int(STEP * NANOS), reals=repr(WATCHED), steps=STEPS)
    done = subprocess.run(
        [sys.executable, "-c", script, str(fmu_path), str(on_failure), how,
         str(FAIL_STEP), str(BACK_STEP), str(Z_BAD)],
        capture_output=True, text=True, timeout=TIMEOUT,
    )
    assert done.returncode == 0, f"exit {done.returncode}:\n{done.stderr[-4000:]}"
    # libcosim logs to stdout and stderr: the result is the line marked RESULT
    (line,) = [x for x in done.stdout.splitlines() if x.startswith("RESULT ")]
    return json.loads(line[len("RESULT "):]), done.stdout + done.stderr


def fmu_messages(log, status):
    """The messages the FMU logged through libcosim with fmi2 status `status`."""
    tag = f"[FMI status={status}, category=logStatus{status.capitalize()}] "
    return [line.split(tag, 1)[1] for line in log.splitlines() if tag in line]


def test_stop_on_failure_ends_the_execution(oc3_pose_fmu):
    """solver.on_failure = 1 (stop, the start value; here set with integer_initial_value):
    the FMU's fmi2DoStep of step 5 returns fmi2Discard (fmi2Terminated set) and the instance is
    in StepFailed. libcosim (libcosimpy 0.0.6) does not ask fmi2GetBooleanStatus: for it a
    discarded step is a failed step, and
    - execution.step() returns False; libcosimc's last error is COSIM_ERRC_SIMULATION_ERROR
      (11) "Simulation error: oc3: Step not complete"; the status says state ERROR with
      current_time at the end of step 4, the last good one (its error_code stays SUCCESS: that
      field reports errors of an asynchronous execution.start());
    - the observer is not updated after the failed step: it keeps step 4's values, solver.ok
      true and platform.z 0 (libcosim never reads the outputs that hold the kept solution);
    - each further step() sets the override's inputs first, which the FMU refuses in
      StepFailed (fmi2SetReal: fmi2Error naming the failed step's time, 0.4 s): step() is
      False with libcosim's "Model error: ..." and that message, nothing changes, and the
      execution stays in its error state at 0.4 s to the end, having lost no result;
    - the FMU's Discard reaches libcosim's log at debug level, the refusals at error level.
    No hang, no crash: the whole run takes milliseconds."""
    result, log = run_failure(oc3_pose_fmu, 1)
    assert result["initial"] is True
    rows = result["rows"]
    ns = int(STEP * NANOS)
    last_good = rows[FAIL_STEP - 2]["observed"]
    refused = ("Simulation error: oc3: Model error: fmi2SetReal is not allowed in the step "
               "failed state: the step from t = 0.4 s failed (solver.on_failure = 1, stop); "
               "restore a state with fmi2SetFMUstate or call fmi2Reset\n")
    for row in rows:
        k = row["step"]
        observed = row["observed"]
        assert observed["integer"][0] == 1
        if k < FAIL_STEP:
            assert row["ok"] is True, row
            assert row["status"] == {"time": k * ns, "state": 0, "error_code": 0}, row
            assert observed["ok"] == [True]
            assert observed["real"]["platform.x"] == surge(k)
            assert observed["real"]["platform.z"] == 0.0
            continue
        assert row["ok"] is False, row
        assert row["status"] == {
            "time": (FAIL_STEP - 1) * ns,
            "state": CosimExecutionState.ERROR.value,
            "error_code": CosimErrorCode.SUCCESS.value,
        }, row
        message = "Simulation error: oc3: Step not complete\n" if k == FAIL_STEP else refused
        assert row["error"] == [COSIM_ERRC_SIMULATION_ERROR, message], row
        assert observed == last_good, (k, observed, last_good)
    assert last_good["real"]["platform.x"] == surge(FAIL_STEP - 1)
    # what the FMU said: one Discard, with the solve's reason; then one refusal per step()
    discards = fmu_messages(log, "discard")
    assert len(discards) == 1, discards
    assert discards[0].startswith("fmi2DoStep: the mooring could not be solved: element 1: the "
                                  "anchor is on the seabed but the fairlead is 150 m below it")
    assert "(step from t = 0.4 s); solver.on_failure = 1 (stop)" in discards[0], discards[0]
    errors = fmu_messages(log, "error")
    assert len(errors) == STEPS + 1 - FAIL_STEP, errors
    assert all("not allowed in the step failed state" in m for m in errors), errors
    assert not fmu_messages(log, "warning")
    assert result["elapsed"] < 5.0, result["elapsed"]


def test_stop_on_failure_simulate_until(oc3_pose_fmu):
    """The same with simulate_until (solver.on_failure left at its start value, 1): to step 4
    it returns True; with the failed pose set, simulate_until to step 10 returns False at the
    first step, the execution in state ERROR at step 4's time, the observer at step 4."""
    result, _ = run_failure(oc3_pose_fmu, 0, how="until")
    assert result["initial"] is None
    before, after = result["rows"]
    t4 = (FAIL_STEP - 1) * int(STEP * NANOS)
    assert before["ok"] is True and before["status"] == {"time": t4, "state": 0, "error_code": 0}
    assert before["observed"]["ok"] == [True] and before["observed"]["integer"][0] == 1
    assert after["ok"] is False
    assert after["status"] == {"time": t4, "state": CosimExecutionState.ERROR.value, "error_code": 0}
    assert after["error"] == [COSIM_ERRC_SIMULATION_ERROR, "Simulation error: oc3: Step not complete\n"]
    assert after["observed"] == before["observed"]
    assert result["elapsed"] < 5.0, result["elapsed"]


def test_hold_on_failure_runs_to_the_end(oc3_pose_fmu):
    """solver.on_failure = 2 (hold), set with execution.integer_initial_value: the failed steps
    (5, 6, 7: platform.z = -400) are fmi2Warning, which libcosim takes as a completed step
    (logging the FMU's message at warning level); every step() returns True and the execution
    ends at step 10 in state STOPPED. The override is applied before each step and the
    observer samples after it, so the step's own inputs show: solver.ok (read with
    last_boolean_values) is false on steps 5-7, whose outputs are step 4's bit for bit; from
    step 8 (platform.z = 0 again) the outputs are fresh solves (at 10 m surge line 1's H is
    msqs's value there, to the solver's 1e-9)."""
    held, log = run_failure(oc3_pose_fmu, 2)
    assert held["initial"] is True
    rows = held["rows"][:STEPS]
    bad = range(FAIL_STEP, BACK_STEP)
    for k, row in enumerate(rows, start=1):
        assert row["ok"] is True, row
        assert row["status"] == {"time": k * int(STEP * NANOS), "state": 0, "error_code": 0}, row
        observed = row["observed"]
        assert observed["integer"][0] == 2
        assert observed["ok"] == [k not in bad], (k, observed)
        assert observed["real"]["platform.x"] == surge(k)
        assert observed["real"]["platform.z"] == (Z_BAD if k in bad else 0.0)
    last_good = rows[FAIL_STEP - 2]["observed"]
    for k in bad:
        observed = rows[k - 1]["observed"]
        for name in WATCHED:
            if name not in ("platform.x", "platform.z"):
                assert observed["real"][name] == last_good["real"][name], (k, name)
        assert observed["integer"][1] == last_good["integer"][1]  # solver.iterations
    # after the failure: fresh solves, line 1 slackening further as the platform moves on
    h1 = [rows[k - 1]["observed"]["real"]["line[1].H"] for k in range(FAIL_STEP - 1, STEPS + 1)]
    kept = BACK_STEP - FAIL_STEP + 1  # step 4 and the held steps 5-7
    assert h1[:kept] == [h1[0]] * kept, h1
    fresh = h1[kept:]
    assert all(a > b for a, b in zip([h1[0]] + fresh, fresh)), h1
    # at 10 m surge line 1's H is msqs's value there, as in test_surge_ramp_equals_fmpy
    assert close(fresh[-1], 523_648.149_880_638, 1e-9), fresh[-1]
    # the step past the end works as well: hold never stops the execution
    assert held["rows"][STEPS]["ok"] is True
    warnings = fmu_messages(log, "warning")
    assert len(warnings) == BACK_STEP - FAIL_STEP, warnings
    for k, m in zip(bad, warnings):
        assert m.startswith("fmi2DoStep: ") and "could not be solved" in m, m
        assert f"(step from t = {(k - 1) * STEP:g} s); solver.on_failure = 2 (hold)" in m, m
    assert not fmu_messages(log, "discard") and not fmu_messages(log, "error")


def test_hold_quietly_runs_to_the_end_with_fmi2ok(oc3_pose_fmu):
    """solver.on_failure = 3 (hold quietly): every fmi2DoStep is fmi2OK, every step() True, the
    execution at step 10 in state STOPPED; solver.ok false on steps 5-7 (platform.z = -400)
    and their outputs step 4's bit for bit, as with hold; the FMU logs nothing with a status
    above fmi2OK (no warning, discard or error in libcosim's log)."""
    quiet, log = run_failure(oc3_pose_fmu, 3)
    held, _ = run_failure(oc3_pose_fmu, 2)
    assert quiet["initial"] is True
    bad = range(FAIL_STEP, BACK_STEP)
    for k, (row, hold_row) in enumerate(zip(quiet["rows"], held["rows"]), start=1):
        assert row["ok"] is True, row
        assert row["status"] == {"time": k * int(STEP * NANOS), "state": 0, "error_code": 0}, row
        observed = row["observed"]
        assert observed["integer"][0] == 3
        assert observed["ok"] == [k not in bad], (k, observed)
        assert observed["real"] == hold_row["observed"]["real"], k
    for status in ("warning", "discard", "error"):
        assert not fmu_messages(log, status), (status, fmu_messages(log, status))
    assert quiet["elapsed"] < 5.0, quiet["elapsed"]
