"""The OC3-Hywind platform (platform_model.py) as an FMI 2.0 co-simulation FMU, built with
PythonFMU (`pythonfmu build -f OC3HywindPlatform.py platform_model.py`; libcosim_master.py does
it). The FMU runs this class in the master's Python (the binary loads libpython), so numpy must
be importable there: the project's .venv.

Variables (SI units):
- parameters: q0.x .. q0.yaw, the pose at t = 0 [m, rad] (released from rest);
  coupling (Integer): 0 explicit (the mooring load held over the step), 1 stiffness
  (F(q) ~ F - K_q (q - q_lin) inside the step, K from the inputs K[i,j]);
  loads_lag (Integer): how many communication steps old the pose is that the load inputs were
  computed at. 1 for libcosim's fixed-step (Jacobi) algorithm: the loads read after a step are
  the mooring's at the pose it was given before that step. 0 for a Gauss-Seidel master.
  drag (Boolean): quadratic surge drag; extra_buoyancy [N]: an upward load that carries a taut
  mooring's vertical pretension (platform_model.Platform), 0 for OC3;
- inputs: Fx, Fy, Fz [N], Mx, My, Mz [N m]: the mooring load on the platform, moments about the
  displaced reference point (connect msqs's platform.Fx .. platform.Mz); K[i,j]: the msqs
  K_body (connect msqs's K[i,j]; unused with coupling 0);
- outputs: x, y, z [m], roll, pitch, yaw [rad]: the pose of the reference point (connect to
  msqs's platform.x .. platform.yaw); vx .. vyaw its rates; step_seconds: the wall time spent
  in this FMU's do_step so far [s] (the platform's share of the run time).
"""

import time

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

import platform_model as pm


class OC3HywindPlatform(Fmi2Slave):
    author = "msqs examples/coupled"
    description = ("OC3-Hywind spar, 6-DOF rigid body with linear hydrodynamics "
                   "(platforms.md), for the msqs mooring FMU")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.q0 = [0.0] * 6
        self.coupling = 1
        self.loads_lag = 1
        self.drag = False
        self.extra_buoyancy = 0.0
        self.load = np.zeros(6)
        self.k_body = np.zeros((6, 6))
        self.platform = None
        self.history = []
        self.step_seconds = 0.0
        for i, name in enumerate(pm.POSE):
            unit = "m" if i < 3 else "rad"
            self.register_variable(Real(
                f"q0.{name}", causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed, description=f"initial {name} [{unit}]",
                getter=lambda i=i: self.q0[i], setter=lambda v, i=i: self._set_q0(i, v)))
        self.register_variable(Integer(
            "coupling", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            description="0 explicit (load held), 1 stiffness (F - K dq inside the step)"))
        self.register_variable(Integer(
            "loads_lag", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            description="steps the load inputs lag the pose output (1: Jacobi master, e.g. libcosim)"))
        self.register_variable(Boolean(
            "drag", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            description="quadratic surge drag (Morison, Cd 0.6)"))
        self.register_variable(Real(
            "extra_buoyancy", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            description="upward load carrying a taut mooring's vertical pretension [N]"))
        for i, name in enumerate(pm.LOADS):
            unit = "N" if i < 3 else "N.m"
            self.register_variable(Real(
                name, causality=Fmi2Causality.input,
                description=f"mooring load {name} [{unit}], moments about the displaced reference point",
                getter=lambda i=i: self.load[i], setter=lambda v, i=i: self._set_load(i, v)))
        for i in range(6):
            for j in range(6):
                self.register_variable(Real(
                    f"K[{i + 1},{j + 1}]", causality=Fmi2Causality.input,
                    description="mooring K_body = -dF/dq (small global rotations)",
                    getter=lambda i=i, j=j: self.k_body[i, j],
                    setter=lambda v, i=i, j=j: self._set_k(i, j, v)))
        for i, name in enumerate(pm.POSE):
            unit = "m" if i < 3 else "rad"
            self.register_variable(Real(
                name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                description=f"platform {name} of the reference point [{unit}]",
                getter=lambda i=i: self._pose()[i]))
            self.register_variable(Real(
                f"v{name}", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                description=f"rate of {name} [{unit}/s]",
                getter=lambda i=i: 0.0 if self.platform is None else self.platform.v[i]))
        self.register_variable(Real(
            "step_seconds", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
            description="wall time spent in do_step so far [s]"))

    def _set_q0(self, i, value):
        self.q0[i] = float(value)

    def _set_load(self, i, value):
        self.load[i] = float(value)

    def _set_k(self, i, j, value):
        self.k_body[i, j] = float(value)

    def _pose(self):
        return self.q0 if self.platform is None else self.platform.q

    def exit_initialization_mode(self):
        self.platform = pm.Platform(drag=bool(self.drag), extra_buoyancy=float(self.extra_buoyancy))
        self.platform.q = np.array(self.q0, float)
        self.platform.v = np.zeros(6)

    def do_step(self, current_time, step_size):
        start = time.perf_counter()
        if self.platform is None:
            self.exit_initialization_mode()
        self.history.append(self.platform.q.copy())
        del self.history[:-(int(self.loads_lag) + 1)]
        q_lin = self.history[0]  # the pose the load inputs belong to
        if int(self.coupling) == 0:
            self.platform.step(step_size, self.load)
        else:
            self.platform.step(step_size, self.load, pm.stiffness_in_q(self.k_body, q_lin), q_lin)
        self.step_seconds += time.perf_counter() - start
        return bool(np.all(np.isfinite(self.platform.q)))
