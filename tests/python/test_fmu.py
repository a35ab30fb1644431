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
    fmi2Boolean,
    fmi2Discard,
    fmi2Error,
    fmi2Integer,
    fmi2LastSuccessfulTime,
    fmi2OK,
    fmi2Real,
    fmi2Terminated,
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
        # fmi2GetReal reads Real variables only: the Real outputs here, the discrete solver.ok
        # (Boolean) and solver.iterations (Integer) apart
        self.outputs = [v.name for v in self.md.modelVariables
                        if v.causality == "output" and v.type == "Real"]
        self.other_outputs = {v.name: v.type for v in self.md.modelVariables
                              if v.causality == "output" and v.type != "Real"}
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
        """Every message but the deck's own warnings (logWarning, logged at fmi2Instantiate)."""
        return [m for _, c, m in self.records if c != "logWarning"]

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
    (the lines hang taut, stretched): msqs has no breaking limit. With solver.on_failure at
    its start value, 1 (stop): fmi2Discard, fmi2Terminated, and the last good solution read
    with fmi2OK (tests/python/test_failure.py has the rest of the failure behaviour)."""
    s = oc3
    model = s.model
    good = (8.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    s.initialize()
    assert s.fmu.getInteger(s.vrs(["solver.on_failure"])) == [1]
    s.set_inputs(model.input_values(good))
    assert s.step() == fmi2OK
    last_good = s.outputs()
    before_failure = s.fmu.getFMUstate()
    s.log.clear()

    s.set_inputs(model.input_values((0.0, 0.0, -300.0, 0.0, 0.0, 0.0)))
    assert s.step() == fmi2Discard
    assert len(s.log.records) == 1, s.log.records
    status, category, message = last_error(s)
    assert status == fmi2Discard and category == "logStatusDiscard"
    assert message.startswith("fmi2DoStep: the mooring could not be solved: ")
    assert "last good solution is kept" in message
    assert "solver.on_failure = 1 (stop): fmi2Terminated is set, the last successful time is 1 s" in message
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 1.0
    assert s.fmu.getBooleanStatus(fmi2Terminated) is True

    # getReal gives the last good values, fmi2OK (the failure was reported by the step)
    status, values = get_real_raw(s, model.outputs)
    assert status == fmi2OK
    kept = [i for i, n in enumerate(model.outputs) if not n.startswith(("platform.M", "K["))]
    assert np.array_equal(values[kept], last_good[kept])  # (the rest: the next test)
    assert s.fmu.getBoolean(s.vrs(["solver.ok"])) == [0]
    assert list(s.get(["platform.z"])) == [-300.0]  # the input itself was taken
    assert len(s.log.records) == 1, s.log.records  # the reads logged nothing

    # the step failed: fmi2DoStep is refused until a restore; then a good pose again: OK,
    # fmi2Terminated cleared, and the outputs of a solve there
    assert s.step() == fmi2Error
    s.fmu.setFMUstate(before_failure)
    s.fmu.freeFMUstate(before_failure)
    back = (12.0, -3.0, 0.5, 0.0, 0.0, 5.0)
    s.set_inputs(model.input_values(back))
    assert s.step() == fmi2OK
    assert s.fmu.getBooleanStatus(fmi2Terminated) is False
    assert s.fmu.getBoolean(s.vrs(["solver.ok"])) == [1]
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
        assert message == f"fmi2GetReal: value reference {bad} is not a variable of this FMU (1..={n})"
        assert call(s.fmu.fmi2SetReal, s.fmu.component, vr, 1, (fmi2Real * 1)(1.0)) == fmi2Error
        assert last_error(s)[2] == f"fmi2SetReal: value reference {bad} is not a variable of this FMU (1..={n})"
    # value references are unique across types: a Boolean or Integer one is not a Real
    # variable (and the other way round), whatever reads all outputs must read by type
    for name, kind in (("solver.ok", "Boolean"), ("solver.iterations", "Integer"),
                       ("solver.on_failure", "Integer")):
        vr = s.model.vr[name]
        assert call(s.fmu.fmi2GetReal, s.fmu.component, (fmi2ValueReference * 1)(vr), 1,
                    (fmi2Real * 1)()) == fmi2Error
        assert last_error(s)[2] == f"fmi2GetReal: value reference {vr} is {name} ({kind}), not a Real variable"
    vr = s.model.vr["solver.residual"]  # Real, discrete
    assert call(s.fmu.fmi2GetInteger, s.fmu.component, (fmi2ValueReference * 1)(vr), 1,
                (fmi2Integer * 1)()) == fmi2Error
    assert last_error(s)[2] == f"fmi2GetInteger: value reference {vr} is solver.residual (Real), not a Integer variable"
    assert call(s.fmu.fmi2GetBoolean, s.fmu.component, (fmi2ValueReference * 1)(vr), 1,
                (fmi2Boolean * 1)()) == fmi2Error
    assert last_error(s)[2] == f"fmi2GetBoolean: value reference {vr} is solver.residual (Real), not a Boolean variable"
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
    status, values = get_real_raw(s, names)
    assert status == fmi2OK
    status, K = get_real_raw(s, stiffness)  # first read of K: linearised after the discard
    assert status == fmi2OK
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


# ---- status kinds, directional derivatives of every output, refused FMU states ---------------


def test_status_kinds(oc3):
    """fmi2LastSuccessfulTime and fmi2Terminated are provided (fmi2OK); every other status
    kind, and fmi2GetStatus / fmi2GetIntegerStatus / fmi2GetStringStatus altogether, is
    fmi2Discard (FMI 2.0 section 4.2.3: the status is not available), logged."""
    from fmpy.fmi2 import fmi2DoStepStatus, fmi2PendingStatus, fmi2Status, fmi2String

    s = oc3
    s.initialize()
    assert s.step(0.25) == fmi2OK
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.25
    assert s.fmu.getBooleanStatus(fmi2Terminated) is False
    s.log.clear()
    kinds = (fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated)
    calls = [("fmi2GetStatus", fmi2Status, k) for k in kinds]
    calls += [("fmi2GetRealStatus", fmi2Real, k) for k in kinds if k != fmi2LastSuccessfulTime]
    calls += [("fmi2GetIntegerStatus", fmi2Integer, k) for k in kinds]
    calls += [("fmi2GetBooleanStatus", fmi2Boolean, k) for k in kinds if k != fmi2Terminated]
    calls += [("fmi2GetStringStatus", fmi2String, k) for k in kinds]
    for function, ctype, kind in calls:
        value = ctype()
        assert call(getattr(s.fmu, function), s.fmu.component, kind, byref(value)) == fmi2Discard, (function, kind)
        status, category, message = last_error(s)
        assert (status, category) == (fmi2Discard, "logStatusDiscard"), (function, kind)
        assert message.startswith(f"{function}: ") and message.endswith("is not available"), message
    assert len(s.log.records) == len(calls)
    assert s.step(0.25) == fmi2OK  # the instance is unharmed


def kind_of(name):
    """The kind of quantity of an output, for the floors of the comparisons below."""
    if name.startswith("platform.M"):
        return "moment"
    if name.endswith((".L_B", ".L_solved")) or name.startswith("node["):
        return "length"
    if name.startswith("K["):
        return "stiffness"
    return "force"


def close_by_kind(actual, expected, rtol, what, floor_rtol, kind=kind_of):
    """Entry-wise |a - b| <= rtol |b| + floor_rtol * (largest |b| of the same column among the
    rows of the same kind(name)): `close` with every kind of output."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    kinds = np.array([kind(n) for n in what[0]])
    bad = []
    for j in range(expected.shape[1]):
        for i in range(expected.shape[0]):
            a, b = actual[i, j], expected[i, j]
            scale = np.max(np.abs(expected[kinds == kinds[i], j]))
            if not abs(a - b) <= rtol * abs(b) + floor_rtol * scale:
                bad.append(f"  [{i},{j}] {what[0][i]} / {what[1][j]}: {a!r} vs {b!r}")
    assert not bad, f"{len(bad)} entries differ:\n" + "\n".join(bad[:12])


def continuous_outputs(model):
    """The outputs fmi2GetDirectionalDerivative takes as unknowns (solver.residual is discrete)."""
    return [n for n in model.outputs if n != "solver.residual"]


def finite_differences(s, names, x0, h_m, h_rad):
    """d(names)/d(inputs) at the inputs x0 by the fourth-order central differences of
    test_directional_derivative_matches_finite_differences, with steps h_m and h_rad."""
    model = s.model
    fd = np.zeros((len(names), len(model.inputs)))

    def f(j, d):
        x = x0.copy()
        x[j] = x0[j] + d
        s.set_inputs(x)
        return s.get(names)

    for j, name in enumerate(model.inputs):
        h = h_rad if name.split(".")[-1] in ("roll", "pitch", "yaw") else h_m
        fd[:, j] = (8 * (f(j, h) - f(j, -h)) - (f(j, 2 * h) - f(j, -2 * h))) / (12 * h)
    s.set_inputs(x0)
    return fd


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_directional_derivative_of_every_output(models, unzipped, case):
    """Every continuous output but K (line[k].*, node[k].*, lengths, vessel and platform
    loads) w.r.t. every input, against the FMU's own outputs' fourth-order central differences
    at the rotated pose of test_directional_derivative_matches_finite_differences, with its
    steps and its tolerance (1e-5, the floor by column among the outputs of the same kind)."""
    model = models[case]
    x0 = model.input_values((5.0, 2.0, -1.0, 2.0, -3.0, 10.0))
    names = [n for n in continuous_outputs(model) if not n.startswith("K[")]
    s = Slave(model, unzipped[case])
    try:
        s.initialize(x0)
        J = jacobian(s, names, model.inputs)
        fd = finite_differences(s, names, x0, 1e-2, 1e-4)
        assert not s.log.messages(), s.log.messages()
    finally:
        s.free()
    close_by_kind(J, fd, 1e-5, (names, model.inputs), 1e-5)


def length_scale(model):
    """The larger of the depth and the longest line [m], from the parameters' start values."""
    return max(v for n, v in model.start.items()
               if n == "env.depth" or (n.startswith("line[") and n.endswith("].L")))


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_directional_derivative_of_stiffness(models, unzipped, case):
    """dK/d(inputs) (the FMU's internal central differences: steps 1e-4 of the length scale,
    the larger of the depth and the longest line, and 1e-4 rad) against the master's, at the
    same pose and tolerance (1e-5; floor: the largest entry of the column among the K rows),
    with other steps: 3e-5 of the length scale (0.014 m for Fig. 4, 0.027 m for OC3) and
    3e-4 rad. K is a derivative already: at the 1e-2 m and 1e-4 rad steps of the loads the
    solves' convergence noise reaches 3e-5 of the differences of K (OC3 pose, yaw), at 3e-4
    of the length scale the truncation error 6e-3 (Fig. 8); at these steps both stay below
    4e-6 on all eight FMUs."""
    model = models[case]
    x0 = model.input_values((5.0, 2.0, -1.0, 2.0, -3.0, 10.0))
    names = [n for n in model.outputs if n.startswith("K[")]
    s = Slave(model, unzipped[case])
    try:
        s.initialize(x0)
        J = jacobian(s, names, model.inputs)
        fd = finite_differences(s, names, x0, 3e-5 * length_scale(model), 3e-4)
        assert not s.log.messages(), s.log.messages()
    finally:
        s.free()
    close_by_kind(J, fd, 1e-5, (names, model.inputs), 1e-5)


def dd_status(s, unknowns, knowns, seeds=None):
    """fmi2GetDirectionalDerivative's status (and nothing else) for unknowns / knowns by name."""
    nu, nk = len(unknowns), len(knowns)
    seeds = [1.0] * nk if seeds is None else seeds
    return call(s.fmu.fmi2GetDirectionalDerivative, s.fmu.component,
                (fmi2ValueReference * nu)(*s.vrs(unknowns)), nu,
                (fmi2ValueReference * nk)(*s.vrs(knowns)), nk,
                (fmi2Real * nk)(*seeds), (fmi2Real * nu)())


# fig8's anchors are at z = -350 m given explicitly (the paper's format) and the depth is that
# of the deepest one: a shallower seabed is no valid system, so there is no derivative with
# respect to env.depth (OC3's MAP++ deck puts its anchors at `depth`: they move with it).
NO_DEPTH_DERIVATIVE = {"fig8"}


@pytest.mark.parametrize("case", [("oc3", "pose"), ("fig8", "nodes")], ids=lambda c: f"{c[0]}-{c[1]}")
def test_directional_derivative_with_respect_to_parameters(models, unzipped, case):
    """In initialization mode the Real parameters are knowns too: every continuous output
    w.r.t. each parameter, against the master's fourth-order central differences of the
    outputs with the parameter set in initialization mode (each a new system, solved cold),
    step 1e-5 of the parameter's value (of the length scale, the larger of the depth and the
    longest line, for the reference point, which starts at 0), tolerance 1e-5 (floor by
    column and kind). (The FMU's own differences step 1e-4; at steps of 1e-3 line 3 of OC3
    at this pose changes its seabed contact within the stencil.) A combined seed (two knowns
    at once) is the sum of the columns, to the same tolerance (it is a difference of its own).
    After initialization a parameter is refused as a known."""
    model = models[case]
    parameters = [v.name for v in model.md.modelVariables
                  if v.causality == "parameter" and v.type == "Real"]
    scale = length_scale(model)
    if case[0] in NO_DEPTH_DERIVATIVE:
        parameters.remove("env.depth")
    names = continuous_outputs(model)
    x0 = model.input_values((5.0, 2.0, -1.0, 2.0, -3.0, 10.0))
    s = Slave(model, unzipped[case])
    try:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.set_inputs(x0)
        J = jacobian(s, names, parameters)
        both = s.fmu.getDirectionalDerivative(s.vrs(names), s.vrs(parameters[:2]), [1.0, 1.0])
        fd = np.zeros_like(J)
        for j, p in enumerate(parameters):
            p0 = model.start[p]
            h = 1e-5 * (abs(p0) if p0 != 0.0 else scale)
            values = {}
            for k in (-2, -1, 1, 2):
                s.fmu.setReal(s.vrs([p]), [p0 + k * h])
                values[k] = s.get(names)
            s.fmu.setReal(s.vrs([p]), [p0])
            fd[:, j] = (8 * (values[1] - values[-1]) - (values[2] - values[-2])) / (12 * h)
        assert not s.log.messages(), s.log.messages()
        if case[0] in NO_DEPTH_DERIVATIVE:
            assert dd_status(s, names, ["env.depth"]) == fmi2Error
            assert "the parameters give no valid system: node 1 is at z = -350 m, below the seabed" in last_error(s)[2]
        s.fmu.exitInitializationMode()
        assert dd_status(s, names, parameters[:1]) == fmi2Error
        assert last_error(s)[2] == (
            f"fmi2GetDirectionalDerivative: known {parameters[0]} is a parameter: derivatives "
            "with respect to parameters are available in initialization mode only")
    finally:
        s.free()
    close_by_kind(J, fd, 1e-5, (names, parameters), 1e-5)
    close_by_kind(np.array([both]).T, (J[:, 0] + J[:, 1])[:, None], 1e-5, (names, ["both"]), 1e-5)


def test_invalid_parameters_failure_names_the_function(models, unzipped):
    """Parameters that give no valid system (fig8 with a seabed above its anchors at -350 m)
    are accepted by fmi2SetReal in initialization mode and refused, fmi2Error, by whatever
    builds the system next: each message should name that function."""
    model = models[("fig8", "nodes")]
    s = Slave(model, unzipped[("fig8", "nodes")])
    try:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        assert dd_status(s, ["line[1].H"], ["env.depth"]) == fmi2Error  # the -h re-solve
        messages = [last_error(s)[2]]
        s.fmu.setReal(s.vrs(["env.depth"]), [300.0])
        assert get_real_raw(s, ["line[1].H"])[0] == fmi2Error
        messages.append(last_error(s)[2])
        assert call(s.fmu.fmi2ExitInitializationMode, s.fmu.component) == fmi2Error
        messages.append(last_error(s)[2])
        for function, message in zip(("fmi2GetDirectionalDerivative", "fmi2GetReal",
                                      "fmi2ExitInitializationMode"), messages):
            assert "the parameters give no valid system: node 1 is at z = -350 m" in message
            assert message.startswith(f"{function}: "), message
    finally:
        s.free()


def test_directional_derivative_refuses_discrete_variables(oc3):
    """solver.* are discrete: refused as unknowns (solver.residual is Real, but discrete), and
    solver.on_failure (an Integer parameter) as a known; fmi2Error, logged, nothing else."""
    s = oc3
    s.initialize()

    def dd(unknowns, knowns):
        return dd_status(s, unknowns, knowns)

    for unknown in ("solver.residual", "solver.ok", "solver.iterations"):
        assert dd(["line[1].H", unknown], ["platform.x"]) == fmi2Error, unknown
        assert last_error(s)[2] == (
            f"fmi2GetDirectionalDerivative: unknown {unknown} is not a continuous Real output "
            "(solver.* are discrete)")
    assert dd(["line[1].H"], ["solver.on_failure"]) == fmi2Error
    assert last_error(s)[2] == (
        "fmi2GetDirectionalDerivative: known solver.on_failure is not a Real input or parameter")
    assert dd(["line[1].H"], ["line[2].T_fair"]) == fmi2Error  # an output is no known either
    assert "known line[2].T_fair is not a Real input or parameter" in last_error(s)[2]
    assert dd(["line[1].H"], ["platform.x"]) == fmi2OK
    assert s.step() == fmi2OK


def test_freed_foreign_and_corrupted_states_are_refused(models, unzipped):
    """fmi2SetFMUstate / fmi2FreeFMUstate / fmi2SerializedFMUstateSize with a freed or foreign
    FMUstate pointer, and fmi2DeSerializeFMUstate of a corrupted (one bit flipped anywhere,
    truncated) or another FMU's serialized state, are fmi2Error, logged, and change nothing:
    the instance still restores its good state bit for bit afterwards."""
    from fmpy.fmi2 import fmi2FMUstate

    model = models[("oc3", "pose")]
    s = Slave(model, unzipped[("oc3", "pose")])
    # one Log for both: fmpy's native logger proxy keeps one master logger per process
    other = Slave(models[("fig8", "pose")], unzipped[("fig8", "pose")], name="other", log=s.log)
    try:
        s.initialize(model.input_values((3.0, 0.0, 0.0, 0.0, 0.0, 0.0)))
        saved = s.outputs()
        state = s.fmu.getFMUstate()
        blob = s.fmu.serializeFMUstate(state)
        s.set_inputs(model.input_values((6.0, 1.0, 0.0, 0.0, 0.0, 0.0)))
        assert s.step() == fmi2OK
        moved = s.outputs()
        assert not np.array_equal(moved, saved)

        # a freed state pointer
        stale = fmi2FMUstate(state.value)
        s.fmu.freeFMUstate(state)
        assert state.value is None  # fmi2FreeFMUstate sets the master's pointer to NULL
        s.log.clear()
        assert call(s.fmu.fmi2SetFMUstate, s.fmu.component, stale) == fmi2Error
        assert last_error(s)[2].startswith(
            "fmi2SetFMUstate: FMUstate is not a live state of this FMU (freed already")
        assert call(s.fmu.fmi2FreeFMUstate, s.fmu.component, byref(stale)) == fmi2Error
        assert last_error(s)[2] == (
            "fmi2FreeFMUstate: FMUstate is not a live state of this FMU (freed already?): "
            "nothing was freed")
        size = ctypes.c_size_t()
        assert call(s.fmu.fmi2SerializedFMUstateSize, s.fmu.component, stale, byref(size)) == fmi2Error
        # a pointer that never was a state
        foreign = ctypes.create_string_buffer(64)
        assert call(s.fmu.fmi2SetFMUstate, s.fmu.component,
                    fmi2FMUstate(ctypes.addressof(foreign))) == fmi2Error
        assert len(s.log.records) == 4 and all(r[0] == fmi2Error for r in s.log.records)
        assert np.array_equal(s.outputs(), moved)

        def deserialize(data):
            restored = fmi2FMUstate()
            buffer = ctypes.create_string_buffer(bytes(data), len(data))
            status = call(s.fmu.fmi2DeSerializeFMUstate, s.fmu.component, buffer, len(data),
                          byref(restored))
            return status, restored

        # one bit flipped, at every 97th byte and in the first and last bytes
        for at in sorted({0, len(blob) - 1, *range(0, len(blob), 97)}):
            corrupted = bytearray(blob)
            corrupted[at] ^= 0x10
            status, restored = deserialize(corrupted)
            assert status == fmi2Error and restored.value is None, at
            message = last_error(s)[2]
            assert message.startswith("fmi2DeSerializeFMUstate: the state was refused: "), message
            if at >= 4:  # (the first 4 bytes are the magic "MSQS")
                assert "the state is corrupted: its CRC-32 is" in message, (at, message)
        status, _ = deserialize(blob[: len(blob) // 2])
        assert status == fmi2Error
        # another FMU's state: the GUID says so (the checksum is good)
        other.initialize()
        theirs = other.fmu.getFMUstate()
        their_blob = other.fmu.serializeFMUstate(theirs)
        other.fmu.freeFMUstate(theirs)
        status, _ = deserialize(their_blob)
        assert status == fmi2Error
        assert "the state belongs to another FMU: it was saved by GUID " + other.model.md.guid in last_error(s)[2]
        assert np.array_equal(s.outputs(), moved)

        # the good serialized state still restores, bit for bit
        status, restored = deserialize(blob)
        assert status == fmi2OK
        s.fmu.setFMUstate(restored)
        assert np.array_equal(s.outputs(), saved)
        s.fmu.freeFMUstate(restored)
    finally:
        other.free()
        s.free()
