"""Explicit (staggered) against stiffness coupling: error against communication step, the
stability limit of explicit coupling, and the run time of one simulated hour.

    python examples/coupled/coupling_study.py [--only steps|stability|speed] [--quick] [--json]

- steps: for OC3's catenary mooring and the generated taut wire mooring (OC3_taut_wire.dat:
  three 0.16 m lines at 45 deg, EA 4 GN, 2.1 MN pretension, its vertical pretension carried by
  extra buoyancy), a decay from a mixed offset (every DOF) at steps h, each coupling and
  ordering, against a reference run at h = 0.01 s (stiffness coupling, Gauss-Seidel). Error:
  the largest |q - q_ref| over the record at the run's own sample times, per DOF relative to its
  initial offset, the worst DOF. "diverged": the motion grew past 50 x the offset.
- stability: the spectral radius rho of the linearised one-step map of each scheme (study.py:
  mooring as F_eq - K_q dq, platform exact), the largest stable h (rho <= 1), and rho's growth
  time h / ln(rho) at the swept steps; time-domain runs either side of the limit in both masters.
- speed: one hour at h = 0.1 s (stiffness coupling) in fmpy and in libcosim, split into the FMU's
  and the platform's time. --quick: 10 minutes.
Prints markdown tables (docs/coupled.md holds a run) and, with --json, one JSON object last.
Plots: target/coupled/error_vs_step.png.
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402

import fmus  # noqa: E402
import platform_model as pm  # noqa: E402
import study  # noqa: E402

OFFSETS = {  # mixed initial offset from q_eq: surge, sway, heave [m], roll, pitch, yaw [rad]
    "oc3": np.array([2.0, 0.0, 0.5, 0.0, math.radians(1.0), math.radians(2.0)]),
    "taut": np.array([0.5, 0.0, 0.2, 0.0, math.radians(0.5), math.radians(1.0)]),
}
DURATION = {"oc3": 250.0, "taut": 60.0}  # s: two OC3 surge periods; 13 taut heave periods
STEPS = {"oc3": (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0), "taut": (0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0)}
STEPS_QUICK = {"oc3": (0.1, 1.0, 5.0), "taut": (0.05, 0.2, 1.0)}
H_REFERENCE = 0.01  # s
SCHEMES = (("explicit", "gauss-seidel"), ("stiffness", "gauss-seidel"),
           ("explicit", "jacobi"), ("stiffness", "jacobi"))


def relative_error(result, reference, h, offset, h_reference=H_REFERENCE):
    """max over the run's samples and DOFs of |q - q_ref| / offset (DOFs with an offset), and
    the DOF where it is."""
    stride = int(round(h / h_reference))
    n = min(len(result["q"]), (len(reference["q"]) - 1) // stride + 1)
    q_ref = reference["q"][::stride][:n]
    dofs = np.nonzero(offset > 0)[0]
    errors = np.max(np.abs(result["q"][:n, dofs] - q_ref[:, dofs]), axis=0) / offset[dofs]
    worst = int(np.argmax(errors))
    return float(errors[worst]), pm.DOF[dofs[worst]]


def step_study(system, steps, master="fmpy", h_reference=H_REFERENCE):
    """Errors against a stiffness Gauss-Seidel reference at h_reference (fmpy). master "fmpy":
    all four schemes; "libcosim": its two (Jacobi), run in libcosim."""
    offset = OFFSETS[system.deck]
    q0 = system.q_eq + offset
    duration = DURATION[system.deck]
    reference = system.run("fmpy", q0, h_reference, duration, "stiffness", "gauss-seidel")
    schemes = SCHEMES if master == "fmpy" else [s for s in SCHEMES if s[1] == "jacobi"]
    rows = []
    for h in steps:
        for coupling, ordering in schemes:
            result = system.run(master, q0, h, duration, coupling, ordering,
                                divergence=study.divergence_bound(offset))
            error, dof = ((math.inf, None) if result["diverged"] else
                          relative_error(result, reference, h, offset, h_reference))
            rows.append({"deck": system.deck, "master": master, "h_s": h, "coupling": coupling,
                         "ordering": ordering, "error": error, "worst_dof": dof,
                         "diverged": result["diverged"], "steps": result["steps"],
                         "spectral_radius": system.amplification(h, coupling, ordering)[1]})
    return rows


def growth_time(h, rho):
    """e-folding time [s] of the linearised map's growth (inf if it does not grow)."""
    return h / math.log(rho) if rho > 1.0 + 1e-15 else math.inf


CHECK_STEPS = {"taut": (0.1, 0.5, 2.0), "oc3": ()}  # plus 1.25 x OC3's explicit limits
CHECK_STEPS_QUICK = {"taut": (0.5,), "oc3": ()}


def stability_study(system, quick):
    limits = {f"{c}/{o}": system.stability_limit(c, o) for c, o in SCHEMES}
    offset = OFFSETS[system.deck]
    q0 = system.q_eq + offset
    steps = list((CHECK_STEPS_QUICK if quick else CHECK_STEPS)[system.deck])
    if system.deck == "oc3" and not quick:
        steps += [1.25 * limits["explicit/jacobi"], 1.25 * limits["explicit/gauss-seidel"]]
    checks = []
    for h in steps:
        # long enough for the fastest-growing explicit scheme to grow e^8 (120 s .. 4000 s)
        rho = max(system.amplification(h, "explicit", o)[1] for o in ("gauss-seidel", "jacobi"))
        duration = min(max(8 * growth_time(h, rho), 120.0), 4000.0)
        duration = h * math.ceil(duration / h)
        for coupling, ordering in SCHEMES:
            masters = ["fmpy"] + (["libcosim"] if ordering == "jacobi" and h >= 0.5 else [])
            for master in masters:
                result = system.run(master, q0, h, duration, coupling, ordering,
                                    divergence=study.divergence_bound(offset))
                deviation = np.abs(result["q"] - system.q_eq)
                dofs = offset > 0
                tail = deviation[-max(1, len(deviation) // 5):, dofs] / offset[dofs]
                checks.append({"deck": system.deck, "master": master, "coupling": coupling,
                               "ordering": ordering, "h_s": h, "duration_s": duration,
                               "diverged": bool(result["diverged"]),
                               "t_end_s": float(result.get("t_diverged", result["t"][-1])),
                               "last_fifth_over_offset": float(np.max(tail)),
                               "solver_failed": bool(result["solver_failed"]),
                               "spectral_radius": system.amplification(h, coupling, ordering)[1]})
    return limits, checks


def speed_study(quick):
    system = study.System("oc3")
    duration = 600.0 if quick else 3600.0
    q0 = system.q_eq + OFFSETS["oc3"]
    rows = []
    for master, ordering in (("fmpy", "gauss-seidel"), ("libcosim", "jacobi")):
        started = time.perf_counter()
        result = system.run(master, q0, 0.1, duration, "stiffness", ordering)
        rows.append({"master": master, "ordering": ordering, "simulated_s": duration,
                     "steps": result["steps"], "wall_s": time.perf_counter() - started,
                     "loop_s": result["wall_seconds"], "fmu_s": result["fmu_seconds"],
                     "platform_s": result["platform_seconds"]})
    return rows


def call_costs(steps=5000):
    """Per step [us]: fmpy's fmi2SetReal of the pose, fmi2DoStep (the warm solve after a small
    move), fmi2GetReal of the load + K + tensions (K is computed on its first read after a
    step), and of the load alone, on OC3."""
    import fmpy_master

    mooring = fmpy_master.MooringFMU(fmus.mooring_fmu("oc3"), instance_name="costs")
    fmu = mooring.fmu
    names = ("fmi2SetReal pose (6)", "fmi2DoStep", "fmi2GetReal load + K + T_fair (45)",
             "fmi2GetReal load only (6)")
    totals = dict.fromkeys(names, 0.0)
    for k in range(2 * steps):
        pose = [0.5 * math.sin(0.01 * k), 0.0, 0.0, 0.0, 0.0, 0.0]
        t0 = time.perf_counter()
        fmu.setReal(mooring.pose_refs, pose)
        t1 = time.perf_counter()
        fmu.doStep(currentCommunicationPoint=k * 0.1, communicationStepSize=0.1)
        t2 = time.perf_counter()
        if k < steps:
            fmu.getReal(mooring.load_refs + mooring.k_refs + mooring.tension_refs)
            totals[names[2]] += time.perf_counter() - t2
            totals[names[0]] += t1 - t0
            totals[names[1]] += t2 - t1
        else:
            fmu.getReal(mooring.load_refs)
            totals[names[3]] += time.perf_counter() - t2
    mooring.close()
    return {name: 1e6 * value / steps for name, value in totals.items()}


def plot_errors(rows, path=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    decks = sorted({r["deck"] for r in rows})
    fig, axes = plt.subplots(1, len(decks), figsize=(5.5 * len(decks), 4.2), squeeze=False)
    for ax, deck in zip(axes[0], decks):
        for coupling, ordering in SCHEMES:
            points = [r for r in rows if r["deck"] == deck and r["coupling"] == coupling
                      and r["ordering"] == ordering]
            if not points:
                continue
            hs = [r["h_s"] for r in points]
            errors = [min(r["error"], 1e3) for r in points]
            style = "-" if coupling == "stiffness" else "--"
            ax.loglog(hs, errors, style + "o", label=f"{coupling}, {ordering}")
            for r in points:
                if r["diverged"]:
                    ax.annotate("diverged", (r["h_s"], 1e3), fontsize=7, rotation=90)
        ax.set_xlabel("communication step h [s]")
        ax.set_ylabel("max |q - q_ref| / offset")
        ax.set_title({"oc3": "OC3 catenary mooring", "taut": "taut wire mooring (generated)"}[deck])
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fmus.TARGET.mkdir(parents=True, exist_ok=True)
    path = path or fmus.TARGET / "error_vs_step.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def finite(value):
    """JSON has no infinity: an infinite error (diverged) becomes null."""
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("steps", "stability", "speed"))
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    report = {"quick": args.quick}
    started = time.perf_counter()
    systems = {}
    if args.only in (None, "steps", "stability"):
        systems = {deck: study.System(deck) for deck in ("oc3", "taut")}
    if args.only in (None, "steps"):
        rows = []
        for deck, system in systems.items():
            rows += step_study(system, (STEPS_QUICK if args.quick else STEPS)[deck])
        report["steps"] = rows
        if not args.json:
            print(f"Error against step (reference: stiffness, Gauss-Seidel, h = {H_REFERENCE} s; "
                  "error = max |q - q_ref| / offset, worst DOF; rho: spectral radius of the "
                  "linearised one-step map)\n")
            print("| mooring | h [s] | explicit GS | stiffness GS | explicit Jacobi | "
                  "stiffness Jacobi | rho explicit GS | rho explicit Jacobi |")
            print("|---|---|---|---|---|---|---|---|")
            for deck in systems:
                for h in sorted({r["h_s"] for r in rows if r["deck"] == deck}):
                    cells = {(r["coupling"], r["ordering"]): r for r in rows
                             if r["deck"] == deck and r["h_s"] == h}
                    text = ["diverged" if cells[s]["diverged"] else
                            f"{cells[s]['error']:.2e} ({cells[s]['worst_dof']})" for s in SCHEMES]
                    print(f"| {deck} | {h:g} | " + " | ".join(text) +
                          f" | {cells[SCHEMES[0]]['spectral_radius']:.6f} | "
                          f"{cells[SCHEMES[2]]['spectral_radius']:.6f} |")
            print(f"\nwrote {plot_errors(rows)}\n")
    if args.only in (None, "stability"):
        report["stability"] = {}
        for deck, system in systems.items():
            limits, checks = stability_study(system, args.quick)
            report["stability"][deck] = {"limits_s": limits, "checks": checks,
                                         "damped_hz": system.damped_hz,
                                         "k_body_at_rest": system.k_body.tolist()}
            if not args.json:
                print(f"{deck}: largest stable step of the linearised map (rho <= 1): " +
                      ", ".join(f"{k} {'none up to 60 s' if v is None else f'{v:.4g} s'}"
                                for k, v in limits.items()))
                for h in (0.05, 0.1, 0.2, 0.5, 1.0, 2.0):
                    rho = system.amplification(h, "explicit", "gauss-seidel")[1]
                    rho_j = system.amplification(h, "explicit", "jacobi")[1]
                    rho_k = system.amplification(h, "stiffness", "gauss-seidel")[1]
                    print(f"  h {h:g} s: explicit GS rho {rho:.6f} (growth time "
                          f"{growth_time(h, rho):.4g} s), explicit Jacobi rho {rho_j:.6f} "
                          f"({growth_time(h, rho_j):.4g} s), stiffness rho {rho_k:.6f}")
                for c in checks:
                    state = (f"diverged at {c['t_end_s']:.0f} s" if c["diverged"] else
                             f"bounded, largest |q - q_eq| / offset in the last fifth "
                             f"{c['last_fifth_over_offset']:.3g}")
                    print(f"  time domain, {c['master']}: {c['coupling']} {c['ordering']}, h "
                          f"{c['h_s']:.4g} s, {c['duration_s']:.0f} s (rho {c['spectral_radius']:.6f}): "
                          f"{state}")
                print()
    if args.only in (None, "speed"):
        rows = speed_study(args.quick)
        report["speed"] = rows
        report["fmpy_call_us"] = call_costs()
        if not args.json:
            print("| master | simulated | steps | wall [s] | FMU [s] | platform [s] |")
            print("|---|---|---|---|---|---|")
            for r in rows:
                print(f"| {r['master']} ({r['ordering']}) | {r['simulated_s']:.0f} s | {r['steps']} | "
                      f"{r['loop_s']:.1f} | {r['fmu_s']:.1f} | {r['platform_s']:.1f} |")
            print("\nfmpy's calls to the msqs FMU, per step (OC3, 5000 steps each):")
            for name, value in report["fmpy_call_us"].items():
                print(f"  {name}: {value:.1f} us")
    report["run_seconds"] = time.perf_counter() - started
    if args.json:
        print(json.dumps(finite(report)))
    else:
        print(f"\nrun time {report['run_seconds']:.0f} s")
    return 0


if __name__ == "__main__":
    status = main()
    if "libcosim_master" in sys.modules:
        sys.modules["libcosim_master"].exit_now(status)  # see its docstring
    sys.exit(status)
