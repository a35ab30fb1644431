"""A 6-DOF rigid-body platform with linear hydrodynamics, for coupling to the msqs pose FMU.

    (M_RB + A_inf) q'' + B_lin q' + (C_hst + C_grav + C_add) q = F_0 + F_moor(q) + F_drag(q') + F_ext(t)

q = (surge, sway, heave, roll, pitch, yaw) [m, m, m, rad, rad, rad] of the reference point, on the
still-water line on the undisplaced centreline (the FMU's platform.reference, (0, 0, 0) for OC3).
All the numbers are OC3-Hywind's from ../shared/reference/platforms.md (each sourced there):
M_RB about (0, 0, 0) with the RNA overhang, WAMIT added mass at infinite frequency (as HydroDyn
uses it), OpenFAST's additional linear damping, the hydrostatic restoring (buoyancy and waterplane),
the gravity term of the whole system (-m g z_G) and the additional yaw spring C_add,66, added once.

F_0 is the constant part of buoyancy and weight: rho g V0 - m g up, and the moment of the weight
about the reference point (the RNA overhang x_G < 0 pitches the platform about 0.05 deg). The
mooring's own constant part (the weight of the hanging lines, about -1.6 MN in z) is in F_moor,
which is the FMU's platform.Fx .. platform.Mz.

Angles and the FMU's conventions (checked in tests/python/test_coupled.py):
- q's rotations are passed to the FMU as its Euler angles: platform.roll/pitch/yaw with
  R = Rz(yaw) Ry(pitch) Rx(roll) about the reference point.
- The FMU's moments are about the displaced reference point, in global axes. They are used as the
  generalised forces of q's rotations directly. That is exact to first order in the angles,
  which is all a linear hydrodynamic model is anyway (see SMALL_MOTION below).
- The FMU's K[i,j] (K_body) is -dF/dq with the rotations taken as small rotations about the
  global axes at the current pose, not as Euler-angle increments. The stiffness that matches
  q's coordinates is K_q = K_body J(q), J = diag(I3, T(roll, pitch, yaw)), where T maps Euler-angle
  rates to the angular velocity (omega = T (roll', pitch', yaw')'). At q = 0, T = I.

SMALL_MOTION: the hydrodynamics (constant added mass, linear damping, linear hydrostatics about
the upright position) are a small-motion linearisation: valid for rotations of a few degrees and
heave of a few metres. Surge and sway of tens of metres are fine for the hydrostatics of a spar
(the waterplane does not change with surge), which is why the large-amplitude surge decay is
meaningful: its nonlinearity is the mooring's. The radiation memory (B(omega)) is left out; the
optional quadratic drag (Morison, Cd = 0.6, surge only: B_quad,11 = 3.397e5 N/(m/s)^2) is the
viscous damping that matters at large amplitude.

The integrator is the exact zero-order-hold discretisation (matrix exponential) of the linear
platform over one communication step, with the load held as the coupling scheme gives it:
- explicit (staggered) coupling: F_moor held at its value at the start of the step;
- stiffness coupling: F_moor(q) ~ F_moor(q_k) - K_q (q - q_k) inside the step, with the FMU's K at
  q_k, so the mooring's linearised restoring is integrated implicitly with the platform.
Because the platform part is integrated exactly, any error against a small-step reference is the
coupling's (the hold and the linearisation), not the integrator's: that is what the error-against-
step study measures. It is also unconditionally stable for the platform alone (the exact flow of
a damped linear system), so instability can come only from the coupling.
"""

import math

import numpy as np

G = 9.80665  # m/s^2
RHO = 1025.0  # kg/m^3
DOF = ("surge", "sway", "heave", "roll", "pitch", "yaw")
POSE = ("x", "y", "z", "roll", "pitch", "yaw")  # the FMU's input names, platform.<name>
LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")  # the FMU's output names, platform.<name>

# --- OC3-Hywind, platforms.md -------------------------------------------------------------------
# M_RB about (0,0,0) [kg, kg m, kg m^2] (platforms.md "M_RB about (0,0,0)", computed there).
M_RB = np.array([
    [8.06544e6, 0, 0, 0, -6.29217e8, 0],
    [0, 8.06544e6, 0, 6.29217e8, 0, -1.41586e5],
    [0, 0, 8.06544e6, 0, 1.41586e5, 0],
    [0, 6.29217e8, 0, 6.80230e10, 0, 1.13836e7],
    [-6.29217e8, 0, 1.41586e5, 0, 6.80079e10, 0],
    [0, -1.41586e5, 0, 1.13836e7, 0, 1.89580e8],
])
SYSTEM_MASS = 8_065_437.8  # kg, platforms.md "system" (ED.sum 8,065,437.845)
SYSTEM_CG = np.array([-0.01755, 0.0, -78.0140])  # m, r_G of the whole system

# WAMIT added mass at omega = infinity (PER = 0) x rho [kg, kg m, kg m^2].
A_INF = np.zeros((6, 6))
A_INF[0, 0] = A_INF[1, 1] = 7.75911e6
A_INF[2, 2] = 2.41255e5
A_INF[3, 3] = A_INF[4, 4] = 3.79362e10
A_INF[0, 4] = A_INF[4, 0] = -4.83141e8
A_INF[1, 3] = A_INF[3, 1] = +4.83141e8

# Additional linear damping [N/(m/s), N m/(rad/s)]: HydroDyn AddBLin, OC3 report Eq. 4-10.
B_LIN = np.diag([1.0e5, 1.0e5, 1.3e5, 0.0, 0.0, 1.3e7])
# Quadratic surge drag from Morison strip theory, Cd = 0.6 [N/(m/s)^2] (derived in platforms.md).
B_QUAD_SURGE = 3.397e5

# Hydrostatics (buoyancy and waterplane, no gravity) [N/m, N m/rad].
C_HST = np.zeros((6, 6))
C_HST[2, 2] = 332_941.0
C_HST[3, 3] = C_HST[4, 4] = -4.99918e9
# Gravity of the whole system: -m g z_G with m z_G = -6.29217e8 kg m.
C_GRAV = np.zeros((6, 6))
C_GRAV[3, 3] = C_GRAV[4, 4] = 6.17051e9
# The additional yaw spring that replaces the crowfoot (HydroDyn AddCLin(6,6)), once.
C_ADD = np.zeros((6, 6))
C_ADD[5, 5] = 98_340_000.0

BUOYANCY = 80_708_100.0  # N, rho g V0 (OC3 report Eq. 4-2)

# Published full-system natural frequencies [Hz] (platforms.md) and that file's eigen-analysis.
PUBLISHED_HZ = {"surge": 0.0080, "sway": 0.0080, "heave": 0.0324, "roll": 0.0342,
                "pitch": 0.0343, "yaw": 0.1210}
PLATFORMS_MD_EIGEN_HZ = {"surge": 0.00812, "sway": 0.00812, "heave": 0.03243, "roll": 0.03430,
                         "pitch": 0.03431, "yaw": 0.12119}


def static_load():
    """F_0 [N, N m]: buoyancy minus the system's weight, and the weight's moment about (0,0,0)."""
    weight = SYSTEM_MASS * G
    x_g, y_g, _ = SYSTEM_CG
    # r_G x (0, 0, -m g) = (-m g y_G, m g x_G, 0)
    return np.array([0.0, 0.0, BUOYANCY - weight, -weight * y_g, weight * x_g, 0.0])


def euler_rate_matrix(roll, pitch, yaw):
    """T with omega = T (roll', pitch', yaw')' for R = Rz(yaw) Ry(pitch) Rx(roll), omega in
    global axes: omega = e_z yaw' + Rz(yaw) e_y pitch' + Rz(yaw) Ry(pitch) e_x roll'."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def stiffness_in_q(k_body, q):
    """The FMU's K_body (small global rotations) -> K_q = -dF/dq for q's Euler angles."""
    jacobian = np.eye(6)
    jacobian[3:, 3:] = euler_rate_matrix(*q[3:])
    return np.asarray(k_body) @ jacobian


PADE6 = (1.0, 1.0 / 2, 5.0 / 44, 1.0 / 66, 1.0 / 792, 1.0 / 15840, 1.0 / 665280)


def expm(a):
    """Matrix exponential: scaling and squaring with the [6/6] Pade approximant (Higham 2005:
    for a 1-norm <= 0.78 its backward error is below double precision's unit roundoff)."""
    norm = np.abs(a).sum(axis=0).max()
    squarings = max(0, int(math.ceil(math.log2(norm / 0.78)))) if norm > 0.78 else 0
    x = a / 2.0**squarings
    b = PADE6
    identity = np.eye(a.shape[0])
    x2 = x @ x
    x4 = x2 @ x2
    x6 = x2 @ x4
    u = x @ (b[5] * x4 + b[3] * x2 + b[1] * identity)
    v = b[6] * x6 + b[4] * x4 + b[2] * x2 + b[0] * identity
    result = np.linalg.solve(v - u, v + u)
    for _ in range(squarings):
        result = result @ result
    return result


class Platform:
    """The platform's matrices and state; step() advances it by one communication step."""

    def __init__(self, drag=False, extra_buoyancy=0.0, mass=None, damping=None, restoring=None):
        self.mass = (M_RB + A_INF) if mass is None else np.asarray(mass, float)
        self.damping = B_LIN.copy() if damping is None else np.asarray(damping, float)
        self.restoring = (C_HST + C_GRAV + C_ADD) if restoring is None else np.asarray(restoring, float)
        self.drag = drag
        # extra_buoyancy [N]: an upward load added to F_0, as if the hull displaced that much
        # more water with its mass unchanged: what a taut mooring's vertical pretension needs
        # (OC3's own margin is 6 kN). 0 for OC3's catenary mooring.
        self.f0 = static_load() + np.array([0.0, 0.0, extra_buoyancy, 0.0, 0.0, 0.0])
        self.mass_inverse = np.linalg.inv(self.mass)
        self.q = np.zeros(6)
        self.v = np.zeros(6)
        self._cache = {}

    def discretisation(self, h, k_q=None):
        """(Phi, Gamma) of x = (q, q') over h with the load held: x+ = Phi x + Gamma u.
        k_q (6x6) is added to the restoring (stiffness coupling)."""
        key = (h, None if k_q is None else k_q.tobytes())
        if key in self._cache:
            return self._cache[key]
        restoring = self.restoring if k_q is None else self.restoring + k_q
        n = 6
        augmented = np.zeros((3 * n, 3 * n))
        augmented[:n, n:2 * n] = np.eye(n)
        augmented[n:2 * n, :n] = -self.mass_inverse @ restoring
        augmented[n:2 * n, n:2 * n] = -self.mass_inverse @ self.damping
        augmented[n:2 * n, 2 * n:] = self.mass_inverse
        exponential = expm(augmented * h)
        result = (exponential[:2 * n, :2 * n], exponential[:2 * n, 2 * n:])
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[key] = result
        return result

    def drag_load(self):
        """Quadratic surge drag [N] at the current velocity (held over the step)."""
        load = np.zeros(6)
        if self.drag:
            load[0] = -B_QUAD_SURGE * self.v[0] * abs(self.v[0])
        return load

    def step(self, h, mooring_load, k_q=None, q_linearisation=None, external=None):
        """Advance by h [s]. mooring_load: F_moor at q_linearisation (default: the current q).
        explicit: k_q None, the load is held. stiffness: F(q) ~ mooring_load - k_q (q - q_lin)."""
        u = self.f0 + np.asarray(mooring_load, float) + self.drag_load()
        if external is not None:
            u = u + external
        if k_q is not None:
            q_lin = self.q if q_linearisation is None else q_linearisation
            u = u + k_q @ q_lin
        phi, gamma = self.discretisation(h, k_q)
        x = phi @ np.concatenate([self.q, self.v]) + gamma @ u
        self.q, self.v = x[:6].copy(), x[6:].copy()
        return self.q


def eigen_analysis(mass, damping, stiffness):
    """Natural frequencies [Hz] of the linear system, each mode named by its dominant DOF.
    undamped: K v = w^2 M v (as platforms.md); damped: the imaginary parts of the state-space
    eigenvalues with B (the frequency a decay oscillates at)."""
    values, vectors = np.linalg.eig(np.linalg.solve(mass, stiffness))
    undamped = {}
    scale = np.array([1, 1, 1, 100, 100, 100.0])  # 1 rad ~ 100 m at a spar's size, to name modes
    for value, vector in zip(values.real, vectors.T.real):
        dof = DOF[int(np.argmax(np.abs(vector) * scale))]
        undamped[dof] = math.sqrt(max(value, 0.0)) / (2 * math.pi)
    n = 6
    state = np.zeros((2 * n, 2 * n))
    state[:n, n:] = np.eye(n)
    state[n:, :n] = -np.linalg.solve(mass, stiffness)
    state[n:, n:] = -np.linalg.solve(mass, damping)
    values, vectors = np.linalg.eig(state)
    damped = {}
    for value, vector in zip(values, vectors.T):
        if value.imag <= 0:
            continue
        dof = DOF[int(np.argmax(np.abs(vector[:n]) * scale))]
        damped[dof] = value.imag / (2 * math.pi)
    return undamped, damped


def zero_crossing_frequency(times, signal, centre):
    """Frequency [Hz] from the up-crossings of signal - centre (centre: the static equilibrium
    the decay oscillates about), counted over whole periods: (number of periods) / (time from the
    first to the last up-crossing), each crossing time interpolated linearly between samples.
    Returns (frequency, crossing times)."""
    times = np.asarray(times, float)
    x = np.asarray(signal, float) - centre
    below = x[:-1] < 0.0
    above = x[1:] >= 0.0
    index = np.nonzero(below & above)[0]
    crossings = times[index] - x[index] * (times[index + 1] - times[index]) / (x[index + 1] - x[index])
    if len(crossings) < 2:
        return float("nan"), crossings
    return (len(crossings) - 1) / (crossings[-1] - crossings[0]), crossings


def first_periods_frequency(times, signal, centre, periods=2):
    """Frequency [Hz] of the first `periods` whole periods of a decay released from an offset:
    the time of 2 * periods half-periods between the first and the (2 periods + 1)-th crossing
    of the centre, either direction (interpolated linearly). NaN if the record is too short."""
    times = np.asarray(times, float)
    x = np.asarray(signal, float) - centre
    index = np.nonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0)[0]
    crossings = times[index] - x[index] * (times[index + 1] - times[index]) / (x[index + 1] - x[index])
    if len(crossings) < 2 * periods + 1:
        return float("nan")
    return periods / (crossings[2 * periods] - crossings[0])
