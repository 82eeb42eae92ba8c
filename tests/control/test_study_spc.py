"""`pitom study spc`: the module contract of pitom/studies and the shape of its rows."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from pitom.studies import available
from pitom.studies import spc as study


def test_study_contract_and_rows():
    assert "spc" in available() and study.DESCRIPTION
    parser = argparse.ArgumentParser()
    study.configure(parser)
    args = parser.parse_args(["--no-observer", "--settle", "0.6"])
    rows = study.run(args)
    names = [r["case"] for r in rows]
    assert len(rows) == 7 and names[0].startswith("C1") and names[-2].startswith("C1 f-SPC at a = 1.8")
    assert names[-1].startswith("C1 f-SPC at a = 2.2")
    for r in rows:
        for k in ("case", "link_states", "stopped", "path_err_peak_mm", "path_err_rms_mm", "u_peak_frac"):
            assert k in r
        for v in r.values():
            assert isinstance(v, (str, float, int, bool)) and not (isinstance(v, float) and math.isnan(v))
        if r["stopped"] == "completed":
            assert r["residual_mm"] >= 0 and r["settle_0.1mm_s"] >= 0
            assert r["final_tcp_err_mm"] >= 0 and all(f"final_err_j{j}_mrad" in r for j in range(1, 7))
    json.dumps({"study": "spc", "rows": rows}, allow_nan=False)
    # (6.64): a = 1.8 violates it — the sampled loop has a pole in the right half plane (measured
    # +1.5 1/s with the 10 % model error); the control a = 2.2 does not (−2.8 1/s). The 10 mrad
    # following-error stop trips for both on this line, so it is not the evidence.
    assert rows[-2]["loop_max_re_1_s"] > 0.5
    assert rows[-1]["loop_max_re_1_s"] < -0.5
    for r in rows[:3]:  # C1-C3 on the truth at a = 2.5: stable
        assert r["loop_max_re_1_s"] < -0.5
    # issue 14, item 4: loop_max_re_1_s is the same −2.78 1/s for C1, C2, C3 and a = 2.2 — the
    # wrist joints' lightly damped PD pair (−2.8 ± 135j); the poles of the f-SPC joints 1–3 alone
    # (by participation, study.joint_poles) separate them: C1 −9.0 ± 77j (ζ 0.12), C2 −16.3 ± 27.5j,
    # C3 −21.0 ± 26.3j, a = 1.8 +1.5 ± 65j (unstable), a = 2.2 −4.0 ± 72j
    wrist = [r["loop_max_re_1_s"] for r in rows[:3]] + [rows[-1]["loop_max_re_1_s"]]
    assert max(wrist) - min(wrist) < 0.05
    c1, c2, c3 = (r["fspc_max_re_1_s"] for r in rows[:3])
    assert c1 > c2 + 4 and c2 > c3 + 2 and c1 < -5                        # −9.0, −16.3, −21.0
    assert rows[-2]["fspc_max_re_1_s"] > 0.5 and -6 < rows[-1]["fspc_max_re_1_s"] < -2   # +1.5, −4.0
    # the listed poles are the f-SPC joints' (the first one's real part is the column)
    first = complex(rows[0]["fspc_poles_1_s"].split()[0])
    assert first.real == pytest.approx(c1, abs=0.06) and first.imag > 50


def test_perturbed_model_is_the_public_robot_copy_with_provenance(heavy6):
    m = study.perturbed_model(heavy6, inertia=1.1, stiffness=0.9)
    q = heavy6.configuration("outstretched")
    assert m.name == "heavy6-model" and m is not heavy6
    assert dict(m.provenance.sources) == dict(heavy6.provenance.sources) and m.provenance.sources
    assert "x1.1" in m.provenance.assumptions["perturbed"]
    np.testing.assert_allclose(m.link_mass_matrix(q), 1.1 * heavy6.link_mass_matrix(q), rtol=1e-12)
    np.testing.assert_allclose(m.drive.stiffness, 0.9 * heavy6.drive.stiffness)


def test_final_pose_error_shows_the_static_offset_the_residual_hides(heavy6):
    """Controller 3 (f-SPC, no integral action) on the 10 % wrong model stops off the target: its
    residual about the settled pose is small (0.046 mm) but the final TCP error is mm-sized
    (2.16 mm, joint 3 +4.7 mrad; 47× the residual), while Controller 5 (stiff motor PD) ends closer
    (0.86 mm).
    The columns are checked against an independent evaluation of the last logged state."""
    from pitom.analysis.metrics import tcp_positions
    from pitom.control.base import FunctionReference
    from pitom.control.pd import Feedforward
    from pitom.control.spc import GainMethod
    from pitom.sim import ElasticPlant, SafetyLimits, Simulator

    robot = heavy6
    q0 = study.start_pose(robot)
    fn, prof = study.fastest_line_reference(robot, q0, [0.1, 0.1, -0.1])
    model = study.perturbed_model(robot, inertia=1.1, stiffness=0.9)
    plant = ElasticPlant(robot)
    x0 = plant.static_equilibrium(q0)[0]
    rows = {}
    for name, ctrl in (("C3", study.fspc(robot, model, q0, GainMethod.FULL, 7.0, 0.7, 2.5)),
                       ("C5", study.pd(robot, model, q0, Feedforward.ELASTIC))):
        res = Simulator(plant, ctrl, FunctionReference(fn), safety=SafetyLimits(following_error=0.01)).run(
            prof.duration + 1.0, x0)
        row = study.evaluate(robot, res, fn, prof.duration)
        q_end, q_ref = res.log.q_r[-1], fn(res.log.t[-1])[0]
        d = np.linalg.norm(tcp_positions(robot, q_end[None]) - tcp_positions(robot, q_ref[None]))
        assert row["final_tcp_err_mm"] == pytest.approx(1e3 * d, rel=1e-9)
        for j in range(6):
            assert row[f"final_err_j{j + 1}_mrad"] == pytest.approx(1e3 * (q_ref[j] - q_end[j]), rel=1e-9, abs=1e-12)
        rows[name] = row
    c3, c5 = rows["C3"], rows["C5"]
    assert c3["final_tcp_err_mm"] > 20 * c3["residual_mm"]  # the offset dwarfs the "residual" (47×)
    assert c3["final_tcp_err_mm"] > 1.0 and c3["final_err_j3_mrad"] > 2.0
    assert c5["final_tcp_err_mm"] < c3["final_tcp_err_mm"]


def test_study_options_reach_the_controllers(heavy6):
    """The reproduction options of docs/control.md parse and change what is built."""
    from pitom.control.feedforward import SecondDerivative
    from pitom.control.linkstate import FrictionCompensation
    from pitom.control.spc import GainMethod

    parser = argparse.ArgumentParser()
    study.configure(parser)
    args = parser.parse_args(["--fspc-joints", "all", "--fspc-friction", "reference", "--second-derivative",
                              "simplified", "--observer-between-ticks", "motor", "--following-error", "0.05"])
    assert (args.fspc_joints, args.fspc_friction, args.second_derivative, args.observer_between_ticks,
            args.following_error) == ("all", "reference", "simplified", "motor", 0.05)
    q0 = study.start_pose(heavy6)
    c = study.fspc(heavy6, heavy6, q0, GainMethod.FULL, 7.0, 0.7, 2.5, joints=None,
                   friction=FrictionCompensation(args.fspc_friction), second_derivative=args.second_derivative)
    assert c.joints is None and c.friction_mode is FrictionCompensation.REFERENCE
    assert c._ff.second_derivative is SecondDerivative.SIMPLIFIED
    assert study.pd(heavy6, heavy6, q0, "elastic", second_derivative="simplified").elastic.second_derivative \
        is SecondDerivative.SIMPLIFIED
