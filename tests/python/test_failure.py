"""What the FMU does with a pose it cannot solve, seen from fmpy: `solver.on_failure` = 1 (stop,
the default), 2 (hold) or 3 (hold quietly), through fmpy.simulate_fmu and through FMU2Slave's
single calls.

The unsolvable pose: OC3 Hywind (320 m of water) with `platform.z = -400`, the fairleads
below the seabed the anchors lie on. The run is a surge ramp, `platform.x` 0 -> 10 m over
10 s, communication step 0.5 s, with `platform.z = -400` from t = 5 s (for hold and hold
quietly: back to 0 from t = 7 s). fmpy applies the inputs at the start of each communication step (at a time
given twice in the table, the later row) and records the outputs after it: the row at t holds
the outputs of the inputs applied at t - 0.5 s (and the inputs themselves as they were then).

simulate_fmu runs in a subprocess with a timeout, so that a master that retries a failed step
for ever fails the test instead of hanging it; so do the calls on a freed instance (a crash
fails the test instead of killing pytest).
"""
import json
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from fmpy.fmi2 import (
    fmi2Discard,
    fmi2Error,
    fmi2LastSuccessfulTime,
    fmi2OK,
    fmi2Terminated,
    fmi2True,
    fmi2Warning,
)

from test_fmu import (  # noqa: F401 (models, unzipped: fixtures)
    Slave, call, expected_outputs, floors, get_real_raw, mismatches, models, report, unzipped,
)

CASE = ("oc3", "pose")
STOP, HOLD, QUIET = 1, 2, 3
DT = 0.5  # s, the communication step
T_FAIL = 5.0  # s, platform.z = -400 from here
T_BACK = 7.0  # s, and back to 0 from here (hold only)
Z_BAD = -400.0  # m
TIMEOUT = 120.0  # s, for a subprocess (each run takes well under a second of solving)

TENSIONS = [f"line[{k}].{q}" for k in (1, 2, 3) for q in ("T_fair", "T_anch", "H", "V")]
LOADS = [f"platform.{d}" for d in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
SOLVER = ["solver.ok", "solver.iterations", "solver.residual"]
OUTPUTS = ["platform.x", "platform.z"] + TENSIONS + LOADS + ["K[1,1]", "K[3,5]"] + SOLVER
# every output that holds the last good value (OC3 has no outer loop: its solver.iterations
# and solver.residual are 0 on every row)
HELD = TENSIONS + LOADS + ["K[1,1]", "K[3,5]", "solver.iterations", "solver.residual"]


def signals(mode):
    """The input table: the surge ramp, with platform.z = -400 from T_FAIL (and 0 again from
    T_BACK for hold). A time given twice is a step in the input."""
    rows = [(0.0, 0.0, 0.0), (T_FAIL, T_FAIL, 0.0), (T_FAIL, T_FAIL, Z_BAD)]
    if mode in (HOLD, QUIET):
        rows += [(T_BACK, T_BACK, Z_BAD), (T_BACK, T_BACK, 0.0)]
    rows += [(10.0, 10.0, 0.0 if mode in (HOLD, QUIET) else Z_BAD)]
    dtype = [("time", np.float64), ("platform.x", np.float64), ("platform.z", np.float64)]
    return np.array(rows, dtype=dtype)


SIMULATE = textwrap.dedent(
    """
    import json, sys, time
    import numpy as np
    from fmpy import simulate_fmu
    fmu, mode, table, out = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
    messages = []
    def logger(*args):
        messages.append([int(args[2]), args[3].decode(), args[4].decode()])
    start = time.monotonic()
    result = simulate_fmu(fmu, start_time=0.0, stop_time=10.0, output_interval={dt},
                          input=np.load(table), output={outputs},
                          start_values={{"solver.on_failure": mode}}, logger=logger)
    elapsed = time.monotonic() - start
    np.save(out, result)
    print("RESULT " + json.dumps({{"elapsed": elapsed, "messages": messages}}))
    """
)


def run_simulate_fmu(path, mode, tmp_path):
    """simulate_fmu of the surge run in a subprocess: (result rows, seconds, log records)."""
    table = tmp_path / f"signals_{mode}.npy"
    out = tmp_path / f"result_{mode}.npy"
    np.save(table, signals(mode))
    script = SIMULATE.format(dt=DT, outputs=repr(OUTPUTS))
    start = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-c", script, str(path), str(mode), str(table), str(out)],
        capture_output=True, text=True, timeout=TIMEOUT,
    )
    wall = time.monotonic() - start
    assert done.returncode == 0, f"simulate_fmu exited {done.returncode}:\n{done.stderr}"
    # (fmpy prints its own warnings to stdout: "missing input for variable ...")
    (line,) = [x for x in done.stdout.splitlines() if x.startswith("RESULT ")]
    info = json.loads(line[len("RESULT "):])
    return np.load(out), wall, info


@pytest.fixture(scope="module")
def oc3_path(fmus):
    return fmus[CASE]


def solved_rows(result, first, last):
    """Indices of the rows first <= t <= last (regular samples)."""
    return [j for j, t in enumerate(result["time"]) if first - 1e-9 <= t <= last + 1e-9]


def test_stop_ends_the_run_at_the_failure(oc3_path, tmp_path):
    """on_failure = stop: fmi2DoStep of the step from 5 s returns fmi2Discard with
    fmi2Terminated set; simulate_fmu returns, without an exception, the 11 regular rows
    0 .. 5 s and one forced sample at the last successful time, 5 s, whose outputs are the
    last good solution's (the inputs of 4.5 s) with solver.ok false."""
    result, wall, info = run_simulate_fmu(oc3_path, STOP, tmp_path)
    times = list(result["time"])
    assert times == [DT * k for k in range(11)] + [T_FAIL], times
    regular, forced = result[:-1], result[-1]
    assert all(regular["solver.ok"]), regular["solver.ok"]
    assert all(regular["platform.z"] == 0.0)
    assert not forced["solver.ok"]
    # the inputs that failed, as fmpy set them at 5 s
    assert forced["platform.z"] == Z_BAD and forced["platform.x"] == T_FAIL
    # every other output is the last good row's, bit for bit
    for name in HELD:
        assert forced[name] == regular[-1][name], (name, forced[name], regular[-1][name])
    # the ramp moved the platform: the last good row is not the first
    assert regular[-1]["line[1].H"] != regular[0]["line[1].H"]
    # one failure, one message: the Discard of fmi2DoStep, with the reason
    discards = [m for s, c, m in info["messages"] if s == fmi2Discard]
    assert len(discards) == 1, info["messages"]
    assert discards[0].startswith("fmi2DoStep: the mooring could not be solved")
    assert "step from t = 5 s" in discards[0] and "solver.on_failure = 1 (stop)" in discards[0]
    assert not [r for r in info["messages"] if r[0] in (fmi2Warning, fmi2Error)], info
    assert wall < TIMEOUT and info["elapsed"] < 10.0, (wall, info["elapsed"])


def test_hold_runs_to_the_end(oc3_path, models, solve, tmp_path):
    """on_failure = hold: every step completes (the failed ones with fmi2Warning); the rows
    5.5 .. 7 s (inputs of 5 .. 6.5 s, platform.z = -400) have solver.ok false and every
    output of the last good row (5 s: the inputs of 4.5 s); from 7.5 s (inputs of 7 s, z = 0
    again) the outputs are solved afresh, solver.ok true, and equal `msqs solve` there (the
    tolerances of test_fmu.py)."""
    result, wall, info = run_simulate_fmu(oc3_path, HOLD, tmp_path)
    times = list(result["time"])
    assert times == [DT * k for k in range(21)], times
    bad = solved_rows(result, T_FAIL + DT, T_BACK)
    assert [times[j] for j in bad] == [5.5, 6.0, 6.5, 7.0]
    assert [bool(ok) for ok in result["solver.ok"]] == [j not in bad for j in range(len(times))]
    assert all(result["platform.z"][bad] == Z_BAD)
    assert all(np.delete(result["platform.z"], bad) == 0.0)
    last_good = result[bad[0] - 1]
    assert last_good["time"] == T_FAIL
    for j in bad:
        for name in HELD:
            assert result[j][name] == last_good[name], (times[j], name)
    # fresh solves after the failure: every row differs from the held one and from the next
    # (the surge goes on), and line 1 keeps slackening as the platform moves towards it
    after = solved_rows(result, T_BACK + DT, 10.0)
    assert [times[j] for j in after] == [7.5 + DT * k for k in range(6)]
    h1 = [result["line[1].H"][j] for j in [bad[0] - 1] + after]
    assert all(a > b for a, b in zip(h1, h1[1:])), h1
    model = models[CASE]
    for j in (after[0], after[-1]):  # the inputs of 7 and 9.5 s
        pose = (float(result["platform.x"][j]), 0.0, 0.0, 0.0, 0.0, 0.0)
        cli = solve("oc3", pose)
        expected = {n: v for n, v in expected_outputs(model, cli, with_stiffness=False).items()
                    if n in TENSIONS + LOADS}
        assert len(expected) == len(TENSIONS + LOADS)
        bad_values = mismatches({n: float(result[n][j]) for n in expected}, expected, floors(model, cli))
        assert not bad_values, f"t = {times[j]}: " + report(bad_values)
    # one Warning per failed step (the 4 steps from 5 .. 6.5 s), each naming hold and its step
    warnings = [m for s, c, m in info["messages"] if s == fmi2Warning]
    assert len(warnings) == 4, info["messages"]
    for t, m in zip((5.0, 5.5, 6.0, 6.5), warnings):
        assert m.startswith("fmi2DoStep: ") and f"step from t = {t:g} s" in m, m
        assert "solver.on_failure = 2 (hold)" in m and "solver.ok is false" in m, m
    assert not [r for r in info["messages"] if r[0] in (fmi2Discard, fmi2Error)], info
    assert info["elapsed"] < 10.0, info["elapsed"]


def test_hold_quietly_runs_to_the_end_with_fmi2ok(oc3_path, tmp_path):
    """on_failure = 3 (hold quietly): every step is fmi2OK, so a master that stops at a warning
    (fmusim, OMSimulator) runs on; the rows are hold's bit for bit, solver.ok false on the rows
    of the failed steps (5.5 .. 7 s); the reasons reach the logger with status fmi2OK and
    category logStatusWarning, one per failed step; nothing is logged with a status above OK."""
    quiet, _, info = run_simulate_fmu(oc3_path, QUIET, tmp_path)
    held, _, _ = run_simulate_fmu(oc3_path, HOLD, tmp_path)
    times = list(quiet["time"])
    assert times == [DT * k for k in range(21)], times
    bad = solved_rows(quiet, T_FAIL + DT, T_BACK)
    assert [bool(ok) for ok in quiet["solver.ok"]] == [j not in bad for j in range(len(times))]
    for name in OUTPUTS:
        assert np.array_equal(quiet[name], held[name]), name
    assert not [r for r in info["messages"] if r[0] != fmi2OK], info["messages"]
    warnings = [m for s, c, m in info["messages"] if c == "logStatusWarning"]
    assert len(warnings) == 4, info["messages"]
    for t, m in zip((5.0, 5.5, 6.0, 6.5), warnings):
        assert m.startswith("fmi2DoStep: ") and f"step from t = {t:g} s" in m, m
        assert "solver.on_failure = 3 (hold quietly)" in m and "solver.ok is false" in m, m
    assert info["elapsed"] < 10.0, info["elapsed"]


# ---- single calls through FMU2Slave ----------------------------------------------------------


@pytest.fixture
def oc3(models, unzipped):
    s = Slave(models[CASE], unzipped[CASE])
    yield s
    s.free()


def booleans(s, names):
    return list(s.fmu.getBoolean(s.vrs(names)))


def integers(s, names):
    return list(s.fmu.getInteger(s.vrs(names)))


def pose(x=0.0, z=0.0):
    return [x, 0.0, z, 0.0, 0.0, 0.0]


def test_stop_status_calls(oc3):
    """After a step that failed with stop: fmi2Discard, logged; fmi2Terminated true;
    fmi2LastSuccessfulTime the start of the failed step; every output readable with fmi2OK,
    the last good values, solver.ok false; fmi2Terminate then works as usual."""
    s = oc3
    s.initialize()
    assert integers(s, ["solver.on_failure"]) == [STOP]
    for x in (1.0, 2.0):
        s.set_inputs(pose(x))
        assert s.step(DT) == fmi2OK
    assert s.fmu.getBooleanStatus(fmi2Terminated) is False
    good = s.outputs()
    good_iterations = integers(s, ["solver.iterations"])
    assert booleans(s, ["solver.ok"]) == [True]
    s.log.clear()

    s.set_inputs(pose(3.0, Z_BAD))
    assert s.step(DT) == fmi2Discard
    assert len(s.log.records) == 1, s.log.records
    status, category, message = s.log.records[0]
    assert (status, category) == (fmi2Discard, "logStatusDiscard")
    assert message.startswith("fmi2DoStep: the mooring could not be solved")
    assert "last good solution is kept" in message
    assert "step from t = 1 s" in message and "solver.on_failure = 1 (stop)" in message
    assert "the last successful time is 1 s" in message

    assert s.fmu.getBooleanStatus(fmi2Terminated) is True
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 2 * DT
    s.log.clear()
    status, values = get_real_raw(s, s.model.outputs)
    assert status == fmi2OK
    assert np.array_equal(values, good)
    assert booleans(s, ["solver.ok"]) == [False]
    assert integers(s, ["solver.iterations"]) == good_iterations
    assert list(s.get(["platform.x", "platform.z"])) == [3.0, Z_BAD]  # the inputs were taken
    assert not s.log.records, s.log.records  # reads after the reported failure: silent

    # the instance is in StepFailed: another fmi2DoStep (from the failed step's start or its
    # end) and new inputs are fmi2Error, naming the failed step, and change nothing
    for t in (s.time, s.time + DT):
        assert call(s.fmu.fmi2DoStep, s.fmu.component, t, DT, fmi2True) == fmi2Error
        status, category, message = s.log.records[-1]
        assert (status, category) == (fmi2Error, "logStatusError")
        assert "fmi2DoStep is not allowed in the step failed state" in message, message
        assert "the step from t = 1 s failed" in message, message
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 2 * DT
    assert s.fmu.getBooleanStatus(fmi2Terminated) is True
    s.log.clear()

    # what fmpy does next: fmi2Terminate, and the outputs stay readable
    assert call(s.fmu.fmi2Terminate, s.fmu.component) == fmi2OK
    assert np.array_equal(s.outputs(), good)
    assert booleans(s, ["solver.ok"]) == [False]


def test_hold_status_calls(oc3):
    """With hold a failed step is fmi2Warning (logged) and completes: fmi2Terminated stays
    false, fmi2LastSuccessfulTime is the end of the step; the outputs hold, solver.ok false;
    the next solvable pose solves, solver.ok true. on_failure is tunable: set after
    initialization."""
    s = oc3
    s.initialize()
    s.fmu.setInteger(s.vrs(["solver.on_failure"]), [HOLD])
    assert integers(s, ["solver.on_failure"]) == [HOLD]
    s.set_inputs(pose(2.0))
    assert s.step(DT) == fmi2OK
    good = s.outputs()
    s.log.clear()

    s.set_inputs(pose(3.0, Z_BAD))
    assert s.step(DT) == fmi2Warning
    s.time += DT  # the step completed (Slave.step advances only on fmi2OK)
    assert len(s.log.records) == 1, s.log.records
    status, category, message = s.log.records[0]
    assert (status, category) == (fmi2Warning, "logStatusWarning")
    assert message.startswith("fmi2DoStep: the mooring could not be solved")
    assert "step from t = 0.5 s" in message and "solver.on_failure = 2 (hold)" in message
    assert s.fmu.getBooleanStatus(fmi2Terminated) is False
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 2 * DT
    s.log.clear()
    status, values = get_real_raw(s, s.model.outputs)
    assert status == fmi2OK and np.array_equal(values, good)
    assert booleans(s, ["solver.ok"]) == [False]
    assert not s.log.records

    # the same failed inputs again: another Warning (the step still cannot be solved)
    assert s.step(DT) == fmi2Warning
    s.time += DT
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 3 * DT
    assert "could not be solved" in s.log.records[-1][2]

    s.set_inputs(pose(4.0))
    assert s.step(DT) == fmi2OK
    assert booleans(s, ["solver.ok"]) == [True]
    fresh = s.outputs()
    i = s.model.outputs.index("line[1].H")
    assert fresh[i] < good[i]  # 4 m surge slackens line 1 more than 2 m did


def test_read_that_makes_the_failed_solve_warns(oc3):
    """Inputs set and then read before stepping (direct feedthrough): the read that makes the
    failed solve returns fmi2Warning, logged, with the last good values and solver.ok false;
    later reads at the same inputs are fmi2OK and silent. Stepping there then fails as the
    mode says (stop: fmi2Discard), without solving again."""
    s = oc3
    s.initialize(pose(2.0))
    good = s.outputs()
    s.log.clear()
    s.set_inputs(pose(2.0, Z_BAD))
    status, values = get_real_raw(s, s.model.outputs)
    assert status == fmi2Warning
    assert np.array_equal(values, good)
    assert len(s.log.records) == 1, s.log.records
    st, category, message = s.log.records[0]
    assert (st, category) == (fmi2Warning, "logStatusWarning")
    assert message.startswith("fmi2GetReal: the mooring could not be solved")
    assert message.endswith("solver.ok is false")
    s.log.clear()
    assert booleans(s, ["solver.ok"]) == [False]  # fmpy raises for anything above Warning
    status, again = get_real_raw(s, s.model.outputs)
    assert status == fmi2OK and np.array_equal(again, good)
    assert not s.log.records

    assert s.step(DT) == fmi2Discard
    assert s.fmu.getBooleanStatus(fmi2Terminated) is True
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.0
    assert "could not be solved" in s.log.records[-1][2]


def test_read_of_the_failed_solve_warns_for_boolean_and_integer_too(models, unzipped):
    """The first read after the unsolvable inputs may be of any type: fmi2GetBoolean of
    solver.ok (or fmi2GetInteger of solver.iterations) makes the solve, warns, and gives
    false (the last good iteration count)."""
    from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2ValueReference

    for getter, name, ctype, expected in (
        ("fmi2GetBoolean", "solver.ok", fmi2Boolean, None),
        ("fmi2GetInteger", "solver.iterations", fmi2Integer, "iterations"),
    ):
        s = Slave(models[CASE], unzipped[CASE])
        try:
            s.initialize(pose(2.0))
            iterations = integers(s, ["solver.iterations"])[0]
            s.log.clear()
            s.set_inputs(pose(2.0, Z_BAD))
            vr = (fmi2ValueReference * 1)(s.model.vr[name])
            value = (ctype * 1)()
            assert call(getattr(s.fmu, getter), s.fmu.component, vr, 1, value) == fmi2Warning
            assert value[0] == (iterations if expected else 0), (name, value[0])
            assert [r[0] for r in s.log.records] == [fmi2Warning], s.log.records
            assert s.log.records[0][2].startswith(f"{getter}: the mooring could not be solved")
            assert booleans(s, ["solver.ok"]) == [False]
        finally:
            s.free()


def test_stop_refuses_steps_until_a_restore(oc3):
    """After the Discard of stop, fmi2SetFMUstate of a state saved before the failed step leaves
    StepFailed: fmi2Terminated false, the last successful time the state's, and the run goes on
    from there; fmi2Reset does too (back to instantiated)."""
    s = oc3
    s.initialize()
    s.set_inputs(pose(1.0))
    assert s.step(DT) == fmi2OK
    saved = s.fmu.getFMUstate()
    s.set_inputs(pose(2.0, Z_BAD))
    assert s.step(DT) == fmi2Discard
    assert call(s.fmu.fmi2DoStep, s.fmu.component, DT, DT, fmi2True) == fmi2Error
    s.fmu.setFMUstate(saved)
    assert s.fmu.getBooleanStatus(fmi2Terminated) is False
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == DT
    s.set_inputs(pose(2.0))
    assert s.step(DT) == fmi2OK
    assert booleans(s, ["solver.ok"]) == [True]
    s.set_inputs(pose(3.0, Z_BAD))
    assert s.step(DT) == fmi2Discard
    s.fmu.reset()
    s.time = 0.0
    s.initialize()
    assert s.step(DT) == fmi2OK
    s.fmu.freeFMUstate(saved)


def test_a_backwards_communication_point_is_an_error(oc3):
    """fmi2DoStep from a time that is not the end of the previous step (here: the previous
    step's start, and a gap) is fmi2Error, logged, and changes nothing; within a relative 1e-9
    of it is accepted."""
    s = oc3
    s.initialize()
    assert s.step(DT) == fmi2OK
    assert s.step(DT) == fmi2OK
    s.log.clear()
    for t in (DT, 3 * DT, 2 * DT - 1e-6):
        assert call(s.fmu.fmi2DoStep, s.fmu.component, t, DT, fmi2True) == fmi2Error, t
        status, _, message = s.log.records[-1]
        assert status == fmi2Error and "is not the end of the previous step, 1 s" in message
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 2 * DT
    assert call(s.fmu.fmi2DoStep, s.fmu.component, 2 * DT * (1 + 1e-12), DT, fmi2True) == fmi2OK


def test_hold_quietly_single_calls(oc3):
    """Hold quietly: a failed step and a read that makes a failed solve are fmi2OK, each logged
    once with status fmi2OK and category logStatusWarning; solver.ok false."""
    s = oc3
    s.initialize()
    s.fmu.setInteger(s.vrs(["solver.on_failure"]), [QUIET])
    s.set_inputs(pose(2.0))
    assert s.step(DT) == fmi2OK
    good = s.outputs()
    s.log.clear()
    s.set_inputs(pose(2.0, Z_BAD))
    assert s.step(DT) == fmi2OK
    assert [(r[0], r[1]) for r in s.log.records] == [(fmi2OK, "logStatusWarning")], s.log.records
    assert "solver.on_failure = 3 (hold quietly)" in s.log.records[0][2]
    assert booleans(s, ["solver.ok"]) == [False]
    assert np.array_equal(s.outputs(), good)
    s.log.clear()
    s.set_inputs(pose(2.0, Z_BAD - 50.0))
    status, values = get_real_raw(s, s.model.outputs)
    assert status == fmi2OK and np.array_equal(values, good)
    assert [(r[0], r[1]) for r in s.log.records] == [(fmi2OK, "logStatusWarning")], s.log.records
    assert s.log.records[0][2].startswith("fmi2GetReal: the mooring could not be solved")
    assert booleans(s, ["solver.ok"]) == [False]


# ---- a freed instance, in a subprocess -------------------------------------------------------

FREED = textwrap.dedent(
    """
    import sys
    from fmpy import read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, fmi2True
    md = read_model_description(sys.argv[1])
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=sys.argv[2],
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="freed")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    component = fmu.component
    fmu.doStep(0.0, 1.0)
    fmu.fmi2FreeInstance(component)
    print("freed once", flush=True)
    fmu.fmi2FreeInstance(component)
    print("freed twice", flush=True)
    vr = {vr}
    def status(f, *args):
        try:
            return f(*args)
        except FMICallException as e:
            return e.status
    from fmpy.fmi2 import fmi2Real, fmi2ValueReference
    print("doStep", status(fmu.fmi2DoStep, component, 1.0, 1.0, fmi2True), flush=True)
    print("getReal", status(fmu.fmi2GetReal, component, (fmi2ValueReference * 1)(vr),
                            1, (fmi2Real * 1)()), flush=True)
    print("terminate", status(fmu.fmi2Terminate, component), flush=True)
    fmu.fmi2FreeInstance(component)
    print("freed thrice", flush=True)
    """
)


def test_free_twice_and_calls_after_free(models, unzipped):
    """fmi2FreeInstance twice (and a third time) is ignored; fmi2DoStep, fmi2GetReal and
    fmi2Terminate on the freed instance return fmi2Error, without a crash."""
    model = models[CASE]
    script = FREED.format(vr=model.vr["line[1].T_fair"])
    done = subprocess.run(
        [sys.executable, "-c", script, str(model.path), str(unzipped[CASE])],
        capture_output=True, text=True, timeout=TIMEOUT,
    )
    assert done.returncode == 0, f"exit {done.returncode}\n{done.stdout}\n{done.stderr}"
    assert done.stdout.split("\n") == [
        "freed once", "freed twice",
        f"doStep {fmi2Error}", f"getReal {fmi2Error}", f"terminate {fmi2Error}",
        "freed thrice", "",
    ], done.stdout
