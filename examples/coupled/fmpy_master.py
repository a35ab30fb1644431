"""Master (a): an fmpy-scripted loop. The msqs pose FMU through fmpy's FMU2Slave, the platform
(platform_model.py) integrated in Python.

Orderings of one communication step t_k -> t_k+1 = t_k + h:
- "gauss-seidel" (the default here, a scripted loop can do it): the platform steps with the
  mooring load at its current pose q_k, then the FMU gets q_k+1 (fmi2SetReal, fmi2DoStep) and its
  load and K at q_k+1 are read for the next step.
- "jacobi" (what libcosim's fixed-step algorithm does): both step at once from the values
  exchanged after the previous step, so the platform steps with the load at q_k-1 (one step
  older). Running it here too makes fmpy and libcosim comparable step for step.

Coupling: "explicit" (the load held over the step) or "stiffness" (F(q) ~ F(q_lin) - K_q (q - q_lin)
inside the step, K_q from the FMU's K[i,j] outputs at q_lin, mapped to q's Euler angles).
"""

import shutil
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import platform_model as pm

K_NAMES = [f"K[{i},{j}]" for i in range(1, 7) for j in range(1, 7)]


class MooringFMU:
    """The msqs pose FMU, instantiated and initialised; evaluate(q) sets the pose, steps and
    reads the mooring load [N, N m] and K_body [N/m .. N m/rad]."""

    def __init__(self, path, instance_name="mooring", start_values=None, tensions=True,
                 unzip_directory=None):
        description = read_model_description(str(path))
        self.references = {v.name: v.valueReference for v in description.modelVariables}
        # an FMU extracted here is removed again by close()
        self.extracted = unzip_directory is None
        self.directory = unzip_directory or extract(str(path))
        self.fmu = FMU2Slave(guid=description.guid, unzipDirectory=self.directory,
                             modelIdentifier=description.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in (start_values or {}).items():
            if isinstance(value, int) and not isinstance(value, bool):
                self.fmu.setInteger([self.references[name]], [value])
            else:
                self.fmu.setReal([self.references[name]], [float(value)])
        self.fmu.exitInitializationMode()
        self.lines = sorted(int(n[5:n.index("]")]) for n in self.references
                            if n.startswith("line[") and n.endswith("].T_fair"))
        self.pose_refs = [self.references[f"platform.{n}"] for n in pm.POSE]
        self.load_refs = [self.references[f"platform.{n}"] for n in pm.LOADS]
        self.k_refs = [self.references[n] for n in K_NAMES]
        self.tension_refs = ([self.references[f"line[{k}].T_fair"] for k in self.lines]
                             if tensions else [])
        self.ok_ref = self.references["solver.ok"]
        self.seconds = 0.0  # time spent in FMU calls [s]

    def evaluate(self, q, t=None, h=None, stiffness=True):
        """Set pose q; fmi2DoStep(t, h) if given (else the read itself solves); read the
        outputs. Returns (load[6], K_body[6x6] or None, tensions [N], solver.ok)."""
        start = time.perf_counter()
        self.fmu.setReal(self.pose_refs, [float(v) for v in q])
        if t is not None:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        values = self.fmu.getReal(self.load_refs + (self.k_refs if stiffness else [])
                                  + self.tension_refs)
        ok = self.fmu.getBoolean([self.ok_ref])[0]
        self.seconds += time.perf_counter() - start
        load = np.array(values[:6])
        k_body = np.array(values[6:42]).reshape(6, 6) if stiffness else None
        tensions = values[42 if stiffness else 6:]
        return load, k_body, tensions, ok

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        if self.extracted:
            shutil.rmtree(self.directory, ignore_errors=True)


def equilibrium(fmu_path, platform=None, tolerance=1e-9):
    """The static equilibrium q_eq [m, rad] of the platform on the mooring, C q = F_0 + F_moor(q)
    (Newton with C + K_q), and the FMU's K_body and load there."""
    platform = platform or pm.Platform()
    mooring = MooringFMU(fmu_path, instance_name="equilibrium", tensions=False)
    q = np.zeros(6)
    for _ in range(30):
        load, k_body, _, ok = mooring.evaluate(q)
        assert ok, f"msqs could not solve the pose {q}"
        residual = platform.restoring @ q - platform.f0 - load
        k_q = pm.stiffness_in_q(k_body, q)
        dq = np.linalg.solve(platform.restoring + k_q, -residual)
        q = q + dq
        if np.all(np.abs(dq) < tolerance * np.array([1, 1, 1, 1e-2, 1e-2, 1e-2])):
            break
    load, k_body, _, _ = mooring.evaluate(q)
    mooring.close()
    return q, k_body, load


def simulate(fmu_path, q0, h, duration, coupling="stiffness", ordering="gauss-seidel",
             drag=False, extra_buoyancy=0.0, start_values=None, platform=None, divergence=None,
             unzip_directory=None):
    """Free motion from rest at pose q0 for `duration` s at communication step h.
    Returns a dict: t [s], q [n x 6], tensions [n x lines] (fairlead, N), and the times spent
    in the FMU and the platform [s]. divergence: stop when |q - q0| exceeds it (a 6-vector),
    recorded as "diverged"."""
    platform = platform or pm.Platform(drag=drag, extra_buoyancy=extra_buoyancy)
    mooring = MooringFMU(fmu_path, start_values=start_values, unzip_directory=unzip_directory)
    steps = int(round(duration / h))
    platform.q = np.array(q0, float)
    platform.v = np.zeros(6)
    load, k_body, tensions, ok = mooring.evaluate(platform.q)  # the load at q_0 (initialisation)
    times = [0.0]
    poses = [platform.q.copy()]
    tension_rows = [tensions]
    lin_pose = platform.q.copy()  # the pose the load and K belong to
    platform_seconds = 0.0
    diverged = False
    failed = False
    wall = time.perf_counter()
    for k in range(steps):
        t = k * h
        start = time.perf_counter()
        q_start = platform.q.copy()
        if coupling == "explicit":
            platform.step(h, load)
        else:
            platform.step(h, load, pm.stiffness_in_q(k_body, lin_pose), lin_pose)
        platform_seconds += time.perf_counter() - start
        if ordering == "gauss-seidel":
            pose_for_fmu = platform.q
        else:  # jacobi: the FMU stepped from the same exchange, at the pose before this step
            pose_for_fmu = q_start
        load, k_body, tensions, ok = mooring.evaluate(pose_for_fmu, t, h,
                                                      stiffness=coupling == "stiffness")
        lin_pose = pose_for_fmu.copy()
        failed = failed or not ok
        times.append((k + 1) * h)
        poses.append(platform.q.copy())
        tension_rows.append(tensions)
        if divergence is not None and np.any(np.abs(platform.q - q0) > divergence):
            diverged = True
            break
        if not np.all(np.isfinite(platform.q)):
            diverged = True
            break
    wall = time.perf_counter() - wall
    mooring.close()
    return {"t": np.array(times), "q": np.array(poses), "tensions": np.array(tension_rows),
            "lines": mooring.lines, "fmu_seconds": mooring.seconds,
            "platform_seconds": platform_seconds, "wall_seconds": wall, "diverged": diverged,
            "solver_failed": failed, "steps": len(times) - 1}
