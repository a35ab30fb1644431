"""examples/sweep: the sweep runner and its two scripts (issue 13).

- watch_circle.py --quick prints the same results, bit for bit, serially (--workers 0), on a
  2-worker LocalCluster (--workers 2) and on an existing scheduler (--scheduler ADDR); they
  equal ``msqs solve --pose`` to 1e-9 at a few poses; the JSON is the contract's.
- Failures are data: infeasible poses (fairleads below the seabed) are recorded with the FMU's
  reason, in both failure modes, serially and on the cluster, and the sweep goes on with correct
  results; a parameter set the FMU refuses at initialization fails its chunk, not the sweep.
- design_sweep.py: K11 and the tensions at swept line lengths equal ``msqs solve`` of the deck
  with those lengths; infeasible designs are the ones over the limit; it plots.
- bench_sweep.py --quick writes its markdown table.

One LocalCluster of 2 worker processes serves the module (the --scheduler run and the API
tests); the scripts' own --workers 2 run starts another, as a user's would.
"""
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import DECKS_DIR, REPO

SWEEP = REPO / "examples" / "sweep"
sys.path.insert(0, str(SWEEP))  # before the cluster starts: its workers inherit sys.path
import msqs_sweep as ms  # noqa: E402

OC3 = ("oc3", "pose")
RTOL = 1e-9  # against msqs solve (the FMU and the CLI solve the same equations to 1e-10 of the
#              force scale, and the catenary's rounding is 1e-15)
CONTRACT_KEYS = {"cases", "failed", "seconds", "results"}
RESULT_KEYS = {"heading_deg", "offset_m", "T_fair_max_N"}


def run_script(script, *args, timeout=240):
    done = subprocess.run([sys.executable, str(SWEEP / script), *map(str, args)],
                          cwd=REPO, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{script} {args} exited {done.returncode}:\n{done.stderr}"
    return done


def last_json(done):
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def oc3_fmu(fmus):
    return fmus[OC3]


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 single-threaded worker processes (the machine has 2 cores), as
    --workers 2 makes it."""
    with ms.client_for(2) as (client, _):
        yield client


@pytest.fixture(scope="module")
def watch_circles(oc3_fmu, cluster, tmp_path_factory):
    """The three --quick runs: {name: (JSON, Dataset, folder)}."""
    import xarray as xr

    runs = {}
    for name, options in [("serial", ["--workers", "0"]),  # (plotting takes seconds: once)
                          ("local2", ["--workers", "2", "--no-plot"]),
                          ("scheduler", ["--scheduler", cluster.scheduler.address, "--no-plot"])]:
        out = tmp_path_factory.mktemp(f"watch_{name}")
        done = run_script("watch_circle.py", "--quick", "--json", "--no-progress",
                          "--fmu", oc3_fmu, "--out", out, *options)
        with xr.open_dataset(out / "watch_circle.nc") as ds:
            runs[name] = (last_json(done), ds.load(), out)
    return runs


def test_watch_circle_quick_is_bit_identical_serial_local_cluster_and_scheduler(watch_circles):
    serial, ds, out = watch_circles["serial"]
    assert set(serial) == CONTRACT_KEYS
    assert serial["cases"] >= 100 and serial["cases"] == len(serial["results"])
    assert serial["failed"] == 0 and serial["seconds"] > 0
    assert all(set(r) == RESULT_KEYS for r in serial["results"])
    # heading by heading, offsets increasing, from 0 to 40 m
    headings = [r["heading_deg"] for r in serial["results"]]
    assert headings == sorted(headings) and min(headings) == 0.0 and max(headings) < 360.0
    offsets = {r["offset_m"] for r in serial["results"]}
    assert min(offsets) == 0.0 and max(offsets) == 40.0
    for name in ("local2", "scheduler"):
        other, other_ds, _ = watch_circles[name]
        # json floats are repr()s: equal lists are equal to the last bit
        assert other["results"] == serial["results"], name
        assert (other["cases"], other["failed"]) == (serial["cases"], serial["failed"])
        for var in ds.data_vars:
            a, b = ds[var].values, other_ds[var].values
            same = np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
            assert same, f"{name}: {var} differs from the serial run"
    assert ds.attrs["scheduler"] == "serial"
    assert watch_circles["local2"][1].attrs["scheduler"].startswith("LocalCluster(2 workers")
    assert "2 workers" in watch_circles["scheduler"][1].attrs["scheduler"]
    # the work really was spread: more than one chunk
    assert ds.attrs["chunks"] > 2
    png = out / "watch_circle.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_watch_circle_equals_msqs_solve(watch_circles, solve):
    """At a few poses (on and off the axes, near and far), every line's fairlead tension and the
    mooring load equal msqs solve --pose to 1e-9."""
    _, ds, _ = watch_circles["serial"]
    T_scale = float(ds.T_fair.max())
    checked = 0
    for heading, offset in [(0.0, 40.0), (30.0, 20.0), (150.0, 36.0), (300.0, 4.0), (90.0, 0.0)]:
        case = ds.sel(heading=heading, offset=offset)
        x, y = float(case.platform_x), float(case.platform_y)
        cli = solve("oc3", (x, y, 0.0, 0.0, 0.0, 0.0))
        T_cli = {e["id"]: e["T_fair"] for e in cli["elements"]}
        for k in ds.line.values:
            t = float(case.T_fair.sel(line=k))
            assert abs(t - T_cli[int(k)]) <= RTOL * T_cli[int(k)], (heading, offset, k)
        assert float(case.T_fair_max) == max(float(v) for v in case.T_fair.values)
        load = cli["body_load"]
        for i, c in enumerate(("Fx", "Fy", "Fz", "Mx", "My", "Mz")):
            scale = T_scale * (1.0 if c.startswith("F") else 100.0)
            assert abs(float(case[f"platform_{c}"]) - load[i]) <= RTOL * scale, (heading, c)
        checked += 1
    assert checked == 5


def test_watch_circle_saves_provenance(watch_circles, oc3_fmu, msqs_bin):
    from fmpy import read_model_description

    _, ds, _ = watch_circles["local2"]
    md = read_model_description(str(oc3_fmu))
    assert ds.attrs["fmu_guid"] == md.guid
    version = subprocess.run([str(msqs_bin), "--version"], capture_output=True, text=True,
                             check=True).stdout.split()[-1]
    assert ds.attrs["msqs_version"] == version
    assert "watch_circle.py" in ds.attrs["command_line"]
    assert "--workers 2" in ds.attrs["command_line"]
    assert ds.attrs["cases"] == ds.sizes["heading"] * ds.sizes["offset"]
    # the inputs are saved with the results: the poses' offsets and headings
    r = np.hypot(ds.platform_x, ds.platform_y)
    assert np.allclose(r, ds.offset.broadcast_like(r), rtol=0, atol=1e-12)


def test_json_refuses_a_rotated_pose():
    done = subprocess.run([sys.executable, str(SWEEP / "watch_circle.py"), "--json",
                           "--yaw", "5", "--workers", "0"], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2 and "--yaw" in done.stderr


# ---------------------------------------------------------------------------------------------
# Failures are data


BAD = {7: -400.0, 8: -300.0, 30: -260.0}  # platform.z: fairleads (z = -70 m) below the seabed


def path_with_bad_poses():
    poses = np.zeros((40, 6))
    poses[:, 0] = np.linspace(0.0, 30.0, 40)
    poses[:, 1] = np.linspace(0.0, -12.0, 40)
    for i, z in BAD.items():
        poses[i, 2] = z
    return poses


OUTPUTS = ("line[1].T_fair", "line[2].T_fair", "line[3].T_fair", "platform.Fx")


@pytest.mark.parametrize("mode", ["hold", "stop"])
def test_infeasible_poses_are_recorded_with_their_reason(oc3_fmu, cluster, solve, mode):
    poses = path_with_bad_poses()
    sweep = ms.Sweep(poses, OUTPUTS, chunk_size=6, on_failure=mode)
    serial = ms.run(sweep, oc3_fmu, workers=0, progress=False)
    distributed = ms.run(sweep, oc3_fmu, client=cluster, progress=False)
    for r in (serial, distributed):
        assert len(r.ok) == len(poses)
        assert sorted(np.flatnonzero(~r.ok)) == sorted(BAD)
        assert r.failed == len(BAD)
        for i in BAD:
            # the FMU's own words: which element, and why
            assert "could not be solved" in r.reason[i] and "below" in r.reason[i], r.reason[i]
            assert r.status[i] == (1 if mode == "hold" else 2)  # fmi2Warning / fmi2Discard
            assert np.isnan(r.values[i]).all()  # not the held last good solution
        assert all(r.reason[i] == "" for i in np.flatnonzero(r.ok))
    assert np.array_equal(serial.values, distributed.values, equal_nan=True)
    assert list(serial.reason) == list(distributed.reason)
    assert np.array_equal(serial.status, distributed.status)
    # the cases right after a failure (and the last) are solved correctly
    for i in (9, 31, 39):
        cli = solve("oc3", tuple(poses[i]))
        T = {e["id"]: e["T_fair"] for e in cli["elements"]}
        for k in (1, 2, 3):
            assert abs(serial[f"line[{k}].T_fair"][i] - T[k]) <= RTOL * T[k], (mode, i, k)


def test_a_refused_parameter_set_fails_its_cases_not_the_sweep(oc3_fmu, cluster):
    """env.depth = 50 m puts the fairleads (z = -70 m) below the seabed: fmi2ExitInitialization-
    Mode refuses it. Its cases fail with that reason; the chunks of the valid depth before and
    after it solve, on the same kept instances."""
    poses = np.zeros((12, 6))
    poses[:, 0] = np.arange(12) * 2.0
    depth = np.array([320.0] * 4 + [50.0] * 4 + [320.0] * 4)[:, None]
    sweep = ms.Sweep(poses, OUTPUTS, parameters=depth, parameter_names=("env.depth",),
                     chunk_size=4)
    serial = ms.run(sweep, oc3_fmu, workers=0, progress=False)
    distributed = ms.run(sweep, oc3_fmu, client=cluster, progress=False)
    for r in (serial, distributed):
        assert list(r.ok) == [True] * 4 + [False] * 4 + [True] * 4
        for i in range(4, 8):
            assert r.status[i] == ms.STATUS_INIT_FAILED
            assert "env.depth = 50.0" in r.reason[i]
            assert "fmi2ExitInitializationMode" in r.reason[i] and "seabed" in r.reason[i]
    assert np.array_equal(serial.values, distributed.values, equal_nan=True)
    # the same chunk gives the same results before and after the refused one (both start from
    # the initialized state of depth 320; the second restores it from the kept FMU state)
    again = ms.run(ms.Sweep(poses[8:], OUTPUTS, chunk_size=4), oc3_fmu, workers=0, progress=False)
    assert np.array_equal(again.values, serial.values[8:])


def test_a_failed_task_fails_its_cases_not_the_sweep(oc3_fmu, cluster, tmp_path):
    """A task that raises on its worker (here: the FMU it is sent is not a zip file) fails its
    chunk's cases with the error as their reason, serially and on the cluster."""
    import dataclasses

    broken = tmp_path / "broken.fmu"
    broken.write_bytes(b"not an FMU")
    info = dataclasses.replace(ms.FmuInfo.read(oc3_fmu), path=broken, sha256="0" * 64)
    poses = np.zeros((10, 6))
    poses[:, 0] = np.arange(10.0)
    sweep = ms.Sweep(poses, OUTPUTS, chunk_size=4)
    for r in (ms.run(sweep, info, workers=0, progress=False),
              ms.run(sweep, info, client=cluster, progress=False)):
        assert r.failed == 10 and (r.status == ms.STATUS_LOST).all()
        assert all("BadZipFile" in reason for reason in r.reason), r.reason[0]
        assert np.isnan(r.values).all()


def test_chunking_changes_results_only_by_rounding(oc3_fmu):
    """Cases are warm-started from the previous case of their chunk, so another chunking gives
    another start point to Newton: the results agree to the solver's convergence (far below
    1e-12 here), and the same chunking is bit-identical (tested above)."""
    poses = path_with_bad_poses()
    poses[:, 2] = 0.0
    runs = [ms.run(ms.Sweep(poses, OUTPUTS, chunk_size=size), oc3_fmu, workers=0, progress=False)
            for size in (1, 7, 1000)]
    for r in runs[1:]:
        assert r.ok.all()
        scale = np.abs(runs[0].values).max(axis=0)
        assert np.all(np.abs(r.values - runs[0].values) <= 1e-12 * scale)


# ---------------------------------------------------------------------------------------------
# The design sweep


def deck_with_length(path, L):
    """The OC3 deck with the unstretched length of its line (and so of its 'repeat' copies)."""
    text = (DECKS_DIR / "OC3Hywind_MAP.dat").read_text()
    old = "1       Material   902.2        1         2"
    assert old in text
    path.write_text(text.replace(old, f"1       Material   {L!r}        1         2"))
    return path


def test_design_sweep_equals_msqs_solve_of_the_modified_deck(oc3_fmu, msqs_bin, tmp_path):
    import xarray as xr

    limit_kN = 2000.0
    done = run_script("design_sweep.py", "--workers", "0", "--json", "--no-progress",
                      "--lengths", "880,902.2,960", "--offsets", "0:40:5",
                      "--tension-limit", limit_kN, "--fmu", oc3_fmu, "--out", tmp_path)
    out = last_json(done)
    assert out["cases"] == 15 and out["failed"] == 0 and len(out["results"]) == 15
    rows = {(r["L_m"], r["offset_m"]): r for r in out["results"]}
    for r in out["results"]:  # feasible: solved and within the limit
        assert r["feasible"] == (r["T_fair_max_N"] <= limit_kN * 1e3)
    assert out["infeasible"] == sum(not r["feasible"] for r in out["results"])
    assert not rows[(880.0, 40.0)]["feasible"] and rows[(960.0, 40.0)]["feasible"]
    # shorter lines are stiffer and more tense
    assert rows[(880.0, 20.0)]["K11_N_per_m"] > rows[(902.2, 20.0)]["K11_N_per_m"] > \
        rows[(960.0, 20.0)]["K11_N_per_m"]
    for L in (880.0, 902.2, 960.0):
        deck = deck_with_length(tmp_path / f"oc3_{L}.dat", L)
        for offset in (0.0, 30.0):
            cli = json.loads(subprocess.run(
                [str(msqs_bin), "solve", str(deck), "--depth", "320", "--g", "9.80665",
                 "--pose", f"{offset!r},0,0,0,0,0", "--json", "--stiffness", "body"],
                capture_output=True, text=True, check=True).stdout)
            T = max(e["T_fair"] for e in cli["elements"])
            K11 = cli["stiffness"]["body"][0][0]
            row = rows[(L, offset)]
            assert abs(row["T_fair_max_N"] - T) <= RTOL * T, (L, offset)
            # the FMU's K is a Richardson-extrapolated central difference (README), the CLI's
            # analytic: they agree to 1e-5 (README's tolerance for the FMU's derivatives)
            assert abs(row["K11_N_per_m"] - K11) <= 1e-5 * abs(K11), (L, offset, K11)
    with xr.open_dataset(tmp_path / "design_sweep.nc") as ds:
        assert list(ds.length.values) == [880.0, 902.2, 960.0]
        assert ds.attrs["swept_lines"] == "1,2,3"
        assert list(ds.design_feasible.values) == [
            all(rows[(L, r)]["feasible"] for r in ds.offset.values) for L in ds.length.values]
    assert (tmp_path / "design_sweep.png").stat().st_size > 20_000


# ---------------------------------------------------------------------------------------------
# The throughput command


def test_bench_sweep_quick_writes_its_table(oc3_fmu, tmp_path):
    out = tmp_path / "sweeps.md"
    run_script("bench_sweep.py", "--quick", "--fmu", oc3_fmu, "--write", out)
    text = out.read_text()
    assert text.startswith("# Sweeps")
    for row in ("simulate_fmu per case", "kept instance, serial", "LocalCluster, 2 workers"):
        assert f"| {row}" in text, row
    assert "bench_sweep.py" in text and "ratio" in text
