#!/usr/bin/env python3
"""A design sweep: the unstretched length of the mooring lines (the FMU's line[k].L parameters)
against the platform's offset, on Dask workers; the surge stiffness K11, the largest fairlead
tension, and the infeasible designs marked, as contour plots.

    python examples/sweep/design_sweep.py [--quick] [--workers N] [--scheduler ADDR] [--json]
        [--lengths START:STOP:COUNT | A,B,..] [--offsets START:STOP:COUNT | A,B,..]
        [--heading DEG] [--lines all | K,K,..] [--tension-limit KN] [--design-offset M]
        [--fmu FILE.fmu] [--out DIR] [--no-plot] [--chunk-size N] [--on-failure hold|stop]

A case is one length L (given to every line in --lines; the others keep the deck's) and one
offset r along --heading (from +x towards +y): the pose x = r cos(heading), y = r sin(heading).
The lengths are parameters, fixed at initialization: the cases of one length run as chunks of
their own, each starting from that length's initialized state.

A case is **infeasible** if its solve fails (the reason is recorded) or its largest fairlead
tension exceeds --tension-limit (default: twice the largest pretension of the deck's own
lengths, at zero offset); a design (a length) is infeasible if any of its cases up to
--design-offset (default: the largest offset) is.

Writes DIR/design_sweep.nc (xarray Dataset, NetCDF-4: dims length x offset x line, with the
inputs, reasons, the FMU's GUID, the msqs version and this command line) and
DIR/design_sweep.png; DIR defaults to target/sweep/design_sweep. --json: the last line of
stdout is {"cases", "failed", "infeasible", "seconds", "results": [{"L_m", "offset_m",
"K11_N_per_m", "T_fair_max_N", "feasible"}, ...]} (length by length, offsets increasing; null
where a case failed).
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

FULL = {"lengths": "880:960:41", "offsets": "0:40:21"}  # 861 cases: 2 m x 2 m
QUICK = {"lengths": "880:960:11", "offsets": "0:40:11"}  # 121 cases: 8 m x 4 m


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help=f"lengths {QUICK['lengths']}, offsets "
                   f"{QUICK['offsets']} (121 cases)")
    p.add_argument("--json", action="store_true", help="the results as JSON on stdout's last line")
    p.add_argument("--lengths", help=f"unstretched lengths [m] (default {FULL['lengths']})")
    p.add_argument("--offsets", help=f"offsets [m] (default {FULL['offsets']})")
    p.add_argument("--heading", type=float, default=0.0, help="offset direction [deg] (0: surge)")
    p.add_argument("--lines", default="all", help="the lines whose length is swept (all)")
    p.add_argument("--tension-limit", type=float, metavar="KN",
                   help="largest allowed fairlead tension [kN] (default: twice the deck's "
                        "pretension)")
    p.add_argument("--design-offset", type=float,
                   help="the offset a design must reach within the limit [m] (default: the "
                        "largest offset)")
    p.add_argument("--out", type=Path, default=ms.REPO / "target" / "sweep" / "design_sweep",
                   help="output folder (target/sweep/design_sweep)")
    p.add_argument("--no-plot", action="store_true", help="write the NetCDF file only")
    ms.add_run_options(p)
    args = p.parse_args(argv)
    args.workers = ms.workers_from(args, p)
    preset = QUICK if args.quick else FULL
    args.lengths = ms.parse_range(args.lengths or preset["lengths"], "--lengths")
    args.offsets = ms.parse_range(args.offsets or preset["offsets"], "--offsets")
    if not (np.all(args.lengths > 0) and np.all(np.diff(args.lengths) > 0)):
        p.error("--lengths must be positive and increasing")
    if not (np.all(args.offsets >= 0) and np.all(np.diff(args.offsets) > 0)):
        p.error("--offsets must be 0 or more and increasing")
    if args.tension_limit is not None and not args.tension_limit > 0:
        p.error("--tension-limit must be positive")
    if args.design_offset is None:
        args.design_offset = float(args.offsets[-1])
    return args


def design_lines(args, info, parser_error=None):
    lines = info.lines()
    if args.lines == "all":
        return lines
    try:
        chosen = [int(k) for k in args.lines.split(",")]
    except ValueError:
        raise SystemExit(f"--lines: expected all or K,K,..., not {args.lines!r}") from None
    unknown = [k for k in chosen if k not in lines]
    if unknown:
        raise SystemExit(f"--lines: {info.path.name} has no line {unknown} (it has {lines})")
    return chosen


def cases(args, swept):
    """(inputs (cases, 6), parameters (cases, len(swept))): length by length, offsets
    increasing."""
    h = math.radians(args.heading)
    L = np.repeat(args.lengths, len(args.offsets))
    r = np.tile(args.offsets, len(args.lengths))
    inputs = np.zeros((len(L), 6))
    inputs[:, 0] = r * math.cos(h)
    inputs[:, 1] = r * math.sin(h)
    return inputs, np.repeat(L[:, None], len(swept), axis=1)


def dataset(args, info, results, inputs, swept, limit, limit_source):
    import xarray as xr

    lines = info.lines()
    shape = (len(args.lengths), len(args.offsets))
    ok = results.ok.reshape(shape)
    T = np.stack([results[f"line[{k}].T_fair"].reshape(shape) for k in lines], axis=-1)
    with np.errstate(invalid="ignore"):
        T_max = np.where(ok, np.max(T, axis=-1), np.nan)
    K11 = results["K[1,1]"].reshape(shape)
    feasible = ok & (T_max <= limit)
    within = args.offsets <= args.design_offset + 1e-12
    design_feasible = feasible[:, within].all(axis=1)
    at = np.argmin(np.abs(args.offsets - args.design_offset))
    dims = ("length", "offset")
    data = {
        "platform_x": (dims, inputs[:, 0].reshape(shape), {"units": "m"}),
        "platform_y": (dims, inputs[:, 1].reshape(shape), {"units": "m"}),
        "T_fair": (dims + ("line",), T, {"units": "N", "fmi_name": "line[k].T_fair"}),
        "T_fair_max": (dims, T_max, {"units": "N", "long_name": "largest fairlead tension"}),
        "K11": (dims, K11, {"units": "N/m", "fmi_name": "K[1,1]",
                            "long_name": "surge stiffness -dFx/dx of the mooring"}),
        "platform_Fx": (dims, results["platform.Fx"].reshape(shape), {"units": "N"}),
        "ok": (dims, ok, {"long_name": "the solve succeeded"}),
        "feasible": (dims, feasible, {"long_name": "ok and T_fair_max <= tension_limit"}),
        "design_feasible": (("length",), design_feasible, {
            "long_name": "every case up to design_offset feasible"}),
        "status": (dims, results.status.reshape(shape)),
        "reason": (dims, results.reason.reshape(shape).astype(str)),
        "iterations": (dims, results.iterations.reshape(shape)),
        "tension_limit": ((), limit, {"units": "N", "source": limit_source}),
        "design_offset": ((), float(args.offsets[at]), {"units": "m"}),
        "heading": ((), args.heading, {"units": "deg"}),
    }
    coords = {
        "length": ("length", args.lengths, {"units": "m", "long_name": "unstretched length of "
                                            "the swept lines", "fmi_name": "line[k].L"}),
        "offset": ("offset", args.offsets, {"units": "m"}),
        "line": ("line", np.array(lines)),
    }
    attrs = ms.provenance(info, results)
    attrs.update({"sweep": "design: line length x offset", "swept_lines": ",".join(map(str, swept)),
                  "on_failure": args.on_failure})
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _levels(v):
    """Contour levels: logarithmic if the values span more than a decade (they do: a taut line
    is stiffer than a slack one by 30 times), else linear."""
    lo, hi = np.nanmin(v), np.nanmax(v)
    if lo > 0 and hi / lo > 10:
        return np.geomspace(lo, hi, 16)
    return np.linspace(lo, hi, 16) if hi > lo else 8


def _norm(v):
    import matplotlib.colors

    lo, hi = np.nanmin(v), np.nanmax(v)
    return matplotlib.colors.LogNorm(lo, hi) if lo > 0 and hi / lo > 10 else None


def _colorbar(fig, mappable, ax, label, v):
    """A colour bar with round ticks (1, 2, 5 x 10^n on a log scale)."""
    bar = fig.colorbar(mappable, ax=ax, label=label)
    if _norm(v) is not None:
        lo, hi = np.nanmin(v), np.nanmax(v)
        ticks = [m * 10.0 ** e for e in range(int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi))) + 1)
                 for m in (1, 2, 5) if lo <= m * 10.0 ** e <= hi]
        bar.set_ticks(ticks, labels=[f"{t:g}" for t in ticks])
        bar.minorticks_off()
    return bar


def plot(ds, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    L = ds.length.values
    r = ds.offset.values
    K = ds.K11.values.T / 1e3
    T = ds.T_fair_max.values.T / 1e3
    feasible = ds.feasible.values.T.astype(bool)
    ok = ds.ok.values.T.astype(bool)
    limit = float(ds.tension_limit) / 1e3
    LL, RR = np.meshgrid(L, r)
    fig, axes = plt.subplots(1, 3, figsize=(17, 5.2), layout="constrained")
    fig.suptitle(f"Design sweep of {ds.attrs['fmu_model_name']}: lines {ds.attrs['swept_lines']} "
                 f"(msqs {ds.attrs['msqs_version']}, {ds.attrs['cases']} cases, "
                 f"{ds.attrs['failed']} failed, heading {float(ds.heading):g} deg)")

    def mark(ax):
        over = ok & ~feasible
        if over.any():
            ax.contourf(LL, RR, over.astype(float), levels=[0.5, 1.5], colors="none",
                        hatches=["//"])
            ax.plot([], [], " ", label=f"hatched: T_fair > {limit:.0f} kN")
        if (~ok).any():
            ax.plot(LL[~ok], RR[~ok], "x", color="red", ms=6, label="solve failed")
        ax.legend(loc="upper right", fontsize=8)
        ax.set_xlabel("unstretched line length L [m]")
        ax.set_ylabel("offset [m]")

    ax = axes[0]
    m = ax.contourf(LL, RR, K, levels=_levels(K), cmap="viridis", norm=_norm(K))
    ax.contour(LL, RR, K, levels=m.levels, colors="k", linewidths=0.3)
    _colorbar(fig, m, ax, "K11 [kN/m]", K)
    ax.set_title("surge stiffness K11", fontsize=10)
    mark(ax)

    ax = axes[1]
    m = ax.contourf(LL, RR, T, levels=_levels(T), cmap="magma", norm=_norm(T))
    if np.isfinite(T).any() and np.nanmin(T) < limit < np.nanmax(T):
        c = ax.contour(LL, RR, T, levels=[limit], colors="cyan", linewidths=2)
        ax.clabel(c, fmt=lambda v: f"limit {v:.0f} kN", fontsize=8)
    _colorbar(fig, m, ax, "largest fairlead tension [kN]", T)
    ax.set_title("largest fairlead tension", fontsize=10)
    mark(ax)

    ax = axes[2]
    at = int(np.argmin(np.abs(r - float(ds.design_offset))))
    ax.plot(L, T[at], "o-", color="C3", ms=3, label=f"largest T_fair at {r[at]:g} m")
    ax.axhline(limit, color="k", ls="--", lw=1, label=f"limit {limit:.0f} kN")
    bad = ~ds.design_feasible.values.astype(bool)
    for x in L[bad]:
        ax.axvspan(x - 0.5 * np.min(np.diff(L)) if len(L) > 1 else x - 0.5,
                   x + 0.5 * np.min(np.diff(L)) if len(L) > 1 else x + 0.5,
                   color="red", alpha=0.12, lw=0)
    if bad.any():
        ax.plot([], [], "s", color="red", alpha=0.3, label="infeasible design")
    ax.set_yscale("log")
    ax.set_xlabel("unstretched line length L [m]")
    ax.set_ylabel("largest fairlead tension [kN]")
    ax2 = ax.twinx()
    ax2.plot(L, K[at], "s-", color="C0", ms=3, label=f"K11 at {r[at]:g} m")
    ax2.set_ylabel("K11 [kN/m]", color="C0")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper right")
    ax.set_title(f"the designs at {r[at]:g} m offset", fontsize=10)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    args = parse(argv)
    fmu = args.fmu or ms.build_fmu(ms.REPO / "target" / "sweep" / "OC3Hywind_pose.fmu")
    info = ms.FmuInfo.read(fmu)
    if not set(ms.POSE_INPUTS) <= set(info.inputs):
        raise SystemExit(f"{fmu}: not an FMU with pose inputs (build it with --inputs pose)")
    swept = design_lines(args, info)
    outputs = tuple(f"line[{k}].T_fair" for k in info.lines()) + ("K[1,1]", "platform.Fx")
    progress = False if args.no_progress else None

    if args.tension_limit is None:  # the deck's own design at zero offset: one case, here
        base = ms.run(ms.Sweep(np.zeros((1, 6)), outputs), info, workers=0, progress=False)
        if not base.ok[0]:
            raise SystemExit(f"the deck's own design does not solve: {base.reason[0]}")
        limit = 2.0 * max(base[f"line[{k}].T_fair"][0] for k in info.lines())
        limit_source = "2 x the largest pretension of the deck's own lengths"
    else:
        limit, limit_source = args.tension_limit * 1e3, "--tension-limit"

    inputs, parameters = cases(args, swept)
    sweep = ms.Sweep(inputs, outputs, parameters=parameters,
                     parameter_names=tuple(f"line[{k}].L" for k in swept),
                     chunk_size=args.chunk_size, on_failure=args.on_failure)
    t0 = time.perf_counter()
    results = ms.run(sweep, info, workers=args.workers, scheduler=args.scheduler,
                     progress=progress)
    wall = time.perf_counter() - t0
    ds = dataset(args, info, results, inputs, swept, limit, limit_source)
    args.out.mkdir(parents=True, exist_ok=True)
    nc = args.out / "design_sweep.nc"
    ds.to_netcdf(nc, engine="netcdf4")
    png = args.out / "design_sweep.png"
    if not args.no_plot:
        plot(ds, png)

    n = len(sweep)
    feasible = ds.feasible.values.astype(bool)
    print(f"design sweep of {info.model_name} ({info.path.name}, GUID {info.guid}): lines "
          f"{swept}, {len(args.lengths)} lengths x {len(args.offsets)} offsets = {n} cases, "
          f"{results.failed} failed, {int((~feasible).sum())} infeasible "
          f"(limit {limit / 1e3:.1f} kN: {limit_source})")
    print(f"  {results.scheduler}, {results.chunks} chunks of <= {results.chunk_size}: "
          f"{results.seconds:.3f} s ({n / results.seconds:,.0f} cases/s" +
          (")" if results.scheduler == "serial" else f"; {wall:.1f} s with the cluster's start)"))
    for i, why, reason in results.failures()[:5]:
        print(f"  failed: L {parameters[i, 0]:g} m, offset {inputs[i, 0]:g}, {inputs[i, 1]:g} m: "
              f"{why}: {reason}")
    good = ds.length.values[ds.design_feasible.values.astype(bool)]
    print(f"  feasible designs to {float(ds.design_offset):g} m: " +
          (f"L {good.min():g} .. {good.max():g} m ({len(good)} of {len(args.lengths)})"
           if len(good) else "none"))
    print(f"  wrote {nc}" + ("" if args.no_plot else f" and {png}"))
    if args.json:
        rows = []
        T = ds.T_fair_max.values
        K = ds.K11.values
        for i, L in enumerate(args.lengths):
            for j, r in enumerate(args.offsets):
                good = bool(ds.ok.values[i, j])
                rows.append({"L_m": float(L), "offset_m": float(r),
                             "K11_N_per_m": float(K[i, j]) if good else None,
                             "T_fair_max_N": float(T[i, j]) if good else None,
                             "feasible": bool(feasible[i, j])})
        print(json.dumps({"cases": n, "failed": results.failed,
                          "infeasible": int((~feasible).sum()), "seconds": results.seconds,
                          "results": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
