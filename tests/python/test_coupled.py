"""examples/coupled: the msqs pose FMU as the mooring of the OC3-Hywind platform in a time-domain
co-simulation, in fmpy (a scripted FMU2Slave loop) and OSP libcosim (the platform as a second
FMU, built with PythonFMU, connected by OspSystemStructure.xml).

1. The conventions the platform relies on: -dF/d(Euler angles) from the FMU's directional
   derivatives equals K_body J(angles) (platform_model.stiffness_in_q) at a rotated pose.
2. The eigen-analysis with msqs's K_body at rest reproduces platforms.md's (which used MoorPy's K).
3. free_decay.py --quick --json in both masters (the CLI contract): surge, heave, pitch, yaw
   within 3 % of the published OC3 frequencies and within 1 % of the eigen-analysis.
4. fmpy's Jacobi loop and libcosim give the same motion (the same scheme, two masters).
5. On the generated taut mooring (examples/coupled/OC3_taut_wire.dat): the linearised one-step
   maps of explicit coupling grow (spectral radius > 1) and stiffness coupling's do not; in the
   time domain explicit coupling diverges (Gauss-Seidel at 0.5 s in fmpy, Jacobi at 0.1 s in
   fmpy and libcosim) where stiffness coupling stays close to a small-step reference.
6. The committed OspSystemStructure.xml runs in libcosim as it is.

libcosim runs in subprocesses (libcosim_master.exit_now says why).
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "coupled"
sys.path.insert(0, str(EXAMPLE))

import platform_model as pm  # noqa: E402
import study  # noqa: E402

KEYS = ("surge", "heave", "pitch", "yaw")
PUBLISHED_TOLERANCE = 0.03  # relative: the "within 3 % of the published values"
EIGEN_TOLERANCE = 0.01  # relative: "within 1 % of the eigen-analysis of the same model"


@pytest.fixture(scope="module")
def oc3():
    return study.System("oc3")


@pytest.fixture(scope="module")
def taut():
    return study.System("taut")


def test_k_body_times_euler_jacobian_is_the_derivative_of_the_load(oc3):
    import fmpy_master

    mooring = fmpy_master.MooringFMU(oc3.fmu, instance_name="k_check", tensions=False)
    q = np.array([3.0, -2.0, 1.0, math.radians(4.0), math.radians(6.0), math.radians(15.0)])
    _, k_body, _, ok = mooring.evaluate(q)
    assert ok
    derivative = np.zeros((6, 6))
    for j, ref in enumerate(mooring.pose_refs):
        derivative[:, j] = mooring.fmu.getDirectionalDerivative(mooring.load_refs, [ref], [1.0])
    mooring.close()
    k_q = pm.stiffness_in_q(k_body, q)
    scale = np.abs(derivative).max(axis=0)  # per column: N/m or N m/rad
    assert np.all(np.abs(k_q + derivative) <= 1e-6 * scale), (k_q, -derivative)
    # and K_body alone is not -dF/d(Euler angles) at this pose: the mapping matters
    assert np.abs(k_body + derivative)[:, 3:].max() > 1e-2 * scale[3:].min()


def test_eigen_analysis_with_msqs_k_matches_platforms_md(oc3):
    # platforms.md gives 3 significant digits (MoorPy's K); msqs's K_body at the static
    # equilibrium must land within half a unit of the last digit plus 0.05 %.
    for dof, published in pm.PLATFORMS_MD_EIGEN_HZ.items():
        got = oc3.undamped_hz[dof]
        assert abs(got - published) <= 0.5e-5 + 5e-4 * published, (dof, got, published)
    # the mooring K at rest is MoorPy's to 0.1 % (platforms.md: K11 41,181.2, K33 11,941.5,
    # K55 3.10785e8, K66 1.15667e7, K15 -2.81543e6)
    for (i, j), value in {(0, 0): 41181.2, (2, 2): 11941.5, (4, 4): 3.10785e8,
                          (5, 5): 1.15667e7, (0, 4): -2.81543e6}.items():
        assert math.isclose(oc3.k_body[i, j], value, rel_tol=1e-3), (i, j, oc3.k_body[i, j])


def libcosim_run(deck, h, duration, coupling, offset):
    """One libcosim run in its own process (libcosim_master.py: see exit_now there for why)."""
    command = [sys.executable, str(EXAMPLE / "libcosim_master.py"), "--deck", deck, "--step",
               repr(h), "--duration", repr(duration), "--coupling", coupling,
               "--offset", ",".join(repr(float(v)) for v in offset)]
    result = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    out = json.loads(result.stdout.strip().splitlines()[-1])
    for key in ("t", "q", "tensions"):
        out[key] = np.array(out[key])
    return out


def run_free_decay(master):
    command = [sys.executable, str(EXAMPLE / "free_decay.py"), "--master", master, "--quick", "--json"]
    result = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("master", ["fmpy", "libcosim"])
def test_free_decay_frequencies(master):
    report = run_free_decay(master)
    assert report["master"] == master
    for key in ("frequencies_hz", "eigen_hz", "eigen_damped_hz", "published_hz"):
        assert set(KEYS) <= set(report[key]), (key, report[key])
    assert report["step_s"] > 0 and report["run_seconds"] > 0
    for dof in KEYS:
        measured = report["frequencies_hz"][dof]
        assert report["decays"][dof]["periods"] >= 2, report["decays"][dof]
        assert not report["decays"][dof]["solver_failed"]
        published = pm.PUBLISHED_HZ[dof]
        assert abs(measured / published - 1) <= PUBLISHED_TOLERANCE, (dof, measured, published)
        for eigen in (report["eigen_hz"][dof], report["eigen_damped_hz"][dof]):
            assert abs(measured / eigen - 1) <= EIGEN_TOLERANCE, (dof, measured, eigen)
    # the catenary's surge stiffness grows with offset: 30 m oscillates faster than 1 m
    large = {row["amplitude_m"]: row["frequency_hz"] for row in report["large_amplitude"]}
    assert large[30.0] > 1.02 * report["frequencies_hz"]["surge"], large


@pytest.mark.parametrize("coupling", ["stiffness", "explicit"])
def test_fmpy_jacobi_loop_equals_libcosim(oc3, coupling):
    offset = np.array([2.0, 0.0, 0.5, 0.0, math.radians(1.0), math.radians(2.0)])
    a = oc3.run("fmpy", oc3.q_eq + offset, 0.5, 60.0, coupling, "jacobi")
    b = libcosim_run("oc3", 0.5, 60.0, coupling, offset)
    assert a["steps"] == b["steps"] == 120
    np.testing.assert_allclose(b["t"], a["t"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(b["q"], a["q"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b["tensions"], a["tensions"], rtol=1e-9)
    # and the motion is not trivial: the decay moved the platform
    assert np.ptp(a["q"][:, 0]) > 1.0


TAUT_OFFSET = np.array([0.5, 0.0, 0.2, 0.0, math.radians(0.5), math.radians(1.0)])


def relative_error(result, reference, h, h_reference, offset):
    stride = int(round(h / h_reference))
    n = min(len(result["q"]), len(reference["q"][::stride]))
    error = np.abs(result["q"][:n] - reference["q"][::stride][:n])
    dofs = offset > 0
    return float(np.max(error[:, dofs] / offset[dofs]))


def test_taut_mooring_linearised_maps(taut):
    # the strict limit of explicit coupling is tiny: the lag's negative damping beats the
    # 0.56 % damping of the 0.22 Hz heave mode; stiffness coupling has no limit
    assert taut.stability_limit("explicit", "gauss-seidel") < 0.05
    assert taut.stability_limit("explicit", "jacobi") < 0.05
    for ordering in ("gauss-seidel", "jacobi"):
        assert taut.stability_limit("stiffness", ordering) is None
        for h in (0.1, 0.5, 2.0):
            assert taut.amplification(h, "explicit", ordering)[1] > 1.0
            assert taut.amplification(h, "stiffness", ordering)[1] < 1.0


def test_taut_mooring_gauss_seidel_fmpy(taut):
    """h = 0.5 s (30 x the explicit limit): explicit passes 50 x the offset within 120 s
    (measured: at 52 s), stiffness coupling stays within 20 % of the offset of a 0.05 s
    reference over 60 s (measured: 12 %)."""
    h, duration = 0.5, 60.0
    q0 = taut.q_eq + TAUT_OFFSET
    bound = study.divergence_bound(TAUT_OFFSET)
    reference = taut.run("fmpy", q0, 0.05, duration, "stiffness", "gauss-seidel")
    explicit = taut.run("fmpy", q0, h, 2 * duration, "explicit", "gauss-seidel", divergence=bound)
    stiffness = taut.run("fmpy", q0, h, duration, "stiffness", "gauss-seidel", divergence=bound)
    assert explicit["diverged"]
    assert not stiffness["diverged"] and not stiffness["solver_failed"]
    assert relative_error(stiffness, reference, h, 0.05, TAUT_OFFSET) < 0.20


@pytest.mark.parametrize("master", ["fmpy", "libcosim"])
def test_taut_mooring_jacobi(taut, master):
    """libcosim's ordering at h = 0.1 s: explicit passes 50 x the offset within 240 s (growth
    time 7.7 s; measured: at 108 s), stiffness coupling stays within 10 % of the offset of a
    0.05 s reference over 120 s (measured: 6.3 %)."""
    h, duration = 0.1, 120.0
    q0 = taut.q_eq + TAUT_OFFSET
    bound = study.divergence_bound(TAUT_OFFSET)
    reference = taut.run("fmpy", q0, 0.05, duration, "stiffness", "gauss-seidel")
    if master == "libcosim":
        explicit = libcosim_run("taut", h, 2 * duration, "explicit", TAUT_OFFSET)
        stiffness = libcosim_run("taut", h, duration, "stiffness", TAUT_OFFSET)
    else:
        explicit = taut.run(master, q0, h, 2 * duration, "explicit", "jacobi", divergence=bound)
        stiffness = taut.run(master, q0, h, duration, "stiffness", "jacobi", divergence=bound)
    assert explicit["diverged"]
    assert not stiffness["diverged"] and not stiffness["solver_failed"]
    assert relative_error(stiffness, reference, h, 0.05, TAUT_OFFSET) < 0.10


def test_committed_osp_system_structure_runs_as_is():
    """examples/coupled/OspSystemStructure.xml as committed (the FMUs built into target/coupled):
    libcosim loads it, makes the 48 connections and runs 100 s from q = 0; the platform moves
    towards its static equilibrium (pitch -0.062 deg, heave +0.017 m) under the mooring's load
    (about -1.607 MN vertical)."""
    import fmus

    fmus.platform_fmu()
    fmus.mooring_fmu("oc3")
    script = """
import json, os, sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
log_output_level(CosimLogLevel.WARNING)
ex = CosimExecution.from_osp_config_file(sys.argv[1])
idx = {i.name.decode(): i.index for i in ex.slave_infos()}
refs = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for n, i in idx.items()}
obs = CosimObserver.create_last_value()
ex.add_observer(observer=obs)
ok = ex.simulate_until(target_time=100 * 10**9)
pose = obs.last_real_values(idx["platform"], [refs["platform"][n] for n in ("x", "z", "pitch")])
fz = obs.last_real_values(idx["mooring"], [refs["mooring"]["platform.Fz"]])[0]
print(json.dumps({"ok": ok, "time": ex.status().current_time, "pose": pose, "fz": fz}))
sys.stdout.flush()
os._exit(0)
"""
    result = subprocess.run([sys.executable, "-c", script, str(EXAMPLE / "OspSystemStructure.xml")],
                            cwd=REPO, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out["ok"] and out["time"] == 100 * 10**9, out
    x, z, pitch = out["pose"]
    assert -0.3 < x < 0.0 and 0.0 < z < 0.05 and -math.radians(0.2) < pitch < 0.0, out
    assert math.isclose(out["fz"], -1.607e6, rel_tol=2e-3), out
