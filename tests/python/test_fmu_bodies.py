"""The FMU of a deck with several bodies (tests/data/decks/three_bodies.map: bodies 1, 2 and
east; 1 and east are not coupled) from fmpy: fmpy validates it, simulate_fmu and FMU2Slave step
it with the bodies moved, and the loads, tensions and the coupled stiffness equal
``msqs solve --pose ID=... --json --stiffness``; directional derivatives of the loads equal the
FMU's own central differences. With ``msqs farm`` (when it exists): a 3 x 3 farm with shared
lines gives 54 inputs, validates and steps.

Tolerances as in test_fmu.py: against the CLI 1e-9 relative plus 1e-9 of the scale of the
quantity (forces: the largest tension F; moments F D, D the largest coordinate; K entries: the
largest entry of their 3x3 block); derivatives 1e-5 (relative, floor 1e-5 of the column's
largest entry of the same kind).
"""
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import DECKS_DIR, _run, build_fmu

POSE = ("x", "y", "z", "roll", "pitch", "yaw")
LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
BODIES = [("1", "platform[1]"), ("2", "platform[2]"), ("east", "platform.east")]
# (body id, pose with angles in degrees) per step: step k moves them by k times these.
MOTION = {"1": (-1.5, 0.5, 0.0, 0.0, 0.5, 0.0), "2": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
          "east": (1.0, 0.5, 0.25, 0.25, 0.0, 2.5)}
STEPS = 3
RTOL = 1e-9


@pytest.fixture(scope="module")
def three_fmu(tmp_path_factory, msqs_bin):
    path = tmp_path_factory.mktemp("bodies") / "three_bodies.fmu"
    return build_fmu(msqs_bin, DECKS_DIR / "three_bodies.map", path, "--inputs", "pose")


def cli_solve(msqs_bin, deck, poses, stiffness=True):
    args = [str(msqs_bin), "solve", str(deck), "--json"]
    for body, q in poses.items():
        args += ["--pose", f"{body}=" + ",".join(repr(float(v)) for v in q)]
    if stiffness:
        args += ["--stiffness"]
    return json.loads(_run(args).stdout)


def pose_at(k):
    return {b: tuple(k * v for v in q) for b, q in MOTION.items()}


def input_values(poses):
    """{input name: value} for {body id: pose in degrees}."""
    values = {}
    for body, prefix in BODIES:
        q = poses.get(body, (0.0,) * 6)
        for d, name in enumerate(POSE):
            values[f"{prefix}.{name}"] = q[d] if d < 3 else math.radians(q[d])
    return values


def expected(cli):
    """{FMU output name: value} from the CLI's JSON: the body loads, tensions, the coupled K."""
    out = {}
    for (body, prefix), b in zip(BODIES, cli["bodies"]):
        assert str(b["id"]) == body
        for d, name in enumerate(LOADS):
            out[f"{prefix}.{name}"] = b["load"][d]
    for e in cli["elements"]:
        out[f"line[{e['id']}].T_fair"] = e["T_fair"]
    K = np.array(cli["stiffness"]["body"])
    for i in range(18):
        for j in range(18):
            if K[6 * (i // 6):6 * (i // 6) + 6, 6 * (j // 6):6 * (j // 6) + 6].any():
                out[f"K[{i + 1},{j + 1}]"] = K[i, j]
    return out, K


def floor_of(cli, K):
    F = max(e["T_fair"] for e in cli["elements"])
    D = max(abs(n[a]) for n in cli["nodes"] for a in "xyz")

    def floor(name):
        if name.startswith("K["):
            i, j = (int(x) - 1 for x in name[2:-1].split(","))
            return RTOL * np.abs(K[3 * (i // 3):3 * (i // 3) + 3, 3 * (j // 3):3 * (j // 3) + 3]).max()
        if ".M" in name:
            return RTOL * F * D
        return RTOL * F

    return floor


def check(values, cli):
    want, K = expected(cli)
    floor = floor_of(cli, K)
    bad = [(n, values[n], b) for n, b in want.items()
           if not abs(values[n] - b) <= RTOL * abs(b) + floor(n)]
    assert not bad, f"{len(bad)} mismatches, e.g. {bad[:5]}"


def test_names_and_validation(three_fmu):
    assert validate_fmu(str(three_fmu)) == []
    md = read_model_description(str(three_fmu))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == [f"{p}.{d}" for _, p in BODIES for d in POSE]
    names = {v.name for v in md.modelVariables}
    assert {f"{p}.{d}" for _, p in BODIES for d in LOADS} <= names
    assert {f"{p}.reference.{a}" for _, p in BODIES for a in "xyz"} <= names
    ks = [v.name for v in md.modelVariables if v.name.startswith("K[")]
    assert len(ks) == 7 * 36 and "K[1,13]" not in names and "K[13,7]" in names
    # Body 1's loads depend on bodies 1 and 2 only (ModelStructure/Outputs).
    fx1 = next(u for u in md.outputs if u.variable.name == "platform[1].Fx")
    assert sorted(d.name for d in fx1.dependencies) == sorted(
        f"{p}.{d}" for p in ("platform[1]", "platform[2]") for d in POSE)


def test_simulate_fmu_equals_msqs_solve(three_fmu, msqs_bin):
    md = read_model_description(str(three_fmu))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    rows = [(float(k), *input_values(pose_at(k)).values()) for k in range(STEPS + 1)]
    signals = np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in inputs])
    want, _ = expected(cli_solve(msqs_bin, DECKS_DIR / "three_bodies.map", pose_at(1)))
    result = simulate_fmu(str(three_fmu), start_time=0.0, stop_time=float(STEPS),
                          output_interval=1.0, input=signals, output=list(want))
    # fmpy sets the inputs at a step's start and records the outputs after it: row k + 1
    # holds the outputs of pose k.
    for k in range(STEPS):
        cli = cli_solve(msqs_bin, DECKS_DIR / "three_bodies.map", pose_at(k))
        check({n: float(result[n][k + 1]) for n in want}, cli)


def test_fmu2slave_steps_and_derivatives(three_fmu, msqs_bin, tmp_path):
    md = read_model_description(str(three_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(three_fmu), unzipdir=str(tmp_path / "unzipped"))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bodies")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    poses = pose_at(2)
    values = input_values(poses)
    fmu.setReal([vr[n] for n in values], list(values.values()))
    fmu.doStep(0.0, 1.0)
    cli = cli_solve(msqs_bin, DECKS_DIR / "three_bodies.map", poses)
    want, _ = expected(cli)
    got = dict(zip(want, fmu.getReal([vr[n] for n in want])))
    check(got, cli)
    # d(loads)/d(every input) against central differences of the FMU's own loads.
    loads = [f"{p}.{d}" for _, p in BODIES for d in LOADS]
    load_vrs = [vr[n] for n in loads]
    state = fmu.getFMUstate()
    for name in values:
        dd = np.array(fmu.getDirectionalDerivative(load_vrs, [vr[name]], [1.0]))
        h = 1e-5 if name.endswith(("roll", "pitch", "yaw")) else 1e-5 * 200.0

        def at(x):
            fmu.setFMUstate(state)
            fmu.setReal([vr[name]], [values[name] + x])
            out = np.array(fmu.getReal(load_vrs))
            return out

        d1 = (at(h) - at(-h)) / (2 * h)
        d2 = (at(2 * h) - at(-2 * h)) / (4 * h)
        cd = (4 * d1 - d2) / 3
        fmu.setFMUstate(state)
        for kind in (slice(0, 3), slice(3, 6)):
            rows = [b * 6 + r for b in range(3) for r in range(6)[kind]]
            scale = np.abs(cd[rows]).max()
            for r in rows:
                assert abs(dd[r] - cd[r]) <= 1e-5 * abs(cd[r]) + 1e-5 * scale, (
                    f"d {loads[r]} / d {name}: {dd[r]} vs {cd[r]}")
        # Body 1 and east are not coupled: exactly zero.
        if name.startswith("platform.east"):
            assert not dd[0:6].any(), name
        if name.startswith("platform[1]"):
            assert not dd[12:18].any(), name
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()


def test_farm_3x3_shared_fmu(msqs_bin, tmp_path):
    """msqs farm --rows 3 --cols 3 --shared, msqs fmu --inputs pose:
    54 inputs, fmpy validate accepts it, and it steps."""
    deck = tmp_path / "farm.dat"
    _run([str(msqs_bin), "farm", "--rows", "3", "--cols", "3", "--shared", "-o", str(deck)])
    fmu_path = build_fmu(msqs_bin, deck, tmp_path / "farm.fmu", "--inputs", "pose")
    md = read_model_description(str(fmu_path))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert len(inputs) == 54
    result = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmu_path)],
                            capture_output=True, text=True)
    assert result.returncode == 0 and "No problems found." in result.stdout, result.stdout
    signals = np.array([(0.0, 0.0), (2.0, 2.0)],
                       dtype=[("time", np.float64), (inputs[0], np.float64)])
    result = simulate_fmu(str(fmu_path), stop_time=2.0, output_interval=1.0, input=signals,
                          output=[n for n in (v.name for v in md.modelVariables)
                                  if n.endswith(".Fx") and n.startswith("platform")])
    assert len(result) == 3 and all(np.isfinite(result[n]).all() for n in result.dtype.names)
    # Body 1 moved 2 m in x: its surge load changes (it pulls back), the far corner's does not.
    assert inputs[0] == "platform[1].x"
    assert result["platform[1].Fx"][-1] < result["platform[1].Fx"][0] - 1e3
    assert abs(result["platform[9].Fx"][-1] - result["platform[9].Fx"][0]) < 1e-6
