"""Generate PUMA 560 reference data from the Robotics Toolbox for Python.

Builds ``roboticstoolbox.models.DH.Puma560()`` and writes
``tests/reference/puma560_rtb.json``. The JSON holds the model parameters as
read from the rtb object, plus 20 random samples of inverse dynamics
(``rne``), the inertia matrix, the gravity load, the Coriolis vector, the
friction vector, forward kinematics and the world-frame Jacobian.

Dynamics quantities come from two models:

* "link-only": a copy of the model with the motor inertia ``Jm`` set to 0 and
  friction removed (``B = 0``, ``Tc = [0, 0]``) on every link;
* "full": the model exactly as rtb ships it (armature and friction included).

The script also checks rtb's conventions numerically (see
``provenance.notes`` in the JSON output) and stops with an AssertionError if
any check fails.

roboticstoolbox-python must NOT be a dependency of pitom. Install it in a
throwaway venv and rerun from the repository root like this:

    python3 -m venv /tmp/rtb-venv
    /tmp/rtb-venv/bin/pip install roboticstoolbox-python==1.5.0
    /tmp/rtb-venv/bin/python tests/reference/make_puma560_rtb.py

Versions used to make the committed JSON: roboticstoolbox-python 1.5.0,
spatialmath-python 1.1.19, numpy 2.4.6 (Python 3.11).
"""

from __future__ import annotations

import contextlib
import datetime
import json
import pathlib
from importlib.metadata import version

import numpy as np
import roboticstoolbox as rtb
from roboticstoolbox.robot import frne as _frne_module

OUT = pathlib.Path(__file__).with_name("puma560_rtb.json")
SEED = 560
NSAMPLES = 20
TOL = 1e-9


# --------------------------------------------------------------------------- #
# Make sure rne() really runs the compiled C extension (rtb silently falls
# back to rne_python() on some errors). While this context manager is active,
# any call to rne_python() raises an error.
# --------------------------------------------------------------------------- #
@contextlib.contextmanager
def forbid_rne_python():
    cls = rtb.DHRobot
    saved = cls.rne_python

    def _boom(self, *args, **kwargs):
        raise RuntimeError("rne() fell back to rne_python(): C path not used")

    cls.rne_python = _boom
    try:
        yield
    finally:
        cls.rne_python = saved


def arr(x) -> list:
    """Turn a numpy array into nested lists of Python floats (repr precision)."""
    return np.asarray(x, dtype=float).tolist()


def link_only_copy(robot):
    """Copy of the robot with Jm = 0, B = 0, Tc = [0, 0] on every link."""
    r = robot.copy()
    r.name = "link-only/" + robot.name
    for link in r.links:
        link.Jm = 0.0
        link.B = 0.0
        link.Tc = [0.0, 0.0]
    return r


def sign_aware_friction(link, qdj: float) -> float:
    """Independent re-implementation of rtb's Link.friction, for checking."""
    G = link.G
    if qdj > 0:
        tc = link.Tc[0]
    elif qdj < 0:
        tc = link.Tc[1]
    else:
        tc = 0.0
    return -(G**2 * link.B * qdj + abs(G) * tc)


def main() -> None:
    assert rtb.robot.frne._C_AVAILABLE, "rtb C extension _frne_c not importable"

    robot = rtb.models.DH.Puma560()
    assert isinstance(robot, rtb.DHRobot)
    n = robot.n
    assert n == 6
    lonly = link_only_copy(robot)
    # The original must still have its armature and friction.
    assert all(link.Jm > 0 and link.B > 0 for link in robot.links)
    assert all(lk.Jm == 0 and lk.B == 0 and np.all(lk.Tc == 0) for lk in lonly.links)

    # ------------------------------------------------------------------ #
    # Parameters
    # ------------------------------------------------------------------ #
    joints = []
    for j, L in enumerate(robot.links):
        joints.append(
            {
                "index": j,
                "d": float(L.d),
                "a": float(L.a),
                "alpha": float(L.alpha),
                "offset": float(L.offset),
                "theta": float(L.theta),
                "revolute": bool(L.isrevolute),
                "mdh": int(L.mdh),
                "standard_dh": not bool(L.mdh),
                "m": float(L.m),
                "r": arr(np.asarray(L.r).flatten()),
                "I": arr(L.I),
                "Jm": float(L.Jm),
                "G": float(L.G),
                "B": float(L.B),
                "Tc": arr(np.asarray(L.Tc).flatten()),
                "qlim": arr(L.qlim),
            }
        )
    parameters = {
        "name": robot.name,
        "n": n,
        "robot_mdh": int(robot.mdh),
        "standard_dh": not bool(robot.mdh),
        "gravity": arr(robot.gravity),
        "base": arr(robot.base.A),
        "tool": arr(robot.tool.A),
        "joints": joints,
    }
    qlim = np.array([L.qlim for L in robot.links])  # (n, 2)

    # ------------------------------------------------------------------ #
    # Samples: q ~ U(qlim) as one (20, 6) draw, then qd ~ U(-2, 2) as a
    # (20, 6) draw, then qdd ~ U(-5, 5) as a (20, 6) draw.
    # ------------------------------------------------------------------ #
    rng = np.random.default_rng(SEED)
    Q = rng.uniform(qlim[:, 0], qlim[:, 1], size=(NSAMPLES, n))
    QD = rng.uniform(-2.0, 2.0, size=(NSAMPLES, n))
    QDD = rng.uniform(-5.0, 5.0, size=(NSAMPLES, n))

    zeros3 = [0.0, 0.0, 0.0]
    Jm = np.array([L.Jm for L in robot.links])
    Gr = np.array([L.G for L in robot.links])
    B = np.array([L.B for L in robot.links])
    Tc = np.array([np.asarray(L.Tc).flatten() for L in robot.links])
    armature = Jm * Gr**2

    samples = []
    maxerr = {
        "tau_link_vs_M_qdd_Cqd_G": 0.0,
        "tau_link_nograv_vs_M_qdd_Cqd": 0.0,
        "tau_link_minus_nograv_vs_G": 0.0,
        "Mfull_minus_Mlink_offdiag": 0.0,
        "Mfull_minus_Mlink_diag_vs_JmG2": 0.0,
        "friction_vs_formula": 0.0,
        "tau_full_vs_tau_link_plus_JmG2qdd_minus_friction": 0.0,
        "C_rne_vs_rne_python_full": 0.0,
        "C_rne_vs_rne_python_link": 0.0,
        "C_rne_vs_direct_frne_call": 0.0,
        "M_symmetry": 0.0,
        "gravload_vs_dU_dq": 0.0,
        "jacob0_vs_finite_difference": 0.0,
        "gravload_full_vs_link": 0.0,
    }
    # tau_full - tau_link - JmG2 qdd; compared against +friction to show it
    # is NOT that (sign check).
    plus_friction_err = 0.0
    diag_seen = []

    def upd(key, val):
        maxerr[key] = max(maxerr[key], float(val))

    for k in range(NSAMPLES):
        q, qd, qdd = Q[k], QD[k], QDD[k]

        with forbid_rne_python():
            tau_link = lonly.rne(q, qd, qdd)
            tau_link_ng = lonly.rne(q, qd, qdd, gravity=zeros3)
            M_link = lonly.inertia(q)
            Gv = lonly.gravload(q)
            C = lonly.coriolis(q, qd)
            tau_full = robot.rne(q, qd, qdd)
            M_full = robot.inertia(q)
            G_full = robot.gravload(q)
        Cqd = C @ qd
        fric = robot.friction(qd)

        T = robot.fkine(q).A
        J0 = robot.jacob0(q)

        # --- checks -----------------------------------------------------
        upd("tau_link_vs_M_qdd_Cqd_G", np.max(np.abs(tau_link - (M_link @ qdd + Cqd + Gv))))
        upd("tau_link_nograv_vs_M_qdd_Cqd", np.max(np.abs(tau_link_ng - (M_link @ qdd + Cqd))))
        upd("tau_link_minus_nograv_vs_G", np.max(np.abs(tau_link - tau_link_ng - Gv)))
        upd("M_symmetry", np.max(np.abs(M_link - M_link.T)))
        dM = M_full - M_link
        upd("Mfull_minus_Mlink_offdiag", np.max(np.abs(dM - np.diag(np.diag(dM)))))
        upd("Mfull_minus_Mlink_diag_vs_JmG2", np.max(np.abs(np.diag(dM) - armature)))
        diag_seen.append(np.diag(dM))
        f_indep = np.array([sign_aware_friction(L, qd[j]) for j, L in enumerate(robot.links)])
        upd("friction_vs_formula", np.max(np.abs(fric - f_indep)))
        upd(
            "tau_full_vs_tau_link_plus_JmG2qdd_minus_friction",
            np.max(np.abs(tau_full - (tau_link + armature * qdd - fric))),
        )
        plus_friction_err = max(
            plus_friction_err,
            float(np.max(np.abs(tau_full - (tau_link + armature * qdd + fric)))),
        )
        upd("gravload_full_vs_link", np.max(np.abs(G_full - Gv)))

        # C path vs the pure-Python implementation
        upd("C_rne_vs_rne_python_full", np.max(np.abs(tau_full - robot.rne_python(q, qd, qdd))))
        upd("C_rne_vs_rne_python_link", np.max(np.abs(tau_link - lonly.rne_python(q, qd, qdd))))
        # and a direct call of the C entry point
        tau_c, _ = _frne_module.frne(
            robot._frne,
            np.ascontiguousarray(q[None, :]),
            np.ascontiguousarray(qd[None, :]),
            np.ascontiguousarray(qdd[None, :]),
            np.ascontiguousarray(robot.gravity, dtype=float),
            np.ascontiguousarray(robot.base.R, dtype=float),
            np.zeros(6),
        )
        upd("C_rne_vs_direct_frne_call", np.max(np.abs(np.asarray(tau_c) - tau_full)))

        # gravity sign: gravload == dU/dq with U = -sum_i m_i g . p_ci
        def potential(qq):
            Ts = robot.fkine_all(qq)  # frames 0..n (0 = base)
            U = 0.0
            for i, L in enumerate(robot.links):
                Ti = Ts[i + 1].A
                pc = Ti[:3, :3] @ np.asarray(L.r).flatten() + Ti[:3, 3]
                U += -L.m * float(np.dot(robot.gravity, pc))
            return U

        h = 1e-6
        dU = np.zeros(n)
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            dU[j] = (potential(q + e) - potential(q - e)) / (2 * h)
        upd("gravload_vs_dU_dq", np.max(np.abs(dU - Gv)))

        # Jacobian row order: [v; omega] in world frame
        Jfd = np.zeros((6, n))
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            Tp = robot.fkine(q + e).A
            Tm = robot.fkine(q - e).A
            Jfd[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h)
            S = dR @ T[:3, :3].T
            Jfd[3:, j] = [S[2, 1], S[0, 2], S[1, 0]]
        upd("jacob0_vs_finite_difference", np.max(np.abs(Jfd - J0)))

        samples.append(
            {
                "q": arr(q),
                "qd": arr(qd),
                "qdd": arr(qdd),
                "tau_link": arr(tau_link),
                "M_link": arr(M_link),
                "G": arr(Gv),
                "Cqd": arr(Cqd),
                "tau_link_nograv": arr(tau_link_ng),
                "tau_full": arr(tau_full),
                "M_full": arr(M_full),
                "friction": arr(fric),
                "fkine": arr(T),
                "jacob0": arr(J0),
            }
        )

    # --- dedicated friction checks on chosen velocities ---------------
    fr_pos = robot.friction(np.full(n, 0.7))
    fr_neg = robot.friction(np.full(n, -0.7))
    fr_zero = robot.friction(np.zeros(n))
    exp_pos = -(Gr**2 * B * 0.7 + np.abs(Gr) * Tc[:, 0])
    exp_neg = -(Gr**2 * B * -0.7 + np.abs(Gr) * Tc[:, 1])
    assert np.allclose(fr_pos, exp_pos, rtol=0, atol=1e-12), (fr_pos, exp_pos)
    assert np.allclose(fr_neg, exp_neg, rtol=0, atol=1e-12), (fr_neg, exp_neg)
    assert np.all(fr_zero == 0.0)
    assert np.all(fr_pos < 0) and np.all(fr_neg > 0)

    # --- what nofriction() removes -------------------------------------
    nf_default = robot.nofriction()
    nf_both = robot.nofriction(True, True)
    nf_visc = robot.nofriction(coulomb=False, viscous=True)
    for L0, La, Lb, Lc in zip(robot.links, nf_default.links, nf_both.links, nf_visc.links):
        assert np.all(La.Tc == 0) and La.B == L0.B and La.Jm == L0.Jm
        assert np.all(Lb.Tc == 0) and Lb.B == 0 and Lb.Jm == L0.Jm
        assert np.all(Lc.Tc == L0.Tc) and Lc.B == 0 and Lc.Jm == L0.Jm

    # --- overall assertions ----------------------------------------------
    fd_keys = {"gravload_vs_dU_dq", "jacob0_vs_finite_difference"}
    for key, val in maxerr.items():
        tol = 1e-6 if key in fd_keys else TOL
        assert val <= tol, f"check {key} failed: max err {val}"
    assert plus_friction_err > 1e-3, "tau_full also matched +friction?"
    diag = np.mean(diag_seen, axis=0)
    assert np.max(np.abs(np.array(diag_seen) - armature)) <= TOL
    assert np.allclose(robot.base.A, np.eye(4)) and np.allclose(robot.tool.A, np.eye(4))

    # ------------------------------------------------------------------ #
    # Provenance
    # ------------------------------------------------------------------ #
    notes = (
        "All values are from roboticstoolbox-python DHRobot methods on "
        "rtb.models.DH.Puma560(). rne() was checked to run the compiled C "
        "extension (roboticstoolbox._frne_c); rne_python() was blocked while "
        "the stored values were computed, and it agrees with the C path "
        "to <= 1e-9 anyway. "
        "MODEL: standard DH (mdh = 0), all joints revolute, all joint offsets "
        "0, base and tool are the identity. "
        "GRAVITY: robot.gravity = [0, 0, -9.81] is the gravitational "
        "acceleration in the world frame (it points along -z). rne applies a "
        "base acceleration of -gravity, i.e. +9.81 along z. "
        "gravload(q) = rne(q, 0, 0) is the torque needed to hold the arm "
        "against gravity, and equals dU/dq with U = -sum_i m_i gravity . p_ci "
        "(checked by finite differences). "
        "The equation of motion is tau = M(q) qdd + C(q,qd) qd + G(q). "
        "The samples draw q ~ U(qlim) as one (20,6) array, then qd ~ U(-2,2) "
        "as a (20,6) array, then qdd ~ U(-5,5) as a (20,6) array, from "
        "numpy.random.default_rng(560). "
        "LINK-ONLY model = robot copy with Jm=0, B=0, Tc=[0,0] on every link. "
        "Checked: tau_link == M_link qdd + Cqd + G and tau_link_nograv == "
        "M_link qdd + Cqd to 1e-9. "
        "ARMATURE: rne, and so inertia(), include the motor inertia reflected "
        "through the gearbox: M_full - M_link = diag(Jm*G^2) (the off-diagonal "
        "part is 0 to 1e-9). G^2 removes the sign of G. "
        "gravload() (qd=qdd=0) and coriolis() (built internally on "
        "nofriction(True, True), with qdd=0) have no armature or friction "
        "terms, so they are the same for the full and link-only models. "
        "FRICTION (per joint j, Link.friction): friction_j(qd) = "
        "-( G_j^2 * B_j * qd_j + |G_j| * Tc_j ), with Tc_j = Tc[0] if qd_j > 0, "
        "Tc[1] if qd_j < 0, and 0 if qd_j == 0 (no stiction). B and Tc are "
        "motor-side values: viscous friction scales by G^2, Coulomb by |G|. "
        "Puma560 stores Tc = [Tc+ > 0, Tc- < 0], so friction() opposes the "
        "motion: it is negative for qd > 0. robot.friction(qd) gives this "
        "vector. Note the docstring formula has no minus sign but the code "
        "does; the values here follow the code. "
        "Sign of G: G is stored signed (negative for joints 1 and 3). It enters "
        "only as G^2 (armature, viscous) or |G| (Coulomb), so its sign does not "
        "change any stored value. "
        "RNE WITH FRICTION: tau_full = tau_link + Jm*G^2*qdd - friction(qd) = "
        "tau_link + Jm*G^2*qdd + G^2*B*qd + |G|*Tc(sign qd), checked to 1e-9. "
        "The '+ friction' version does not match. inertia() uses qd = 0 so no "
        "friction appears in M_full. "
        "nofriction(coulomb=True, viscous=False) is the default. It sets only "
        "Tc = [0, 0] and keeps B. nofriction(True, True) sets Tc = 0 and B = 0. "
        "No nofriction() call changes Jm. "
        "KINEMATICS: fkine(q).A is the 4x4 world pose of the last (flange) "
        "frame, base and tool included, both identity. jacob0(q) is the "
        "6x6 geometric Jacobian in the world frame with rows "
        "[vx, vy, vz, wx, wy, wz] (translation first, then angular "
        "velocity), checked against finite differences of fkine."
    )
    provenance = {
        "tool": "roboticstoolbox-python",
        "version": version("roboticstoolbox-python"),
        "spatialmath_version": version("spatialmath-python"),
        "numpy_version": np.__version__,
        "script": "tests/reference/make_puma560_rtb.py",
        "date": datetime.date.today().isoformat(),
        "seed": SEED,
        "rne_backend": "C extension roboticstoolbox._frne_c",
        "notes": notes,
        "checks_max_abs_error": maxerr,
        "Mfull_minus_Mlink_diag": arr(diag),
        "Jm_G2": arr(armature),
    }

    data = {"provenance": provenance, "parameters": parameters, "samples": samples}
    OUT.write_text(json.dumps(data, indent=2) + "\n")

    print(f"wrote {OUT}")
    print("rtb", provenance["version"], "spatialmath", provenance["spatialmath_version"],
          "numpy", provenance["numpy_version"])
    for key, val in maxerr.items():
        print(f"  {key:50s} {val:.3e}")
    print("  (tau_full vs +friction variant, should be large)", f"{plus_friction_err:.3e}")
    print("diag(M_full - M_link) =", diag.tolist())
    print("Jm*G^2                =", armature.tolist())
    print("gravity =", robot.gravity.tolist())
    print("offsets =", [L.offset for L in robot.links])
    print("qlim =", qlim.tolist())


if __name__ == "__main__":
    main()
