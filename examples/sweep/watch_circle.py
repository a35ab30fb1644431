#!/usr/bin/env python3
"""The watch circle of a moored platform: the msqs FMU (pose inputs; OC3-Hywind by default)
offset in N headings x M offsets in the x-y plane (optionally at a fixed yaw), on Dask workers.

    python examples/sweep/watch_circle.py [--quick] [--workers N] [--scheduler ADDR] [--json]
        [--headings N] [--offsets M] [--max-offset METRES] [--yaw DEG] [--tension-limit KN]
        [--fmu FILE.fmu] [--out DIR] [--no-plot] [--chunk-size N] [--on-failure hold|stop]

The heading is measured from +x towards +y; a case is the pose x = r cos(heading),
y = r sin(heading), z = 0, roll = pitch = 0, yaw = --yaw. Per case: the fairlead tension of
every line, the mooring load on the platform (platform.Fx .. .Mz) and the solver's status.

Writes DIR/watch_circle.nc (an xarray Dataset in NetCDF-4: dims heading x offset x line, with
the inputs, the failed cases' reasons, the FMU's GUID, the msqs version and this command line)
and DIR/watch_circle.png: the largest fairlead tension per heading and offset, the restoring
force against offset, and a polar plot of the offset at which the tension limit is reached.
DIR defaults to target/sweep/watch_circle.

--json: the last line of stdout is one JSON object
{"cases", "failed", "seconds", "results": [{"heading_deg", "offset_m", "T_fair_max_N"}, ...]}
(heading by heading, offsets increasing; T_fair_max_N is the largest line[k].T_fair over the
lines at that pose, null for a failed case; "seconds" is the sweep's run time, without building
the FMU or starting the cluster). With --yaw other than 0 the poses are rotated, which that
contract excludes, so --json refuses it.
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import msqs_sweep as ms  # noqa: E402

QUICK = {"headings": 12, "offsets": 11}  # 132 cases: 30 deg x 4 m
FULL = {"headings": 72, "offsets": 41}  # 2952 cases: 5 deg x 1 m


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help=f"{QUICK['headings']} headings x {QUICK['offsets']} offsets "
                        f"({QUICK['headings'] * QUICK['offsets']} cases)")
    p.add_argument("--json", action="store_true", help="the results as JSON on stdout's last line")
    p.add_argument("--headings", type=int, help=f"headings over 0-360 deg (default {FULL['headings']})")
    p.add_argument("--offsets", type=int, help=f"offsets over 0-max (default {FULL['offsets']})")
    p.add_argument("--max-offset", type=float, default=40.0, help="the largest offset [m] (40)")
    p.add_argument("--yaw", type=float, default=0.0, help="platform yaw in every case [deg] (0)")
    p.add_argument("--tension-limit", type=float, metavar="KN",
                   help="the tension limit of the polar plot [kN] (default: twice the largest "
                        "pretension, the largest T_fair at zero offset)")
    p.add_argument("--out", type=Path, default=ms.REPO / "target" / "sweep" / "watch_circle",
                   help="output folder (target/sweep/watch_circle)")
    p.add_argument("--no-plot", action="store_true", help="write the NetCDF file only")
    ms.add_run_options(p)
    args = p.parse_args(argv)
    args.workers = ms.workers_from(args, p)
    preset = QUICK if args.quick else FULL
    args.headings = args.headings or preset["headings"]
    args.offsets = args.offsets or preset["offsets"]
    if args.headings < 1 or args.offsets < 2:
        p.error("--headings must be at least 1 and --offsets at least 2")
    if not (math.isfinite(args.max_offset) and args.max_offset > 0):
        p.error("--max-offset must be positive")
    if args.json and args.yaw != 0.0:
        p.error("--json is the contract of poses without rotation: give no --yaw")
    if args.tension_limit is not None and not args.tension_limit > 0:
        p.error("--tension-limit must be positive")
    return args


def grid(args):
    """(headings [deg], offsets [m]), each value computed exactly (k * step, not a running sum)."""
    headings = np.array([360.0 * k / args.headings for k in range(args.headings)])
    offsets = np.array([args.max_offset * k / (args.offsets - 1) for k in range(args.offsets)])
    return headings, offsets


def poses(headings, offsets, yaw_deg):
    """(cases, 6) pose inputs, heading by heading, offsets increasing (each heading a path out
    from the neutral pose, so each warm start is a short step)."""
    h = np.radians(headings)[:, None]
    r = offsets[None, :]
    x = (r * np.cos(h)).ravel()
    y = (r * np.sin(h)).ravel()
    out = np.zeros((x.size, 6))
    out[:, 0] = x
    out[:, 1] = y
    out[:, 5] = math.radians(yaw_deg)
    return out


def offset_at_limit(offsets, tension, ok, limit):
    """Per heading (rows): the offset where the largest tension first reaches the limit,
    linearly interpolated between grid offsets, and why it is missing (NaN): "not reached"
    within the grid, or a failed case before it."""
    at = np.full(len(tension), np.nan)
    note = []
    for i, (t, good) in enumerate(zip(tension, ok)):
        why = f"not reached within {offsets[-1]:g} m"
        for j in range(len(offsets)):
            if not good[j]:
                why = f"case at {offsets[j]:g} m failed before the limit"
                break
            if t[j] >= limit:
                if j == 0:
                    at[i] = offsets[0]
                else:
                    a = (limit - t[j - 1]) / (t[j] - t[j - 1])
                    at[i] = offsets[j - 1] + a * (offsets[j] - offsets[j - 1])
                why = ""
                break
        note.append(why)
    return at, note


def dataset(args, info, results, headings, offsets, inputs):
    import xarray as xr

    lines = info.lines()
    nh, no = len(headings), len(offsets)
    shape = (nh, no)
    T = np.stack([results[f"line[{k}].T_fair"].reshape(shape) for k in lines], axis=-1)
    with np.errstate(invalid="ignore"):
        T_max = np.where(results.ok.reshape(shape), np.max(T, axis=-1), np.nan)
    F = {c: results[f"platform.{c}"].reshape(shape) for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")}
    h = np.radians(headings)[:, None]
    # the load's component against the offset's direction: the restoring force
    restoring = -(F["Fx"] * np.cos(h) + F["Fy"] * np.sin(h))
    ok = results.ok.reshape(shape)
    pretension = T_max[:, 0]
    limit = (args.tension_limit * 1e3 if args.tension_limit is not None
             else 2.0 * float(np.nanmax(pretension)))
    at, note = offset_at_limit(offsets, T_max, ok, limit)

    dims = ("heading", "offset")
    data = {
        "platform_x": (dims, inputs[:, 0].reshape(shape), {"units": "m", "fmi_name": "platform.x"}),
        "platform_y": (dims, inputs[:, 1].reshape(shape), {"units": "m", "fmi_name": "platform.y"}),
        "T_fair": (dims + ("line",), T, {"units": "N", "long_name": "fairlead tension",
                                         "fmi_name": "line[k].T_fair"}),
        "T_fair_max": (dims, T_max, {"units": "N", "long_name": "largest fairlead tension"}),
        "restoring_force": (dims, restoring, {
            "units": "N", "long_name": "mooring load against the offset's direction",
            "definition": "-(platform.Fx cos(heading) + platform.Fy sin(heading))"}),
        "ok": (dims, ok, {"long_name": "the solve succeeded (solver.ok, step not discarded)"}),
        "status": (dims, results.status.reshape(shape), {
            "long_name": "per-case status",
            "flag_values": np.array(sorted(ms.STATUS_NAMES), dtype=np.int8),
            "flag_meanings": " ".join(ms.STATUS_NAMES[k].replace(" ", "_")
                                      for k in sorted(ms.STATUS_NAMES))}),
        "reason": (dims, results.reason.reshape(shape).astype(str),
                   {"long_name": "why the case failed (the FMU's message); empty if ok"}),
        "iterations": (dims, results.iterations.reshape(shape),
                       {"long_name": "solver.iterations (outer Newton iterations)"}),
        "offset_at_limit": (("heading",), at, {
            "units": "m", "long_name": "offset at which T_fair_max reaches tension_limit",
            "comment": "linear between grid offsets; NaN: see offset_at_limit_note"}),
        "offset_at_limit_note": (("heading",), np.array(note, dtype=str)),
        "tension_limit": ((), limit, {"units": "N", "source": "--tension-limit" if
                                      args.tension_limit is not None else "2 x pretension"}),
        "yaw": ((), args.yaw, {"units": "deg"}),
    }
    for c, v in F.items():
        unit = "N" if c.startswith("F") else "N.m"
        data[f"platform_{c}"] = (dims, v, {"units": unit, "fmi_name": f"platform.{c}",
                                           "long_name": "mooring load on the platform"})
    coords = {
        "heading": ("heading", headings, {"units": "deg", "long_name": "offset direction, "
                                          "from +x towards +y"}),
        "offset": ("offset", offsets, {"units": "m", "long_name": "horizontal offset"}),
        "line": ("line", np.array(lines), {"long_name": "element id k of line[k]"}),
    }
    attrs = ms.provenance(info, results)
    attrs.update({"sweep": "watch circle", "headings": len(headings), "offsets": len(offsets),
                  "max_offset_m": args.max_offset, "yaw_deg": args.yaw,
                  "on_failure": args.on_failure})
    return xr.Dataset(data, coords=coords, attrs=attrs)


def plot(ds, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    headings = ds.heading.values
    offsets = ds.offset.values
    T = ds.T_fair_max.values / 1e3
    ok = ds.ok.values.astype(bool)
    limit = float(ds.tension_limit) / 1e3
    fig = plt.figure(figsize=(16, 5.2), layout="constrained")
    fig.suptitle(f"Watch circle of {ds.attrs['fmu_model_name']} (msqs {ds.attrs['msqs_version']}, "
                 f"{ds.attrs['cases']} cases, {ds.attrs['failed']} failed, yaw "
                 f"{float(ds.yaw):g} deg)")

    # 1: the largest fairlead tension over heading and offset, as a map of the offset plane
    ax = fig.add_subplot(1, 3, 1, projection="polar")
    hh = np.radians(np.append(headings, 360.0))
    TT = np.vstack([T, T[:1]])  # closed at 360 deg
    levels = np.linspace(np.nanmin(T), np.nanmax(T), 15) if np.isfinite(T).any() else 10
    m = ax.contourf(hh, offsets, TT.T, levels=levels, cmap="viridis")
    if np.isfinite(T).any() and np.nanmin(T) < limit < np.nanmax(T):
        ax.contour(hh, offsets, TT.T, levels=[limit], colors="red", linewidths=1.5)
    bad = ~ok
    if bad.any():
        hb, ob = np.meshgrid(np.radians(headings), offsets, indexing="ij")
        ax.plot(hb[bad], ob[bad], "x", color="red", ms=6, label="failed")
        ax.legend(loc="lower left", fontsize=8)
    fig.colorbar(m, ax=ax, label="largest fairlead tension [kN]", shrink=0.8)
    ax.set_title("largest T_fair [kN] over the offset plane\n(radius: offset [m]; red: the limit)",
                 fontsize=10)

    # 2: the restoring force against offset, a curve per heading
    ax = fig.add_subplot(1, 3, 2)
    cmap = plt.get_cmap("twilight")
    for i, h in enumerate(headings):
        ax.plot(offsets, ds.restoring_force.values[i] / 1e3, color=cmap(h / 360.0), lw=1)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, 360))
    fig.colorbar(sm, ax=ax, label="heading [deg]")
    ax.set_xlabel("offset [m]")
    ax.set_ylabel("restoring force [kN]")
    ax.set_title("mooring force against the offset's direction", fontsize=10)
    ax.grid(alpha=0.3)

    # 3: the offset at which the tension limit is reached, per heading
    ax = fig.add_subplot(1, 3, 3, projection="polar")
    at = ds.offset_at_limit.values
    reached = np.isfinite(at)
    closed = np.append(np.radians(headings), np.radians(headings[0]) + 2 * np.pi)
    ax.plot(closed, np.append(at, at[0]), "-", color="C3")
    ax.plot(np.radians(headings[reached]), at[reached], "o", color="C3", ms=4,
            label=f"reached at {limit:.0f} kN")
    if (~reached).any():
        ax.plot(np.radians(headings[~reached]), np.full((~reached).sum(), offsets[-1]), "^",
                color="grey", ms=5, label=f"not reached by {offsets[-1]:g} m (or failed)")
    ax.set_ylim(0, offsets[-1])
    ax.set_title(f"offset [m] at which the largest T_fair reaches {limit:.0f} kN", fontsize=10)
    ax.legend(loc="lower left", fontsize=8, bbox_to_anchor=(-0.1, -0.15))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    args = parse(argv)
    fmu = args.fmu or ms.build_fmu(ms.REPO / "target" / "sweep" / "OC3Hywind_pose.fmu")
    info = ms.FmuInfo.read(fmu)
    if not set(ms.POSE_INPUTS) <= set(info.inputs):
        raise SystemExit(f"{fmu}: not an FMU with pose inputs (build it with --inputs pose)")
    lines = info.lines()
    headings, offsets = grid(args)
    inputs = poses(headings, offsets, args.yaw)
    outputs = tuple(f"line[{k}].T_fair" for k in lines) + tuple(
        f"platform.{c}" for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"))
    sweep = ms.Sweep(inputs, outputs, chunk_size=args.chunk_size, on_failure=args.on_failure)
    t0 = time.perf_counter()
    results = ms.run(sweep, info, workers=args.workers, scheduler=args.scheduler,
                     progress=False if args.no_progress else None)
    wall = time.perf_counter() - t0

    ds = dataset(args, info, results, headings, offsets, inputs)
    args.out.mkdir(parents=True, exist_ok=True)
    nc = args.out / "watch_circle.nc"
    ds.to_netcdf(nc, engine="netcdf4")
    png = args.out / "watch_circle.png"
    if not args.no_plot:
        plot(ds, png)

    n = len(sweep)
    print(f"watch circle of {info.model_name} ({info.path.name}, GUID {info.guid}): "
          f"{len(headings)} headings x {len(offsets)} offsets = {n} cases, "
          f"{results.failed} failed")
    print(f"  {results.scheduler}, {results.chunks} chunks of <= {results.chunk_size}: "
          f"{results.seconds:.3f} s ({n / results.seconds:,.0f} cases/s" +
          (")" if results.scheduler == "serial" else f"; {wall:.1f} s with the cluster's start)"))
    for i, why, reason in results.failures()[:5]:
        print(f"  failed: heading {headings[i // len(offsets)]:g} deg, offset "
              f"{offsets[i % len(offsets)]:g} m: {why}: {reason}")
    T = ds.T_fair_max.values
    if np.isfinite(T).any():
        i, j = np.unravel_index(np.nanargmax(T), T.shape)
        print(f"  largest fairlead tension {T[i, j] / 1e3:.1f} kN at heading {headings[i]:g} "
              f"deg, offset {offsets[j]:g} m; limit {float(ds.tension_limit) / 1e3:.1f} kN")
    at = ds.offset_at_limit.values
    if np.isfinite(at).any():
        i = np.nanargmin(at)
        print(f"  the limit is reached first at heading {headings[i]:g} deg, offset {at[i]:.2f} m")
    print(f"  wrote {nc}" + ("" if args.no_plot else f" and {png}"))
    if args.json:
        rows = []
        for i, h in enumerate(headings):
            for j, r in enumerate(offsets):
                t = T[i, j]
                rows.append({"heading_deg": float(h), "offset_m": float(r),
                             "T_fair_max_N": float(t) if np.isfinite(t) else None})
        print(json.dumps({"cases": n, "failed": results.failed, "seconds": results.seconds,
                          "results": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
