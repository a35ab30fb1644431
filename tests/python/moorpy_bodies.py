"""MoorPy 1.3.0 side of the multi-body check (tests/python/test_moorpy_bodies.py; issue 14).

Reads a MAP++-format msqs deck with a BODIES section (the subset the check needs: one or more
line types, Fix and Vessel nodes, no Connect nodes, no ``repeat``) and builds the same system in
MoorPy: one coupled Body (type -1) per deck body, with its reference point as the Body's
position, a fixed Point (type 1) per Fix node, a Point attached to its Body per Vessel node, and
a Line per element (end A = NodeAnch, end B = NodeFair). MoorPy's conventions, with references
to its source, are in the test's docstring.

Also a standalone report: ``python tests/python/moorpy_bodies.py [DECK]`` prints MoorPy's body
loads and coupled stiffness at rest and at the test's offset, the timings, and how MoorPy's
analytic stiffness compares with central differences of its own loads.
"""
import math
import re
import time
from pathlib import Path

import numpy as np

DEPTH = 320.0
RHO = 1025.0
G = 9.80665
# The catenary tolerance passed to MoorPy's line solves: Catenary.catenary's `Tol`, the absolute
# error [m] of the end-to-end span (XF, ZF) reproduced by the iterated (HF, VF). MoorPy's
# defaults are 1e-4 m (Line.staticSolve) and 0.01 * 0.05 = 5e-4 m (System.solveEquilibrium's
# lineTol = 0.01 * tol). 1e-9 m is ~1e-12 of the spans; it costs one or two Newton steps more.
LINE_TOL = 1e-9


# ------------------------------------------------------------------ deck (MAP++ format subset)

def _sections(text):
    """{section title: [rows of tokens]} (comments, units rows and the header row kept out of
    the data: the header row is returned under the key (title, 'header'))."""
    out = {}
    current = None
    for raw in text.splitlines():
        s = raw.strip()
        m = re.match(r"^-+\s*([A-Z][A-Z ]*[A-Z])\s*-*$", s)
        if m:
            current = m.group(1)
            out[current] = []
            continue
        if not s or s.startswith("!") or s.startswith("--") or s.startswith("("):
            continue
        if current is None:
            raise ValueError(f"data before the first section: {raw!r}")
        out[current].append(s.split())
    return out


def read_deck(path, depth=DEPTH):
    """The deck as plain data: line types {name: (diam, mass per length, EA)}, nodes
    [(kind, xyz)] (node k is nodes[k-1]; `depth` in Z is -depth), elements [(type, L, anchor,
    fairlead)] (1-based node numbers), bodies [(id, reference xyz, [node numbers])]."""
    sec = _sections(Path(path).read_text())
    if any(row[0].lower() == "repeat" for row in sec.get("SOLVER OPTIONS", [])):
        raise ValueError("`repeat` is not handled here: write the copies out")
    types = {}
    for row in sec["LINE DICTIONARY"][1:]:
        types[row[0]] = (float(row[1]), float(row[2]), float(row[3]))
    nodes = []
    for i, row in enumerate(sec["NODE PROPERTIES"][1:]):
        if int(row[0]) != i + 1:
            raise ValueError(f"node {row[0]} out of order")
        kind = row[1].lower()
        if kind not in ("fix", "vessel"):
            raise ValueError(f"node {row[0]}: only Fix and Vessel nodes are handled here")
        z = -depth if row[4].lower() == "depth" else float(row[4])
        nodes.append((kind, np.array([float(row[2]), float(row[3]), z])))
    elements = []
    for row in sec["LINE PROPERTIES"][1:]:
        elements.append((row[1], float(row[2]), int(row[3]), int(row[4])))
    bodies = []
    for row in sec["BODIES"][1:]:
        bid = int(row[0]) if row[0].isdigit() else row[0]
        bodies.append((bid, np.array([float(v) for v in row[1:4]]), [int(v) for v in row[4:]]))
    return dict(types=types, nodes=nodes, elements=elements, bodies=bodies)


# ------------------------------------------------------------------ the MoorPy system

def build_system(deck, depth=DEPTH, rho=RHO, g=G):
    """The MoorPy System of the deck at zero pose, its coupled Bodies in deck order."""
    import moorpy as mp

    ms = mp.System(depth=depth, rho=rho, g=g)
    for bid, ref, _ in deck["bodies"]:
        ms.addBody(-1, np.r_[ref, 0.0, 0.0, 0.0])           # type -1: coupled (moved by us)
    point_of = {}
    for bi, (bid, ref, members) in enumerate(deck["bodies"]):
        for k in members:
            kind, p = deck["nodes"][k - 1]
            # r relative to the body's reference point, in the body frame (zero pose: global)
            point_of[k] = ms.addPoint(1, p - ref, body=bi + 1).number
    for k, (kind, p) in enumerate(deck["nodes"], start=1):
        if kind == "fix":
            point_of[k] = ms.addPoint(1, p).number              # type 1: fixed (anchor)
        elif k not in point_of:
            raise ValueError(f"Vessel node {k} is in no body")
    for tname, L, a, b in deck["elements"]:
        d, m, EA = deck["types"][tname]
        line_type = dict(name=tname, d_vol=d, m=m, EA=EA, w=(m - math.pi / 4 * d * d * rho) * g)
        ms.addLine(L, line_type, nSegs=20, pointA=point_of[a], pointB=point_of[b])
    ms.initialize()
    return ms


def r6_of(deck, poses):
    """MoorPy Body.r6 per body for msqs poses {body id: (x, y, z, roll, pitch, yaw [deg])}:
    the displaced reference point ref + t and the Euler angles in radians (the same
    R = Rz(yaw) Ry(pitch) Rx(roll) in both)."""
    out = []
    for bid, ref, _ in deck["bodies"]:
        p = np.asarray(poses.get(bid, (0,) * 6), dtype=float)
        out.append(np.r_[ref + p[:3], np.radians(p[3:])])
    return out


def solve(ms, r6s, line_tol=LINE_TOL):
    """Places the coupled bodies and solves every line (no free DOFs: solveEquilibrium only
    re-solves the lines, with lineTol = 0.01 * tol). Returns the (M, 6) body loads: the lines'
    force and moment on each body, global axes, about its displaced reference point."""
    ms.setPositions(np.concatenate(r6s), DOFtype="coupled")
    ms.solveEquilibrium(tol=100.0 * line_tol)
    return np.array([b.getForces(lines_only=True) for b in ms.bodyList])


def stiffness_analytic(ms, raw=False):
    """MoorPy's analytic coupled stiffness (6M x 6M, K = -dF/dq, q = translation and small
    rotations about the global axes per body) at the current solution: getCoupledStiffnessA,
    with its cross-body rotation-rotation blocks transposed back (raw=True: as MoorPy returns
    it). MoorPy 1.3.0 writes the moment on body 1 from a rotation of body 2 through a line
    joining them as H2 KB H1^T (system.py:3034-3035); it is H1^T KB H2 (M1 = r1 x F1,
    dF1 = -KB (dt2 + dtheta2 x r2); getH(r) v = v x r, helpers.py:127-146), the transpose for
    the symmetric KB of a line, and central differences of MoorPy's own loads agree with the
    transpose to 1e-9 (rest) and 1e-7 (offset), with MoorPy's block to 1.6e-3 only."""
    K = ms.getCoupledStiffnessA(lines_only=True)
    if raw:
        return K
    K = K.copy()
    nb = K.shape[0] // 6
    for i in range(nb):
        for j in range(nb):
            if i != j:
                K[6 * i + 3:6 * i + 6, 6 * j + 3:6 * j + 6] = (
                    K[6 * i + 3:6 * i + 6, 6 * j + 3:6 * j + 6].T.copy())
    return K


def euler_rates(euler):
    """E with omega = E d(roll, pitch, yaw) for R = Rz(yaw) Ry(pitch) Rx(roll): the global
    rotation vector of an increment of MoorPy's Euler angles (the identity at zero angles)."""
    from moorpy.helpers import rotationMatrix

    _, pitch, yaw = euler
    Rz = rotationMatrix(0, 0, yaw)
    Ry = rotationMatrix(0, pitch, 0)
    return np.column_stack([Rz @ Ry @ [1.0, 0, 0], Rz @ [0, 1.0, 0], [0, 0, 1.0]])


def stiffness_moorpy_fd(ms, r6s, dx=1e-3, dth=1e-4):
    """MoorPy's own finite-difference coupled stiffness (getCoupledStiffness: central
    differences of the body loads in r6, i.e. in Euler-angle increments for the rotations),
    its rotation columns turned into small global rotations: K_small = K_euler E^-1."""
    K = ms.getCoupledStiffness(dx=dx, dth=dth, lines_only=True)
    for b, r6 in enumerate(r6s):
        cols = slice(6 * b + 3, 6 * b + 6)
        K[:, cols] = K[:, cols] @ np.linalg.inv(euler_rates(r6[3:]))
    solve(ms, r6s)
    return K


def _euler_of(R):
    """(roll, pitch, yaw) of R = Rz(yaw) Ry(pitch) Rx(roll) (|pitch| < 90 deg)."""
    return np.array([math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]), math.atan2(R[1, 0], R[0, 0])])


def _rot(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    x, y, z = axis
    C = 1 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def stiffness_central(ms, r6s, h_t=1e-3, h_r=1e-5, line_tol=LINE_TOL):
    """K = -dF/dq by central differences of MoorPy's loads, q = (translation, small rotation
    about the global axes through the displaced reference point) per body: a rotation step is
    R -> Rot(e_j, +-h) R, converted back to MoorPy's Euler angles."""
    from moorpy.helpers import rotationMatrix

    n = 6 * len(r6s)
    K = np.zeros((n, n))
    for b, r6 in enumerate(r6s):
        R0 = rotationMatrix(*r6[3:])
        for j in range(6):
            loads = []
            for sign in (1.0, -1.0):
                moved = [r.copy() for r in r6s]
                if j < 3:
                    moved[b][j] += sign * h_t
                else:
                    e = np.zeros(3)
                    e[j - 3] = 1.0
                    moved[b][3:] = _euler_of(_rot(e, sign * h_r) @ R0)
                loads.append(solve(ms, moved, line_tol).ravel())
            h = h_t if j < 3 else h_r
            K[:, 6 * b + j] = -(loads[0] - loads[1]) / (2 * h)
    solve(ms, r6s, line_tol)  # back to the linearisation point
    return K


def stiffness_error(K, K_ref):
    """(max relative error, (row, column) where) of K against K_ref, each entry relative to the
    largest |K_ref| of its kind in its body's rows: for body I's force rows (or moment rows)
    and the translation columns (or rotation columns) of all bodies, the error is
    max |K - K_ref| / max |K_ref| over that set (so N/m, N/rad, N m/m and N m/rad entries are
    each measured against their own scale, and a body's coupling to another body against the
    largest stiffness of its kind in the body's rows)."""
    n = K_ref.shape[0]
    worst, where = 0.0, None
    for r0 in range(0, n, 3):
        for c in (0, 3):
            cols = np.array([j for j in range(n) if (j % 6) // 3 == c // 3])
            ref = K_ref[r0:r0 + 3][:, cols]
            diff = np.abs(K[r0:r0 + 3][:, cols] - ref)
            e = diff.max() / np.abs(ref).max()
            if e > worst:
                i, j = np.unravel_index(np.argmax(diff), diff.shape)
                worst, where = e, (int(r0 + i), int(cols[j]))
    return worst, where


def load_error(F, F_ref):
    """(force error, moment error): max |F - F_ref| over all bodies' force (moment) components
    relative to the largest |force| (|moment|) of F_ref."""
    F, F_ref = np.asarray(F), np.asarray(F_ref)
    return tuple(np.abs(F[:, s] - F_ref[:, s]).max() / np.abs(F_ref[:, s]).max()
                 for s in (slice(0, 3), slice(3, 6)))


# The offset the test uses: body 1 8 m in x and 3 m in y, body 2 -5 m in x and 2 deg of yaw.
OFFSET = {1: (8.0, 3.0, 0.0, 0.0, 0.0, 0.0), 2: (-5.0, 0.0, 0.0, 0.0, 0.0, 2.0)}


def main(deck_path):
    np.set_printoptions(linewidth=200, precision=6)
    deck = read_deck(deck_path)
    ms = build_system(deck)
    for name, poses in (("rest", {}), ("offset", OFFSET)):
        r6s = r6_of(deck, poses)
        t0 = time.perf_counter()
        F = solve(ms, r6s)
        t1 = time.perf_counter()
        KA = stiffness_analytic(ms)
        t2 = time.perf_counter()
        K_raw = stiffness_analytic(ms, raw=True)
        K_fd = stiffness_moorpy_fd(ms, r6s)
        t3 = time.perf_counter()
        K_c = stiffness_central(ms, r6s)
        print(f"--- {name}: poses {poses}")
        for (bid, _, _), f in zip(deck["bodies"], F):
            print(f"body {bid} load", f)
        shared = ms.lineList[-1]
        print(f"shared line: TA {shared.TA:.6e}, TB {shared.TB:.6e}, profile type "
              f"{shared.info['ProfileType']}, lowest point {shared.z_extreme:.3f} m")
        print(f"MoorPy times: solve {1e3 * (t1 - t0):.2f} ms, getCoupledStiffnessA "
              f"{1e3 * (t2 - t1):.2f} ms, getCoupledStiffness (FD) {1e3 * (t3 - t2):.0f} ms")
        for what, K in (("MoorPy analytic as returned", K_raw), ("MoorPy FD dx=1e-3 dth=1e-4", K_fd),
                        ("own central differences", K_c)):
            e, at = stiffness_error(K, KA)
            print(f"  {what} vs corrected analytic: {e:.2e} at {at}")
        print("K (corrected analytic):")
        print(KA)
    return ms


if __name__ == "__main__":
    import sys

    here = Path(__file__).resolve().parents[2]
    main(sys.argv[1] if len(sys.argv) > 1 else here / "tests/data/decks/two_body_shared.map")
