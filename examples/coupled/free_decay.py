"""OC3-Hywind free decay with the msqs mooring FMU in a time-domain co-simulation.

    python examples/coupled/free_decay.py [--master fmpy|libcosim] [--quick] [--json]
                                          [--step H] [--coupling stiffness|explicit]

1. The static equilibrium q_eq of the platform (platform_model.py, platforms.md) on the msqs
   mooring, msqs's K_body there, and the linear eigen-analysis of the same model about q_eq.
2. Free decays from rest at q_eq plus a small offset of one DOF (surge 1 m, heave 0.5 m,
   pitch 1 deg, yaw 2 deg) in the chosen master; each frequency from the up-crossings of that
   DOF's time series about q_eq over whole periods (platform_model.zero_crossing_frequency).
3. Large-amplitude surge decays (5, 15, 30 m): the frequency of the first two periods against
   the amplitude, which a constant K cannot show.

Without --json: tables, and plots under target/coupled/ (decays and fairlead tensions,
frequency against amplitude, and the error against communication step of explicit and
stiffness coupling in this master: coupling_study.step_study on OC3 at 0.1, 0.5 and 2 s). With --json the last line of stdout is one JSON object:
frequencies_hz and eigen_hz (surge, heave, pitch, yaw), eigen_damped_hz, published_hz,
step_s, coupling, ordering, master, decays (per DOF: offset, duration, periods, time split),
large_amplitude, run_seconds. --quick: shorter records (2 to 3 whole periods each) and the 30 m amplitude only.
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

# DOF -> (index, offset from q_eq [m or rad], duration [s] full, duration --quick)
DECAYS = {  # --quick: 2 whole periods after the first up-crossing (3/4 of a period in)
    "surge": (0, 1.0, 1000.0, 400.0),
    "heave": (2, 0.5, 320.0, 120.0),
    "pitch": (4, math.radians(1.0), 320.0, 120.0),
    "yaw": (5, math.radians(2.0), 100.0, 30.0),
}
AMPLITUDES = (5.0, 15.0, 30.0)  # m, large-amplitude surge decay
AMPLITUDES_QUICK = (30.0,)


def decay_frequency(result, index, centre):
    frequency, crossings = pm.zero_crossing_frequency(result["t"], result["q"][:, index], centre)
    return frequency, max(len(crossings) - 1, 0)


def first_periods_frequency(result, index, centre, periods=2):
    return pm.first_periods_frequency(result["t"], result["q"][:, index], centre, periods)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--master", choices=("fmpy", "libcosim"), default="fmpy")
    parser.add_argument("--quick", action="store_true", help="shorter records, 2 amplitudes")
    parser.add_argument("--json", action="store_true", help="last line: one JSON object")
    parser.add_argument("--step", type=float, default=0.1, help="communication step [s]")
    parser.add_argument("--coupling", choices=("stiffness", "explicit"), default="stiffness")
    parser.add_argument("--drag", action="store_true", help="quadratic surge drag (large amplitudes)")
    args = parser.parse_args(argv)
    ordering = "jacobi" if args.master == "libcosim" else "gauss-seidel"
    started = time.perf_counter()

    system = study.System("oc3")
    q_eq = system.q_eq
    decays = {}
    records = {}
    for dof, (index, offset, full, quick) in DECAYS.items():
        q0 = q_eq.copy()
        q0[index] += offset
        duration = quick if args.quick else full
        result = system.run(args.master, q0, args.step, duration, args.coupling, ordering)
        frequency, periods = decay_frequency(result, index, q_eq[index])
        records[dof] = result
        decays[dof] = {
            "offset": offset, "offset_unit": "m" if index < 3 else "rad",
            "duration_s": duration, "steps": result["steps"], "periods": periods,
            "frequency_hz": frequency, "fmu_seconds": result["fmu_seconds"],
            "platform_seconds": result["platform_seconds"], "wall_seconds": result["wall_seconds"],
            "solver_failed": result["solver_failed"],
        }

    amplitudes = AMPLITUDES_QUICK if args.quick else AMPLITUDES
    large = []
    large_records = {}
    for amplitude in amplitudes:
        q0 = q_eq.copy()
        q0[0] += amplitude
        # a quarter period to the first crossing, then two periods (~2.25 x 123 s) and a margin
        result = system.run(args.master, q0, args.step, 320.0, args.coupling, ordering,
                            drag=args.drag)
        large_records[amplitude] = result
        large.append({"amplitude_m": amplitude,
                      "frequency_hz": first_periods_frequency(result, 0, q_eq[0]),
                      "eigen_at_offset_hz": system.surge_eigen_at(q0),
                      "periods": 2, "solver_failed": result["solver_failed"]})
    run_seconds = time.perf_counter() - started

    keys = ("surge", "heave", "pitch", "yaw")
    report = {
        "master": args.master, "ordering": ordering, "coupling": args.coupling,
        "step_s": args.step, "quick": args.quick, "drag": args.drag,
        "frequencies_hz": {k: decays[k]["frequency_hz"] for k in keys},
        "eigen_hz": {k: system.undamped_hz[k] for k in keys},
        "eigen_damped_hz": {k: system.damped_hz[k] for k in keys},
        "published_hz": {k: pm.PUBLISHED_HZ[k] for k in keys},
        "platforms_md_eigen_hz": {k: pm.PLATFORMS_MD_EIGEN_HZ[k] for k in keys},
        "equilibrium": {"pose": list(q_eq), "units": ["m", "m", "m", "rad", "rad", "rad"]},
        "k_body_at_rest": system.k_body.tolist(),
        "decays": decays, "large_amplitude": large,
        "steps": sum(d["steps"] for d in decays.values()),
        "run_seconds": run_seconds,
    }
    if args.json:
        print(json.dumps(report))
        return 0

    print(f"OC3-Hywind free decay, master {args.master} ({ordering}), {args.coupling} coupling, "
          f"step {args.step:g} s")
    print(f"static equilibrium: surge {q_eq[0]:.4f} m, heave {q_eq[2]:.4f} m, "
          f"pitch {math.degrees(q_eq[4]):.4f} deg; msqs K_body there: K11 {system.k_body[0, 0]:.1f} N/m, "
          f"K33 {system.k_body[2, 2]:.1f} N/m, K55 {system.k_body[4, 4]:.4e} N m/rad, "
          f"K66 {system.k_body[5, 5]:.4e} N m/rad, K15 {system.k_body[0, 4]:.4e} N/rad")
    print()
    print("| mode | published [Hz] | eigen, undamped [Hz] | eigen, damped [Hz] | time domain [Hz] "
          "| vs published | vs eigen (damped) | periods |")
    print("|---|---|---|---|---|---|---|---|")
    for k in keys:
        f = decays[k]["frequency_hz"]
        print(f"| {k} | {pm.PUBLISHED_HZ[k]:.4f} | {system.undamped_hz[k]:.5f} | "
              f"{system.damped_hz[k]:.5f} | {f:.5f} | {100 * (f / pm.PUBLISHED_HZ[k] - 1):+.2f} % | "
              f"{100 * (f / system.damped_hz[k] - 1):+.3f} % | {decays[k]['periods']} |")
    print()
    print("large-amplitude surge decay (first two periods):")
    print("| amplitude [m] | time domain [Hz] | vs eigen at rest | eigen with K_body at the "
          "released offset [Hz] |")
    print("|---|---|---|---|")
    for row in large:
        print(f"| {row['amplitude_m']:g} | {row['frequency_hz']:.5f} | "
              f"{100 * (row['frequency_hz'] / system.damped_hz['surge'] - 1):+.2f} % | "
              f"{row['eigen_at_offset_hz']:.5f} |")
    fmu_s = sum(d["fmu_seconds"] for d in decays.values())
    platform_s = sum(d["platform_seconds"] for d in decays.values())
    print(f"\ndecays: {report['steps']} steps, FMU {fmu_s:.2f} s, platform {platform_s:.2f} s; "
          f"whole run {run_seconds:.1f} s")
    plots = write_plots(records, large_records, q_eq, system, args)
    # error against step in this master (OC3, the mixed-offset decay of coupling_study.py)
    import coupling_study

    steps = (0.5, 2.0) if args.quick else (0.1, 0.5, 2.0)
    rows = coupling_study.step_study(system, steps, args.master, h_reference=0.05)
    print(f"\nerror against step, {args.master} (OC3, offset surge 2 m, heave 0.5 m, pitch 1 deg, "
          "yaw 2 deg, 250 s; reference: stiffness, Gauss-Seidel, 0.05 s; max |q - q_ref| / offset):")
    print("| h [s] | coupling | ordering | error | worst DOF |")
    print("|---|---|---|---|---|")
    for row in rows:
        error = "diverged" if row["diverged"] else f"{row['error']:.2e}"
        print(f"| {row['h_s']:g} | {row['coupling']} | {row['ordering']} | {error} | "
              f"{row['worst_dof']} |")
    plots.append(coupling_study.plot_errors(
        rows, fmus.TARGET / f"error_vs_step_{args.master}.png"))
    for path in plots:
        print(f"wrote {path}")
    return 0


def write_plots(records, large_records, q_eq, system, args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fmus.TARGET.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex="row")
    scale = {"surge": (1.0, "m"), "heave": (1.0, "m"), "pitch": (180 / math.pi, "deg"),
             "yaw": (180 / math.pi, "deg")}
    for row, (dof, result) in enumerate(records.items()):
        index = DECAYS[dof][0]
        factor, unit = scale[dof]
        axes[row, 0].plot(result["t"], (result["q"][:, index] - q_eq[index]) * factor)
        axes[row, 0].set_ylabel(f"{dof} - q_eq [{unit}]")
        for k, line in enumerate(result["lines"]):
            axes[row, 1].plot(result["t"], result["tensions"][:, k] / 1e3, label=f"line {line}")
        axes[row, 1].set_ylabel("T_fair [kN]")
        axes[row, 0].set_title(f"{dof} decay: {decays_label(result, index, q_eq)}", fontsize=9)
    axes[0, 1].legend(fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig.suptitle(f"OC3-Hywind free decay on the msqs mooring ({args.master}, {args.coupling} "
                 f"coupling, step {args.step:g} s)")
    fig.tight_layout()
    path = fmus.TARGET / f"free_decay_{args.master}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    paths.append(path)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for amplitude, result in large_records.items():
        axes[0].plot(result["t"], result["q"][:, 0] - q_eq[0], label=f"{amplitude:g} m")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("surge - q_eq [m]")
    axes[0].legend(fontsize=8)
    amplitudes = list(large_records)
    frequencies = [first_periods_frequency(large_records[a], 0, q_eq[0]) for a in amplitudes]
    axes[1].plot(amplitudes, frequencies, "o-", label="time domain (first two periods)")
    axes[1].axhline(system.damped_hz["surge"], color="k", ls="--",
                    label="linear eigen-analysis, K_body at rest")
    axes[1].plot(amplitudes, [system.surge_eigen_at(q_eq + np.array([a, 0, 0, 0, 0, 0]))
                              for a in amplitudes], "s:", color="0.5",
                 label="eigen-analysis, K_body at the released offset")
    axes[1].axhline(pm.PUBLISHED_HZ["surge"], color="g", ls=":", label="published (0.0080 Hz)")
    axes[1].set_xlabel("initial surge amplitude [m]")
    axes[1].set_ylabel("surge frequency [Hz]")
    axes[1].legend(fontsize=8)
    fig.suptitle("Large-amplitude surge decay: frequency against amplitude")
    fig.tight_layout()
    path = fmus.TARGET / f"surge_amplitude_{args.master}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    paths.append(path)
    return paths


def decays_label(result, index, q_eq):
    frequency, crossings = pm.zero_crossing_frequency(result["t"], result["q"][:, index], q_eq[index])
    return f"{frequency:.5f} Hz over {max(len(crossings) - 1, 0)} periods"


if __name__ == "__main__":
    status = main()
    if "libcosim_master" in sys.modules:
        sys.modules["libcosim_master"].exit_now(status)  # see its docstring
    sys.exit(status)
