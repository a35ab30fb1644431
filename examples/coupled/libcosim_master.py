"""Master (b): OSP libcosim (libcosimpy) runs two FMUs, the platform (OC3HywindPlatform.fmu,
PythonFMU) and the msqs mooring, connected as OspSystemStructure.xml declares them: the pose from
the platform to the mooring, the load and K_body back.

libcosim's fixed-step algorithm steps every FMU from the values exchanged after the previous step
(Jacobi), so the load the platform steps with is the mooring's at the pose one step older; the
platform FMU is told so (loads_lag = 1) and linearises about that pose in stiffness coupling.
fmpy_master.simulate(..., ordering="jacobi") runs the same scheme, step for step.
"""

import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from libcosimpy.CosimEnums import CosimExecutionState, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

from libcosimpy.CosimObserver import CosimObserver

import fmus
import platform_model as pm

NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
NANOS = 1_000_000_000
STRUCTURE = fmus.HERE / "OspSystemStructure.xml"


def _initial_value(simulator, variable, kind, value):
    values = simulator.find(f"{{{NS}}}InitialValues")
    if values is None:
        values = ET.SubElement(simulator, f"{{{NS}}}InitialValues")
    for item in values.findall(f"{{{NS}}}InitialValue"):
        if item.get("variable") == variable:
            values.remove(item)
    item = ET.SubElement(values, f"{{{NS}}}InitialValue", variable=variable)
    ET.SubElement(item, f"{{{NS}}}{kind}", value=repr(value) if kind == "Real" else str(value))


def write_structure(directory, h, q0, coupling, deck="oc3", drag=False, extra_buoyancy=0.0):
    """A copy of OspSystemStructure.xml for one run (step h [s], start pose q0, coupling
    "explicit"/"stiffness", the deck's mooring FMU) in `directory`; returns its path."""
    ET.register_namespace("", NS)
    tree = ET.parse(STRUCTURE)
    root = tree.getroot()
    root.find(f"{{{NS}}}BaseStepSize").text = repr(float(h))
    sources = {"platform": fmus.platform_fmu(), "mooring": fmus.mooring_fmu(deck)}
    for simulator in root.iter(f"{{{NS}}}Simulator"):
        name = simulator.get("name")
        simulator.set("source", str(Path(sources[name]).resolve()))
        if name == "platform":
            for axis, value in zip(pm.POSE, q0):
                _initial_value(simulator, f"q0.{axis}", "Real", float(value))
            _initial_value(simulator, "coupling", "Integer", 0 if coupling == "explicit" else 1)
            _initial_value(simulator, "drag", "Boolean", "true" if drag else "false")
            _initial_value(simulator, "extra_buoyancy", "Real", float(extra_buoyancy))
        else:
            # The mooring starts at the same pose, so its first load is the one at q0.
            for axis, value in zip(pm.POSE, q0):
                _initial_value(simulator, f"platform.{axis}", "Real", float(value))
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "OspSystemStructure.xml"
    tree.write(path, xml_declaration=True, encoding="utf-8")
    return path


def simulate(q0, h, duration, coupling="stiffness", deck="oc3", drag=False, extra_buoyancy=0.0,
             run_name=None):
    """The coupled run in libcosim. Returns the same dict as fmpy_master.simulate: t, q [n x 6],
    tensions [n x lines] (fairlead, N), fmu/platform/wall seconds, diverged, solver_failed."""
    log_output_level(CosimLogLevel.WARNING)
    run_name = run_name or f"{deck}_{coupling}_h{h:g}"
    structure = write_structure(fmus.TARGET / "runs" / run_name, h, q0, coupling, deck, drag,
                                extra_buoyancy)
    execution = CosimExecution.from_osp_config_file(str(structure))
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    refs = {name: {v.name.decode(): v.reference for v in execution.slave_variables(i)}
            for name, i in index.items()}
    steps = int(round(duration / h))
    observer = CosimObserver.create_time_series(buffer_size=steps + 10)
    assert execution.add_observer(observer=observer)
    pose_refs = [refs["platform"][n] for n in pm.POSE]
    lines = sorted(int(n[5:n.index("]")]) for n in refs["mooring"]
                   if n.startswith("line[") and n.endswith("].T_fair"))
    tension_refs = [refs["mooring"][f"line[{k}].T_fair"] for k in lines]
    for ref in pose_refs:
        assert observer.start_time_series(index["platform"], ref, CosimVariableType.REAL)
    for ref in tension_refs:
        assert observer.start_time_series(index["mooring"], ref, CosimVariableType.REAL)
    last = CosimObserver.create_last_value()
    assert execution.add_observer(observer=last)
    wall = time.perf_counter()
    finished = execution.simulate_until(target_time=steps * int(round(h * NANOS)))
    wall = time.perf_counter() - wall
    status = execution.status()

    def series(slave, ref):
        # libcosim returns at most `steps` samples per call (here steps 0 .. steps - 1 from
        # step 0), so the last one is fetched on its own and the two are merged by step number.
        samples = {}
        for first in (0, steps):
            times, numbers, values = observer.time_series_real_samples(
                index[slave], ref, from_step=first, sample_count=steps + 1)
            samples.update({n: (t, v) for t, n, v in zip(times, numbers, values)})
        ordered = [samples[n] for n in sorted(samples)]
        return np.array([t for t, _ in ordered]) / NANOS, np.array([v for _, v in ordered])

    t, _ = series("platform", pose_refs[0])
    q = np.column_stack([series("platform", ref)[1] for ref in pose_refs])
    tensions = np.column_stack([series("mooring", ref)[1] for ref in tension_refs])
    platform_seconds = last.last_real_values(index["platform"], [refs["platform"]["step_seconds"]])[0]
    ok = last.last_boolean_values(index["mooring"], [refs["mooring"]["solver.ok"]])[0]
    diverged = not finished or not np.all(np.isfinite(q))
    return {"t": t, "q": q, "tensions": tensions, "lines": lines, "wall_seconds": wall,
            "platform_seconds": platform_seconds, "fmu_seconds": wall - platform_seconds,
            "diverged": diverged, "solver_failed": not ok, "steps": len(t) - 1,
            "state": CosimExecutionState(status.state).name, "structure": str(structure)}


def exit_now(status=0):
    """Leave the process without the interpreter's and the libraries' teardown.

    A process that ran libcosim executions with the PythonFMU platform has aborted after its
    last line, at interpreter exit ("corrupted double-linked list", SIGABRT, exit 134): in 5
    of 10 runs of free_decay.py --master libcosim on a heavily loaded machine, never before the
    output was complete, never under gdb, and not since in 11 runs; not root-caused. The
    scripts that use libcosim therefore flush and _exit once their output is written, so that
    their exit code is theirs."""
    import os
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


def main(argv=None):
    """One run, as JSON on stdout (for tests and scripts that keep libcosim in its own process):
    python examples/coupled/libcosim_master.py --deck oc3 --step 0.5 --duration 60
           --coupling stiffness --offset 2,0,0.5,0,0.01745,0.0349 [--from-equilibrium]"""
    import argparse
    import json
    import sys

    parser = argparse.ArgumentParser(description="one libcosim run of the coupled example")
    parser.add_argument("--deck", choices=sorted(fmus.DECKS), default="oc3")
    parser.add_argument("--step", type=float, required=True, help="communication step [s]")
    parser.add_argument("--duration", type=float, required=True, help="simulated time [s]")
    parser.add_argument("--coupling", choices=("explicit", "stiffness"), default="stiffness")
    parser.add_argument("--offset", default="0,0,0,0,0,0",
                        help="surge,sway,heave [m],roll,pitch,yaw [rad] from the static equilibrium")
    args = parser.parse_args(argv)
    import study

    system = study.System(args.deck)
    offset = np.array([float(v) for v in args.offset.split(",")])
    result = system.run("libcosim", system.q_eq + offset, args.step, args.duration, args.coupling,
                        "jacobi", divergence=study.divergence_bound(offset))
    out = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in result.items()}
    out["q_eq"] = system.q_eq.tolist()
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    exit_now(main())
