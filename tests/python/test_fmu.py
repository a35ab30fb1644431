"""The msqs FMU driven from fmpy: validation, simulation against the CLI, the FMI 2.0
lifecycle, FMU states, threads, directional derivatives and the error paths.

Tolerances (stated once, used everywhere a value is compared with `msqs solve`):
- relative 1e-9, plus an absolute floor of 1e-9 times the system's scale of that kind of
  quantity, for entries that are zero up to rounding or sums with cancellation: forces
  1e-9 F (F = the largest line tension of the CLI's solution), moments 1e-9 F D (D = the
  largest node coordinate), lengths and positions 1e-9 D, and each stiffness entry 1e-9 times
  the largest entry of its block (K_nodes whole; K_body by 3x3 block). A value passes if
  |fmu - cli| <= 1e-9 |cli| + floor. (The solves stop at a residual of 1e-10 of the force
  scale, and the FMU's are warm-started, the CLI's cold: they agree to that, not to the bit.)
- Jacobians against finite differences: 1e-5 relative, with the floor 1e-5 times the
  largest entry of the same column among the same kind of rows (forces or moments).
- Where the FMU is compared with itself (states, threads, reset) equality is exact (bits).
"""
import ctypes
import math
import subprocess
import sys
import threading
from ctypes import byref

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Discard,
    fmi2Error,
    fmi2LastSuccessfulTime,
    fmi2OK,
    fmi2Real,
    fmi2ValueReference,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from conftest import CASES

RTOL = 1e-9
POSE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw")
LOAD_NAMES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


# ---- helpers -------------------------------------------------------------------------------


class Model:
    """What the tests need from an FMU's modelDescription."""

    def __init__(self, path):
        self.path = path
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.start = {v.name: float(v.start) for v in self.md.modelVariables if v.start is not None}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.mode = "pose" if "platform.x" in self.vr else "nodes"
        loads = [n for n in self.outputs if n.startswith("vessel[")]
        self.vessel_ids = list(dict.fromkeys(int(n[7:n.index("]")]) for n in loads))
        self.loads = loads + ([f"platform.{d}" for d in LOAD_NAMES] if self.mode == "pose" else [])

    def input_values(self, pose_deg):
        """The input vector (in self.inputs order) for a rigid-body pose (angles in degrees)."""
        pose = np.asarray(pose_deg, dtype=float)
        if self.mode == "pose":
            return np.concatenate([pose[:3], np.radians(pose[3:])])
        R = rotation(np.radians(pose[3:]))
        values = []
        for k in self.vessel_ids:
            p = np.array([self.start[f"vessel[{k}].{a}"] for a in "xyz"])
            values.extend(pose[:3] + R @ p)
        return np.array(values)


def rotation(angles):
    """R = Rz(yaw) Ry(pitch) Rx(roll), as msqs's --pose."""
    r, p, y = angles
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def expected_outputs(model, cli, with_stiffness=True):
    """{FMU output name: value} from the JSON of `msqs solve --json --stiffness nodes`. The
    CLI's node F is the external force (paper sign); the FMU's vessel[k].F* is the load the
    lines put on the vessel, -F."""
    out = {}
    for e in cli["elements"]:
        i = e["id"]
        for fmu_name, key in (("T_fair", "T_fair"), ("T_anch", "T_anch"), ("H", "H"), ("V", "V"), ("L_B", "LB")):
            out[f"line[{i}].{fmu_name}"] = e[key]
        if f"line[{i}].L_solved" in model.vr:
            out[f"line[{i}].L_solved"] = e["L"]
    for n in cli["nodes"]:
        if n["kind"] == "vessel":
            for a in "xyz":
                out[f"vessel[{n['id']}].F{a}"] = -n[f"F{a}"]
        elif n["kind"] == "connect":
            for a in "xyz":
                out[f"node[{n['id']}].{a}"] = n[a]
    if model.mode == "pose":
        for d, value in zip(LOAD_NAMES, cli["body_load"]):
            out[f"platform.{d}"] = value
    if with_stiffness:
        K = np.array(stiffness_matrix(model, cli))
        for i in range(K.shape[0]):
            for j in range(K.shape[1]):
                out[f"K[{i + 1},{j + 1}]"] = K[i, j]
    assert set(out) <= set(model.outputs), set(out) - set(model.outputs)
    return out


def stiffness_matrix(model, cli):
    if model.mode == "pose":
        return cli["stiffness"]["body"]
    assert cli["stiffness"]["node_ids"] == model.vessel_ids
    return cli["stiffness"]["nodes"]


def floors(model, cli):
    """name -> the absolute floor (see the module docstring) for the outputs of `cli`."""
    F = max(max(e["T_fair"], e["T_anch"]) for e in cli["elements"])
    D = max(max(abs(n[a]) for a in "xyz") for n in cli["nodes"])
    K = np.abs(np.array(stiffness_matrix(model, cli)))
    if model.mode == "pose":
        block = lambda i, j: K[3 * (i // 3):3 * (i // 3) + 3, 3 * (j // 3):3 * (j // 3) + 3].max()
    else:
        block = lambda i, j: K.max()

    def floor(name):
        if name.startswith("K["):
            i, j = (int(x) - 1 for x in name[2:-1].split(","))
            return RTOL * block(i, j)
        if name.startswith("platform.M"):
            return RTOL * F * D
        if name.endswith((".L_B", ".L_solved")) or name.startswith("node["):
            return RTOL * D
        return RTOL * F

    return floor


def mismatches(actual, expected, floor, rtol=RTOL):
    """[(name, fmu, cli, relative difference)] of the entries outside the tolerance."""
    bad = []
    for name, b in expected.items():
        a = actual[name]
        if not abs(a - b) <= rtol * abs(b) + floor(name):
            bad.append((name, a, b, abs(a - b) / max(abs(b), 1e-300)))
    return bad


def report(bad, limit=12):
    lines = [f"  {n}: fmu {a!r} cli {b!r} (rel {r:.2e})" for n, a, b, r in bad[:limit]]
    return f"{len(bad)} mismatches:\n" + "\n".join(lines)


class Log:
    """An fmi2CallbackLogger that records (status, category, message); the messages are
    formatted by fmpy's native proxy (the FMU's logger call is variadic, printf-like)."""

    def __init__(self):
        self.records = []
        self.callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)  # keep the ctypes thunk alive
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))

    def _log(self, env, name, status, category, message):
        self.records.append((status, category.decode(), message.decode()))

    def messages(self):
        return [m for _, _, m in self.records]

    def clear(self):
        self.records.clear()


class Slave:
    """An FMU2Slave with the test's logger and helpers by variable name."""

    def __init__(self, model, unzipdir, name="msqs", log=None, logging_on=False):
        self.model = model
        self.log = log or Log()
        self.fmu = FMU2Slave(
            guid=model.md.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=model.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=logging_on)
        self.time = 0.0

    def initialize(self, inputs=None):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if inputs is not None:
            self.set_inputs(inputs)
        self.fmu.exitInitializationMode()

    def vrs(self, names):
        return [self.model.vr[n] for n in names]

    def set_inputs(self, values):
        self.fmu.setReal(self.vrs(self.model.inputs), [float(v) for v in values])

    def get(self, names):
        return np.array(self.fmu.getReal(self.vrs(names)))

    def outputs(self):
        return self.get(self.model.outputs)

    def step(self, h=1.0):
        status = call(self.fmu.fmi2DoStep, self.fmu.component, self.time, h, 1)
        if status == fmi2OK:
            self.time += h
        return status

    def free(self):
        self.fmu.freeInstance()


def call(function, *args):
    """Calls an fmi2 function and returns its status (fmpy raises for Discard and Error)."""
    try:
        return function(*args)
    except FMICallException as e:
        return e.status


def get_real_raw(slave, names):
    """fmi2GetReal's status and values, whatever the status."""
    vrs = slave.vrs(names)
    vr = (fmi2ValueReference * len(vrs))(*vrs)
    value = (fmi2Real * len(vrs))()
    status = call(slave.fmu.fmi2GetReal, slave.fmu.component, vr, len(vrs), value)
    return status, np.array(list(value))


@pytest.fixture(scope="session")
def models(fmus):
    return {case: Model(path) for case, path in fmus.items()}


@pytest.fixture(scope="session")
def unzipped(fmus, tmp_path_factory):
    """{case: extracted directory}, shared by the tests that open FMU2Slave directly."""
    root = tmp_path_factory.mktemp("unzipped")
    return {case: extract(str(path), unzipdir=str(root / f"{case[0]}_{case[1]}")) for case, path in fmus.items()}


def motion(k, mode):
    """The k-th pose of the test motion (angles in degrees): a surge/sway/heave/yaw ramp for
    pose inputs; for node inputs a rigid motion with roll and pitch as well."""
    if mode == "pose":
        return (4.0 * k, 1.0 * k, -0.5 * k, 0.0, 0.0, 1.5 * k)
    return (4.0 * k, 1.0 * k, -0.5 * k, 0.5 * k, -0.3 * k, 1.5 * k)


# ---- validation ----------------------------------------------------------------------------


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_validate(fmus, case):
    assert validate_fmu(str(fmus[case])) == []


def test_validate_cli(fmus):
    result = subprocess.run(
        [sys.executable, "-m", "fmpy", "validate", str(fmus[("oc3", "pose")])],
        capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "No problems found." in result.stdout


# ---- simulate_fmu against msqs solve -------------------------------------------------------

STEPS = 5


def simulate(model, poses):
    """simulate_fmu with one table row per pose at t = 0, 1, 2, ... and output_interval 1.
    fmpy applies the inputs at the start of each communication step, at the table's own
    times (so exactly the table's values: the interpolation weight is 0 and 1), and samples
    after the step: result row j >= 1 holds the outputs for table row j - 1."""
    dtype = [("time", np.float64)] + [(n, np.float64) for n in model.inputs]
    rows = [(float(k), *model.input_values(p)) for k, p in enumerate(poses)]
    signals = np.array(rows, dtype=dtype)
    result = simulate_fmu(
        str(model.path),
        start_time=0.0,
        stop_time=float(len(poses)),
        output_interval=1.0,
        input=signals,
        output=model.inputs + model.outputs,
    )
    assert list(result["time"]) == [float(t) for t in range(len(poses) + 1)]
    return signals, result


@pytest.fixture(scope="session")
def simulations(models):
    cache = {}

    def run(case):
        if case not in cache:
            poses = [motion(k, case[1]) for k in range(STEPS)]
            cache[case] = (poses, *simulate(models[case], poses))
        return cache[case]

    return run


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_simulation_matches_cli(models, simulations, solve, case):
    """Vessel loads, line tensions, H, V, L_B, connect node positions, solved lengths and
    (pose inputs) the platform load equal `msqs solve --pose` at every pose."""
    model = models[case]
    poses, signals, result = simulations(case)
    for j in range(1, len(result)):
        for name in model.inputs:  # the FMU had exactly the table's inputs
            assert result[name][j] == signals[name][j - 1], (name, j)
        actual = {n: float(result[n][j]) for n in model.outputs}
        cli = solve(case[0], poses[j - 1])
        expected = expected_outputs(model, cli, with_stiffness=False)
        bad = mismatches(actual, expected, floors(model, cli))
        assert not bad, f"pose {poses[j - 1]}: " + report(bad)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_simulated_stiffness_matches_cli(models, simulations, solve, case):
    """The K outputs (K_nodes, or K_body with pose inputs) equal `msqs solve --stiffness` at
    every pose of the simulation (the FMU's solves are warm-started from the previous step,
    the CLI's are cold)."""
    model = models[case]
    poses, signals, result = simulations(case)
    for j in range(1, len(result)):
        actual = {n: float(result[n][j]) for n in model.outputs}
        cli = solve(case[0], poses[j - 1])
        expected = {n: v for n, v in expected_outputs(model, cli).items() if n.startswith("K[")}
        bad = mismatches(actual, expected, floors(model, cli))
        assert not bad, f"pose {poses[j - 1]}: " + report(bad)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_cold_stiffness_matches_cli(models, unzipped, solve, case):
    """A fresh instance initialised at a pose (a cold solve, like the CLI's): every output,
    K included, equals `msqs solve --stiffness` at that pose."""
    model = models[case]
    pose = motion(3, case[1])
    s = Slave(model, unzipped[case])
    try:
        s.initialize(model.input_values(pose))
        actual = dict(zip(model.outputs, s.outputs()))
    finally:
        s.free()
    cli = solve(case[0], pose)
    bad = mismatches(actual, expected_outputs(model, cli), floors(model, cli))
    assert not bad, f"pose {pose}: " + report(bad)


# ---- the FMI 2.0 lifecycle -----------------------------------------------------------------


@pytest.mark.parametrize("case", [("oc3", "pose"), ("fig8", "nodes")], ids=lambda c: f"{c[0]}-{c[1]}")
def test_lifecycle_and_reset(models, unzipped, case):
    model = models[case]
    s = Slave(model, unzipped[case])

    def run():
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        # the start values (again after fmi2Reset)
        assert list(s.get(model.inputs)) == [model.start[n] for n in model.inputs]
        s.fmu.exitInitializationMode()
        s.time = 0.0
        values = [s.outputs()]
        for k in range(1, 4):
            s.set_inputs(model.input_values(motion(k, case[1])))
            assert s.step(0.5) == fmi2OK
            values.append(s.outputs())
        assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 1.5
        return np.array(values)

    try:
        first = run()
        s.fmu.terminate()
        s.get(model.outputs)  # readable after terminate
        s.fmu.reset()
        second = run()
        s.fmu.terminate()
    finally:
        s.free()
    assert np.array_equal(first, second)
    assert not np.array_equal(first[0], first[-1])  # the motion changed the outputs


# ---- FMU states ----------------------------------------------------------------------------


@pytest.mark.parametrize("case", [("fig8", "pose"), ("oc4", "nodes")], ids=lambda c: f"{c[0]}-{c[1]}")
def test_fmu_state_get_set_serialize(models, unzipped, case, tmp_path):
    model = models[case]
    mode = case[1]
    A = [model.input_values(motion(k, mode)) for k in (1, 2, 3)]
    B = [model.input_values(motion(k, mode)) for k in (4, 5, 6)]
    D = model.input_values((-7.0, 3.0, 1.0, 0.0, 0.0, -4.0))

    def continuation(s):
        out = []
        for x in B:
            s.set_inputs(x)
            assert s.step() == fmi2OK
            out.append(s.outputs())
        return np.array(out)

    s = Slave(model, unzipped[case], name="original")
    states = []
    try:
        s.initialize()
        for x in A:
            s.set_inputs(x)
            assert s.step() == fmi2OK
        state = s.fmu.getFMUstate()
        states.append((s, state))
        saved = s.outputs()
        saved_inputs = s.get(model.inputs)
        saved_time = s.fmu.getRealStatus(fmi2LastSuccessfulTime)
        blob = s.fmu.serializeFMUstate(state)
        original = continuation(s)

        s.set_inputs(D)
        assert s.step() == fmi2OK
        assert not np.array_equal(s.outputs(), saved)

        # restore into the same instance: bit-identical outputs, inputs and continuation
        s.fmu.setFMUstate(state)
        assert np.array_equal(s.outputs(), saved)
        assert np.array_equal(s.get(model.inputs), saved_inputs)
        assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == saved_time
        s.time = saved_time
        assert np.array_equal(continuation(s), original)

        # the serialized state, deserialized into the same instance
        copy = s.fmu.deSerializeFMUstate(blob)
        states.append((s, copy))
        s.fmu.setFMUstate(copy)
        assert np.array_equal(s.outputs(), saved)
        s.time = saved_time
        assert np.array_equal(continuation(s), original)

        # into a fresh instance, instantiated and initialized (at other inputs)
        f = Slave(model, unzipped[case], name="fresh")
        try:
            f.initialize(D)
            f.step()
            restored = f.fmu.deSerializeFMUstate(blob)
            f.fmu.setFMUstate(restored)
            assert np.array_equal(f.outputs(), saved)
            assert f.fmu.getRealStatus(fmi2LastSuccessfulTime) == saved_time
            f.time = saved_time
            assert np.array_equal(continuation(f), original)
            f.fmu.freeFMUstate(restored)
        finally:
            f.free()

        # into a fresh instance that was only instantiated: the phase comes back too
        g = Slave(model, unzipped[case], name="instantiated only")
        try:
            restored = g.fmu.deSerializeFMUstate(blob)
            g.fmu.setFMUstate(restored)
            assert np.array_equal(g.outputs(), saved)  # getReal is not allowed before init
            g.time = saved_time
            assert np.array_equal(continuation(g), original)  # doStep: step complete again
            g.fmu.freeFMUstate(restored)
            assert not [m for m in g.log.messages()], g.log.messages()
        finally:
            g.free()
        assert not s.log.messages(), s.log.messages()
    finally:
        for owner, st in states:
            owner.fmu.freeFMUstate(st)
        s.free()


# ---- threads -------------------------------------------------------------------------------


def test_four_instances_in_four_threads(models, fmus, unzipped, tmp_path):
    """Four instances stepped at once in four Python threads (ctypes releases the GIL in
    each FMI call) give exactly the results of each one stepped alone. Two share an
    unzip directory (one loaded library), two have their own copies."""
    case = ("fig8", "pose")
    model = models[case]
    dirs = [unzipped[case], unzipped[case],
            extract(str(fmus[case]), unzipdir=str(tmp_path / "a")),
            extract(str(fmus[case]), unzipdir=str(tmp_path / "b"))]

    def sequence(i):
        return [model.input_values((0.4 * k * (i + 1), -0.2 * k, 0.05 * k, 0.0, 0.0, 0.1 * k * (i - 1.5)))
                for k in range(40)]

    def run(i, results, barrier=None):
        s = Slave(model, dirs[i], name=f"thread {i}")
        try:
            s.initialize()
            if barrier is not None:
                barrier.wait()
            out = []
            for x in sequence(i):
                s.set_inputs(x)
                assert s.step(0.1) == fmi2OK
                out.append(s.outputs())
            results[i] = np.array(out)
        finally:
            s.free()

    alone = {}
    for i in range(4):
        run(i, alone)
    together = {}
    errors = []
    barrier = threading.Barrier(4)

    def target(i):
        try:
            run(i, together, barrier)
        except BaseException as e:  # reported below
            errors.append(e)

    threads = [threading.Thread(target=target, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for i in range(4):
        assert np.array_equal(together[i], alone[i]), f"thread {i}"


# ---- directional derivatives ---------------------------------------------------------------


def jacobian(s, unknowns, knowns):
    """[d unknown / d known] by fmi2GetDirectionalDerivative with unit seeds."""
    columns = []
    for k in knowns:
        columns.append(s.fmu.getDirectionalDerivative(s.vrs(unknowns), s.vrs([k]), [1.0]))
    return np.array(columns).T


def expected_load_jacobian(model, cli, pose_deg):
    """d(load)/d(input) = -K at zero rotation, from the CLI's K_nodes and K_body."""
    Kn = np.array(cli["stiffness"]["nodes"])
    assert cli["stiffness"]["node_ids"] == model.vessel_ids
    if model.mode == "nodes":
        return -Kn
    # vessel loads w.r.t. the pose: node k moves by e_i (translation) or omega x r_k
    # (rotation about the global axes: at zero rotation the Euler rates are the axes).
    positions = {n["id"]: np.array([n["x"], n["y"], n["z"]]) for n in cli["nodes"]}
    ref = np.array(pose_deg[:3], dtype=float)
    n = len(model.vessel_ids)
    dx = np.zeros((3 * n, 6))
    for j, k in enumerate(model.vessel_ids):
        r = positions[k] - ref
        for i in range(3):
            dx[3 * j + i, i] = 1.0
            e = np.zeros(3)
            e[i] = 1.0
            dx[3 * j:3 * j + 3, 3 + i] = np.cross(e, r)
    nodes_part = -Kn @ dx
    body_part = -np.array(cli["stiffness"]["body"])
    return np.vstack([nodes_part, body_part])


def close(actual, expected, rtol, what, floor_rtol):
    """Entry-wise |a - b| <= rtol |b| + floor_rtol * (largest |b| of the same column among the
    same kind of rows: forces, or platform moments)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    moments = np.array([n.startswith("platform.M") for n in what[0]])
    bad = []
    for j in range(expected.shape[1]):
        for i in range(expected.shape[0]):
            a, b = actual[i, j], expected[i, j]
            scale = np.max(np.abs(expected[moments == moments[i], j]))
            if not abs(a - b) <= rtol * abs(b) + floor_rtol * scale:
                bad.append(f"  [{i},{j}] {what[0][i]} / {what[1][j]}: {a!r} vs {b!r}")
    assert not bad, f"{len(bad)} entries differ:\n" + "\n".join(bad[:12])


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_directional_derivative_is_minus_stiffness(models, unzipped, solve, case):
    model = models[case]
    pose = (6.0, -2.0, 1.0, 0.0, 0.0, 0.0)
    s = Slave(model, unzipped[case])
    try:
        s.initialize(model.input_values(pose))
        J = jacobian(s, model.loads, model.inputs)
    finally:
        s.free()
    expected = expected_load_jacobian(model, solve(case[0], pose), pose)
    close(J, expected, RTOL, (model.loads, model.inputs), RTOL)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_directional_derivative_matches_finite_differences(models, unzipped, case):
    """At a rotated pose: fourth-order central differences of the FMU's own outputs,
    (8 (f(h) - f(-h)) - (f(2h) - f(-2h))) / 12h, with h = 1e-2 m and 1e-4 rad. (The brief's
    1e-4 m and 1e-6 rad second-order steps are noise-dominated here: each warm-started solve
    stops once its residual is below 1e-10 of the force scale, which on Figs. 4 and 8 put
    1e-5 .. 5e-3 relative noise into differences that small, varying with the step; the
    truncation error of the fourth-order formula at these steps is below 1e-7.)"""
    model = models[case]
    pose = (5.0, 2.0, -1.0, 2.0, -3.0, 10.0)
    x0 = model.input_values(pose)
    s = Slave(model, unzipped[case])
    try:
        s.initialize(x0)
        J = jacobian(s, model.loads, model.inputs)
        fd = np.zeros_like(J)

        def f(j, d):
            x = x0.copy()
            x[j] = x0[j] + d
            s.set_inputs(x)
            return s.get(model.loads)

        for j, name in enumerate(model.inputs):
            h = 1e-4 if name.split(".")[-1] in ("roll", "pitch", "yaw") else 1e-2
            fd[:, j] = (8 * (f(j, h) - f(j, -h)) - (f(j, 2 * h) - f(j, -2 * h))) / (12 * h)
        s.set_inputs(x0)
    finally:
        s.free()
    close(J, fd, 1e-5, (model.loads, model.inputs), 1e-5)


# ---- error paths ---------------------------------------------------------------------------


@pytest.fixture
def oc3(models, unzipped):
    model = models[("oc3", "pose")]
    s = Slave(model, unzipped[("oc3", "pose")])
    yield s
    s.free()


def last_error(s):
    assert s.log.records, "nothing was logged"
    return s.log.records[-1]


def test_wrong_state_calls(oc3):
    s = oc3
    assert s.step() == fmi2Error
    status, category, message = last_error(s)
    assert status == fmi2Error and category == "logStatusError"
    assert "fmi2DoStep is not allowed in the instantiated state" in message
    status, _ = get_real_raw(s, ["line[1].T_fair"])
    assert status == fmi2Error
    assert "fmi2GetReal is not allowed in the instantiated state" in last_error(s)[2]
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    assert s.step() == fmi2Error
    assert "fmi2DoStep is not allowed in the initialization mode state" in last_error(s)[2]
    assert call(s.fmu.fmi2EnterInitializationMode, s.fmu.component) == fmi2Error
    assert "fmi2EnterInitializationMode is not allowed in the initialization mode state" in last_error(s)[2]
    # the instance is unharmed
    s.fmu.exitInitializationMode()
    assert s.step() == fmi2OK
    assert call(s.fmu.fmi2Terminate, s.fmu.component) == fmi2OK
    assert s.step() == fmi2Error
    assert "fmi2DoStep is not allowed in the terminated state" in last_error(s)[2]


def test_set_real_nan_is_refused(oc3):
    s = oc3
    s.initialize()
    s.fmu.setReal(s.vrs(["platform.x"]), [3.0])
    assert s.step() == fmi2OK
    before = s.outputs()
    s.log.clear()
    vr = (fmi2ValueReference * 2)(*s.vrs(["platform.y", "platform.x"]))
    value = (fmi2Real * 2)(1.0, float("nan"))
    assert call(s.fmu.fmi2SetReal, s.fmu.component, vr, 2, value) == fmi2Error
    status, category, message = last_error(s)
    assert status == fmi2Error and category == "logStatusError"
    assert "fmi2SetReal" in message and "platform.x" in message and "not finite" in message
    # nothing changed: neither the NaN nor the good value set with it
    assert list(s.get(["platform.x", "platform.y"])) == [3.0, 0.0]
    assert np.array_equal(s.outputs(), before)
    assert s.step() == fmi2OK


def test_unsolvable_pose_is_discarded(oc3, models, solve):
    """OC3 cannot be solved with the fairleads below the anchors' seabed level (heave -300 m
    in 320 m of water: the anchors lie on the seabed). A surge of 2000 m, by contrast, solves
    (the lines hang taut, stretched): msqs has no breaking limit."""
    s = oc3
    model = s.model
    good = (8.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    s.initialize()
    s.set_inputs(model.input_values(good))
    assert s.step() == fmi2OK
    last_good = s.outputs()
    s.log.clear()

    s.set_inputs(model.input_values((0.0, 0.0, -300.0, 0.0, 0.0, 0.0)))
    assert s.step() == fmi2Discard
    status, category, message = last_error(s)
    assert status == fmi2Discard and category == "logStatusDiscard"
    assert message.startswith("fmi2DoStep: ")
    assert "could not be solved" in message and "last good solution is kept" in message
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 1.0

    # getReal still gives the last good values (its status repeats the Discard: the outputs
    # follow the inputs, which still cannot be solved)
    status, values = get_real_raw(s, model.outputs)
    assert status in (fmi2OK, fmi2Discard)
    kept = [i for i, n in enumerate(model.outputs) if not n.startswith(("platform.M", "K["))]
    assert np.array_equal(values[kept], last_good[kept])  # (the rest: the next test)
    assert list(s.get(["platform.z"])) == [-300.0]  # the input itself was taken

    # a good pose again: OK, and the outputs of a solve there
    back = (12.0, -3.0, 0.5, 0.0, 0.0, 5.0)
    s.set_inputs(model.input_values(back))
    assert s.step() == fmi2OK
    actual = dict(zip(model.outputs, s.outputs()))
    cli = solve("oc3", back)
    expected = expected_outputs(model, cli, with_stiffness=False)
    bad = mismatches(actual, expected, floors(model, cli))
    assert not bad, report(bad)


def test_parameter_after_initialization_is_refused(oc3):
    s = oc3
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.fmu.setReal(s.vrs(["line[1].L"]), [905.0])  # allowed before exitInitializationMode
    s.fmu.exitInitializationMode()
    assert list(s.get(["line[1].L"])) == [905.0]
    before = s.outputs()
    for name, value in (("line[1].L", 910.0), ("env.depth", 300.0)):
        vr = (fmi2ValueReference * 1)(s.model.vr[name])
        assert call(s.fmu.fmi2SetReal, s.fmu.component, vr, 1, (fmi2Real * 1)(value)) == fmi2Error
        status, _, message = last_error(s)
        assert status == fmi2Error
        assert f"{name} is a fixed parameter" in message and "fmi2ExitInitializationMode" in message
    assert list(s.get(["line[1].L", "env.depth"])) == [905.0, 320.0]
    assert np.array_equal(s.outputs(), before)
    assert s.step() == fmi2OK


def test_unknown_value_reference(oc3):
    s = oc3
    s.initialize()
    n = len(s.model.md.modelVariables)
    for bad in (0, n + 1, 99999):
        vr = (fmi2ValueReference * 1)(bad)
        value = (fmi2Real * 1)()
        assert call(s.fmu.fmi2GetReal, s.fmu.component, vr, 1, value) == fmi2Error
        message = last_error(s)[2]
        assert f"fmi2GetReal: value reference {bad} is not a Real variable" in message, message
        assert call(s.fmu.fmi2SetReal, s.fmu.component, vr, 1, (fmi2Real * 1)(1.0)) == fmi2Error
        assert f"fmi2SetReal: value reference {bad} is not a Real variable" in last_error(s)[2]
    # an output cannot be set
    vr = (fmi2ValueReference * 1)(s.model.vr["line[1].T_fair"])
    assert call(s.fmu.fmi2SetReal, s.fmu.component, vr, 1, (fmi2Real * 1)(1.0)) == fmi2Error
    assert "line[1].T_fair is an output and cannot be set" in last_error(s)[2]
    assert s.step() == fmi2OK


def test_discard_keeps_platform_moments_and_body_stiffness(oc3):
    """After a discarded step every output is the last good one, platform.Mx/My/Mz and
    K_body included (they are about the reference point of the pose that was solved)."""
    s = oc3
    model = s.model
    s.initialize()
    s.set_inputs(model.input_values((8.0, 0.0, 0.0, 0.0, 0.0, 0.0)))
    assert s.step() == fmi2OK
    names = [n for n in model.outputs if not n.startswith("K[")]
    stiffness = [n for n in model.outputs if n.startswith("K[")]
    last_good = s.get(names)
    s.set_inputs(model.input_values((0.0, 0.0, -300.0, 0.0, 0.0, 0.0)))
    assert s.step() == fmi2Discard
    _, values = get_real_raw(s, names)
    _, K = get_real_raw(s, stiffness)  # first read of K: linearised after the discard
    differ = {n: (a, b) for n, a, b in zip(names, values, last_good) if a != b}
    assert not differ, differ
    # K_body of the kept solution, from a fresh instance solved at the good pose
    f = Slave(model, s.fmu.unzipDirectory, name="reference")
    try:
        f.initialize(model.input_values((8.0, 0.0, 0.0, 0.0, 0.0, 0.0)))
        # Not bit-equal: the warm-started solve's K comes from its last Newton iterate (see
        # the module docstring), ~1e-9 of the block from a cold solve's.
        fresh = np.array(f.get(stiffness))
        assert np.allclose(K, fresh, rtol=RTOL, atol=RTOL * np.abs(fresh).max())
    finally:
        f.free()
