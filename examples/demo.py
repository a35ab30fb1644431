"""Drive the OC3-Hywind mooring FMU (pose inputs) in fmpy through a surge ramp.

    python examples/demo.py OC3Hywind.fmu [PLOT.png]

The platform surges from 0 to 20 m over 20 s (a linear ramp; the mooring is quasi-static, so
each communication point is an equilibrium at that offset). Prints the fairlead tension of
every line and the platform's surge load every 2 s, and plots them (matplotlib, if present).
"""
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu


def add_zero_inputs(signals, names):
    """The table with more input columns, all zero."""
    dtype = signals.dtype.descr + [(n, np.float64) for n in names]
    out = np.zeros(signals.shape, dtype=dtype)
    for n in signals.dtype.names:
        out[n] = signals[n]
    return out


def main(fmu, plot=None):
    md = read_model_description(fmu)
    names = [v.name for v in md.modelVariables]
    lines = sorted(int(n[5:n.index("]")]) for n in names if n.endswith("].T_fair"))
    tensions = [f"line[{k}].T_fair" for k in lines]

    # Surge ramp: platform.x = t m for 0 <= t <= 20 s, the other pose inputs held at 0.
    # fmpy sets the inputs at the start of each communication step and records the outputs
    # after it, so a row at time t shows the inputs set at t - dt: the table leads by dt
    # (from the event at t = 0 on; the initial row, before any step, shows x = 0).
    dt = 0.5
    signals = np.array(
        [(0.0, 0.0, 0.0), (0.0, dt, 0.0), (20.0 - dt, 20.0, 0.0)],
        dtype=[("time", np.float64), ("platform.x", np.float64), ("platform.y", np.float64)],
    )
    signals = add_zero_inputs(signals, ["platform.z", "platform.roll", "platform.pitch", "platform.yaw"])
    result = simulate_fmu(
        fmu,
        start_time=0.0,
        stop_time=20.0,
        output_interval=dt,
        input=signals,
        output=["platform.x", *tensions, "platform.Fx", "K[1,1]"],
    )

    header = f"{'t [s]':>6} {'surge [m]':>10}" + "".join(f"{f'T_fair {k} [kN]':>16}" for k in lines)
    header += f"{'Fx [kN]':>12}{'K11 [kN/m]':>12}"
    print(f"OC3-Hywind mooring, {len(lines)} lines: fairlead tensions during a 0 -> 20 m surge ramp")
    print(header)
    print("-" * len(header))
    for row in result:
        if abs(row["time"] / 2.0 - round(row["time"] / 2.0)) > 1e-9:
            continue  # every 2 s
        text = f"{row['time']:6.1f} {row['platform.x']:10.2f}"
        text += "".join(f"{row[t] / 1e3:16.1f}" for t in tensions)
        text += f"{row['platform.Fx'] / 1e3:12.1f}{row['K[1,1]'] / 1e3:12.2f}"
        print(text)

    if plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no plot")
            return
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
        for i, (k, t) in enumerate(zip(lines, tensions)):  # dashes: symmetric lines coincide
            ax1.plot(result["platform.x"], result[t] / 1e3, ["-", "--", ":"][i % 3], label=f"line {k}")
        ax1.set_ylabel("fairlead tension [kN]")
        ax1.set_title("OC3-Hywind mooring (msqs FMU in fmpy): surge ramp 0 -> 20 m")
        ax1.legend()
        ax1.grid(True)
        ax2.plot(result["platform.x"], -result["platform.Fx"] / 1e3, color="k")
        ax2.set_xlabel("platform surge [m]")
        ax2.set_ylabel("restoring force -Fx [kN]")
        ax2.grid(True)
        fig.tight_layout()
        fig.savefig(plot, dpi=110)
        print(f"plot: {plot}")


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    main(*sys.argv[1:])
