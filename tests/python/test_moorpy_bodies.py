"""Two bodies joined by a shared line: msqs against MoorPy 1.3.0 (issue 14, point 6).

The system is tests/data/decks/two_body_shared.map: two OC3-like spars 1000 m apart in x, each
held by three OC3 anchor lines pointing away from the other, and one 994.76 m line between their
facing fairleads, hanging clear of the seabed (lowest point z = -128 m at rest, -158 m at the
offset; the seabed is at -320 m). CB = 0 in the deck: MoorPy's Line.staticSolve passes the
catenary CB = -depth - z_A (line.py:763), 0 (no friction) for an anchor on the seabed and
negative (a height, no friction) for the shared line. `msqs solve DECK --depth 320 --g 9.80665 --json
--stiffness [--pose ID=...]` is compared with MoorPy at rest and at an offset (body 1 moved
8 m in x and 3 m in y, body 2 -5 m in x and yawed 2 deg): "bodies"[i]["load"] with MoorPy's
Body.getForces(lines_only=True), and "stiffness"["body"] (12 x 12) with MoorPy's analytic
coupled stiffness (corrected as below) and with MoorPy's finite-difference one. MoorPy's side is
tests/python/moorpy_bodies.py (it builds MoorPy's System from the same deck file).

MoorPy 1.3.0's conventions (paths under site-packages/moorpy/), and how they map to msqs's:

- Body.r6 (body.py:25, 58) is the absolute position of the body's reference point and three
  Euler angles [rad]; Body.setPosition (body.py:185-190) places an attached Point at
  R rPointRel + r6[:3], R = rotationMatrix(roll, pitch, yaw) (helpers.py:149-176), which is
  Rz(yaw) Ry(pitch) Rx(roll) (R[2,0] = -sin(pitch), R[2,1] = cos(pitch) sin(roll)): msqs's R
  (src/vessel.rs). A Point attached with rAttach = p - ref therefore goes exactly where msqs
  puts node p for the pose (t, angles): r6 = (ref + t, radians(angles)).
- Body.getForces(lines_only=True) (body.py:200-259) sums the attached Points' line forces
  (Point.getForces, point.py:216-221: the lines' end forces fA/fB, line.py:897-898) and their
  moments r x F (translateForce3to6DOF, helpers.py:227-252) with r = R rPointRel, i.e. about the
  displaced reference point r6[:3], in global axes (the local-axes transform is commented out,
  body.py:249-254); lines_only drops weight, buoyancy and f6Ext (body.py:223-238). Same as
  msqs's "load".
- Tolerances: with only coupled bodies and fixed points there are no free DOFs, so
  System.solveEquilibrium just re-solves every line once (system.py:2210-2211) with the
  catenary tolerance lineTol = 0.01 tol (system.py:2206); Catenary.catenary's Tol is the
  absolute error of the reproduced span [m] (Catenary.py:41-42). The defaults give 5e-4 m; the
  test uses tol = 1e-7, i.e. Tol = 1e-9 m (moorpy_bodies.LINE_TOL).
- getCoupledStiffnessA (system.py:2879-2929) is analytic: with no free DOFs it returns
  getSystemStiffnessA(DOFtype="both") as it is (system.py:2905-2909). Its diagonal body blocks
  (Body.getStiffnessA, body.py:323-379) are K3 = the lines' end stiffnesses (-dF/dx; exact:
  the inverse of the catenary Jacobian, Catenary.py:1045-1046 for the suspended shared line,
  Kt = -fBH/LH out of plane, line.py:906), K[:3,3:] = K3 H, K[3:,3:] = -getH(f) H - H K3 H with
  H = getH(r), getH(r) v = v x r (helpers.py:127-146): the arm moves by dtheta x r, so the
  rotations are small rotations about the global axes through the displaced reference point
  and K = -dF/dq, msqs's convention (at zero angles they coincide with Euler increments).
  The cross-body blocks (system.py:3034-3035) are [[KB, KB H2], [H1^T KB, H2 KB H1^T]]: the
  last is wrong, H1^T KB H2 (dM1 = r1 x dF1, dF1 = -KB (dt2 + dtheta2 x r2)), its transpose
  for a line's symmetric KB. MoorPy's own central differences of its loads agree with the
  transposed block to 2e-9 (rest) and 1.1e-7 (offset), with MoorPy's block to 1.6e-3 / 1.4e-3
  only (the entries moment x / rotation z and moment z / rotation x between the bodies: at rest
  +-5.42e5 N m/rad with the wrong sign). The reference here is getCoupledStiffnessA with those
  blocks transposed back (moorpy_bodies.stiffness_analytic); the test checks that it is the
  derivative of MoorPy's loads (central differences, 1e-6) before comparing it with msqs.
- getCoupledStiffness (system.py:2720-2876) is finite differences: central (solveOption=1) in
  r6, so in Euler-angle increments for the rotations, default dx = 0.1 m, dth = 0.1 rad, step
  cut by 10 up to twice where the second difference is large; its catenary tolerance is tied
  to the step (eqTol = 0.05 dx, system.py:2755-2756, then lineTol = 0.01 eqTol), which limits
  it to about 1e-4 of the block scales whatever dx: with dx = 1e-3 m, dth = 1e-4 rad it is
  within 5e-5 (rest) and 8e-5 (offset) of the analytic one, with the defaults 7e-3 / 8e-2.
  Compared with msqs at 5e-4 (its rotation columns mapped to small global rotations,
  K_small = K_euler E^-1, E = [Rz Ry e_x, Rz e_y, e_z], moorpy_bodies.euler_rates).

Tolerances (1e-4, issue 14):
- loads: max over both bodies of |F_msqs - F_moorpy| <= 1e-4 max |F_moorpy| over all force
  components, and the same for the moments with the largest |moment|;
- stiffness: for each body's force rows (and moment rows) and the translation (and rotation)
  columns of all bodies, max |K_msqs - K_moorpy| <= 1e-4 max |K_moorpy| over that set
  (moorpy_bodies.stiffness_error): each unit kind (N/m, N/rad, N m/m, N m/rad) against its own
  scale in the body's rows, the coupling to the other body against the same scale.
"""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import moorpy_bodies as mb

REPO = Path(__file__).resolve().parents[2]
DECK = REPO / "tests" / "data" / "decks" / "two_body_shared.map"
ENV = ["--depth", str(mb.DEPTH), "--g", str(mb.G), "--rho", str(mb.RHO)]
CASES = {"rest": {}, "offset": mb.OFFSET}
TOL = 1e-4


@pytest.fixture(scope="module")
def msqs(request):
    """The msqs CLI: conftest's msqs_bin (cargo build --release --bin msqs), or the binary named
    by MSQS_BIN (to run this file against a build made elsewhere without invoking cargo)."""
    if os.environ.get("MSQS_BIN"):
        return Path(os.environ["MSQS_BIN"])
    return request.getfixturevalue("msqs_bin")


@pytest.fixture(scope="module")
def deck():
    return mb.read_deck(DECK)


@pytest.fixture(scope="module")
def moorpy(deck):
    """{case: (r6s, loads, K analytic (corrected), K analytic as returned, K of MoorPy's finite
    differences)}, from one MoorPy System."""
    ms = mb.build_system(deck)
    out = {}
    for case, poses in CASES.items():
        r6s = mb.r6_of(deck, poses)
        loads = mb.solve(ms, r6s)
        K = mb.stiffness_analytic(ms)
        K_raw = mb.stiffness_analytic(ms, raw=True)
        K_fd = mb.stiffness_moorpy_fd(ms, r6s)
        K_cd = mb.stiffness_central(ms, r6s)
        out[case] = dict(r6s=r6s, loads=loads, K=K, K_raw=K_raw, K_fd=K_fd, K_cd=K_cd)
    return out


def run_msqs(msqs, poses):
    args = [str(msqs), "solve", str(DECK), *ENV, "--json", "--stiffness"]
    for bid, pose in poses.items():
        args += ["--pose", f"{bid}=" + ",".join(repr(float(v)) for v in pose)]
    result = subprocess.run(args, cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 0, f"{' '.join(args)}:\n{result.stderr}"
    return json.loads(result.stdout)


@pytest.fixture(scope="module")
def solved(msqs):
    return {case: run_msqs(msqs, poses) for case, poses in CASES.items()}


@pytest.mark.parametrize("case", CASES)
def test_moorpy_reference_is_the_derivative_of_its_loads(moorpy, case):
    """The corrected analytic stiffness equals central differences of MoorPy's own loads
    (1e-3 m, 1e-5 rad about the global axes); MoorPy's uncorrected one does not."""
    ref = moorpy[case]
    err, at = mb.stiffness_error(ref["K"], ref["K_cd"])
    raw, raw_at = mb.stiffness_error(ref["K_raw"], ref["K_cd"])
    print(f"\n{case}: corrected analytic vs central differences {err:.2e} at {at}; "
          f"as returned {raw:.2e} at {raw_at}")
    assert err < 1e-6, (err, at)


@pytest.mark.parametrize("case", CASES)
def test_body_loads(deck, moorpy, solved, case):
    out = solved[case]
    bodies = out["bodies"]
    assert [b["id"] for b in bodies] == [bid for bid, _, _ in deck["bodies"]]
    for b, r6 in zip(bodies, moorpy[case]["r6s"]):
        np.testing.assert_allclose(b["reference"], r6[:3], rtol=0, atol=1e-12)
    loads = np.array([b["load"] for b in bodies])
    ref = moorpy[case]["loads"]
    f_err, m_err = mb.load_error(loads, ref)
    print(f"\n{case}: loads: force {f_err:.2e}, moment {m_err:.2e} (relative to "
          f"{np.abs(ref[:, :3]).max():.4e} N, {np.abs(ref[:, 3:]).max():.4e} N m)")
    assert f_err <= TOL and m_err <= TOL, (f_err, m_err, loads, ref)


@pytest.mark.parametrize("case", CASES)
def test_coupled_stiffness(deck, moorpy, solved, case):
    st = solved[case]["stiffness"]
    ids = [bid for bid, _, _ in deck["bodies"]]
    assert st["body_ids"] == ids
    K = np.array(st["body"])
    assert K.shape == (6 * len(ids), 6 * len(ids))
    ref = moorpy[case]
    err, at = mb.stiffness_error(K, ref["K"])
    fd, fd_at = mb.stiffness_error(K, ref["K_fd"])
    raw, raw_at = mb.stiffness_error(K, ref["K_raw"])
    print(f"\n{case}: K vs MoorPy analytic (corrected) {err:.2e} at {at}; vs MoorPy's finite "
          f"differences {fd:.2e} at {fd_at}; vs MoorPy's analytic as returned {raw:.2e} at {raw_at}")
    assert err <= TOL, (err, at, K[at], ref["K"][at])
    # MoorPy's finite differences are themselves good to ~1e-4 only (see the docstring).
    assert fd <= 5 * TOL, (fd, fd_at, K[fd_at], ref["K_fd"][fd_at])
