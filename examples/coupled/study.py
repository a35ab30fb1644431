"""What free_decay.py and coupling_study.py share: the system set-up (FMU, static equilibrium,
eigen-analysis with msqs's K_body there), one run in either master, and the linearised
amplification matrices of the coupling schemes."""

import numpy as np

import fmpy_master
import fmus
import platform_model as pm


def divergence_bound(offset, factor=50.0):
    """|q - q0| beyond which a run counts as diverged: factor x the offset of each DOF, and for
    DOFs without one, factor x the largest offset of its kind (translations, rotations)."""
    offset = np.abs(np.asarray(offset, float))
    bound = offset.copy()
    bound[:3][bound[:3] == 0] = offset[:3].max()
    bound[3:][bound[3:] == 0] = offset[3:].max()
    return factor * bound


class System:
    """A deck's mooring FMU with the OC3 platform: static equilibrium q_eq, K_body there, and the
    linear eigen-analysis about it (undamped: K v = w^2 M v as platforms.md; damped: with B)."""

    def __init__(self, deck="oc3"):
        self.deck = deck
        self.fmu = fmus.mooring_fmu(deck)
        self.extra_buoyancy = 0.0
        if deck != "oc3":
            # A taut mooring's vertical pretension is carried by extra buoyancy, so that the
            # pretension stays in the lines: the vertical load balances at q = 0.
            mooring = fmpy_master.MooringFMU(self.fmu, instance_name="pretension", tensions=False)
            load_at_zero = mooring.evaluate(np.zeros(6), stiffness=False)[0]
            mooring.close()
            self.extra_buoyancy = -load_at_zero[2] - pm.static_load()[2]
        self.platform = pm.Platform(extra_buoyancy=self.extra_buoyancy)
        self.q_eq, self.k_body, self.load_eq = fmpy_master.equilibrium(self.fmu, self.platform)
        self.k_q = pm.stiffness_in_q(self.k_body, self.q_eq)
        self.stiffness = self.platform.restoring + self.k_q
        self.undamped_hz, self.damped_hz = pm.eigen_analysis(
            self.platform.mass, self.platform.damping, self.stiffness)

    def surge_eigen_at(self, q):
        """The damped surge frequency [Hz] of the linear model with K_body at pose q."""
        mooring = fmpy_master.MooringFMU(self.fmu, instance_name="k_at_offset", tensions=False)
        _, k_body, _, ok = mooring.evaluate(q)
        mooring.close()
        assert ok
        stiffness = self.platform.restoring + pm.stiffness_in_q(k_body, q)
        return pm.eigen_analysis(self.platform.mass, self.platform.damping, stiffness)[1]["surge"]

    def run(self, master, q0, h, duration, coupling="stiffness", ordering="gauss-seidel",
            drag=False, divergence=None):
        if master == "libcosim":
            import libcosim_master  # libcosimpy only when asked for

            assert ordering == "jacobi", "libcosim's fixed-step algorithm is Jacobi"
            result = libcosim_master.simulate(q0, h, duration, coupling=coupling, deck=self.deck,
                                              drag=drag, extra_buoyancy=self.extra_buoyancy)
            if divergence is not None:
                # libcosim runs to the end: flag the same divergence fmpy_master stops at
                beyond = np.nonzero(np.any(~(np.abs(result["q"] - q0) <= divergence), axis=1))[0]
                if len(beyond):
                    result["diverged"] = True
                    result["t_diverged"] = float(result["t"][beyond[0]])
            return result
        return fmpy_master.simulate(self.fmu, q0, h, duration, coupling=coupling,
                                    ordering=ordering, drag=drag,
                                    extra_buoyancy=self.extra_buoyancy, divergence=divergence)

    def amplification(self, h, coupling, ordering):
        """The one-step map of the perturbation about q_eq with the mooring linearised
        (F = F_eq - K_q dq), and its spectral radius (> 1: the scheme diverges)."""
        n = 6
        select = np.hstack([np.eye(n), np.zeros((n, n))])
        if coupling == "stiffness":
            phi, _ = self.platform.discretisation(h, self.k_q)
            matrix = phi  # the linearised load cancels: the platform integrates C + K exactly
        else:
            phi, gamma = self.platform.discretisation(h)
            if ordering == "gauss-seidel":
                matrix = phi - gamma @ self.k_q @ select
            else:  # the load is one step older: the state carries q_k-1
                matrix = np.block([[phi, -gamma @ self.k_q], [select, np.zeros((n, n))]])
        return matrix, float(np.max(np.abs(np.linalg.eigvals(matrix))))

    def stability_limit(self, coupling, ordering, h_max=60.0):
        """The largest h [s] with spectral radius <= 1 (bisection above h = 1 ms), or None if
        stable up to h_max."""
        low, high = 0.001, None
        h = 0.002
        while h <= h_max:
            if self.amplification(h, coupling, ordering)[1] > 1.0 + 1e-12:
                high = h
                break
            low = h
            h *= 1.25
        if high is None:
            return None
        for _ in range(40):
            middle = 0.5 * (low + high)
            if self.amplification(middle, coupling, ordering)[1] > 1.0 + 1e-12:
                high = middle
            else:
                low = middle
        return low
