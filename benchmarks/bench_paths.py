"""Per-call cost of path evaluation and inverse kinematics on puma560, as ratios to anchors in the same run.

Measured (best of ``--repeats`` runs of ``--calls`` calls each, so other jobs on the machine inflate
the figures as little as possible):

* ``CartesianLine.evaluate(s)`` for a scalar s and for s of 5 (the planner's KLC knots) and 100 points;
* ``pitom.robot.ik.ik(robot, X, q_near)`` (OPW, all 8 branches, limit fitting, fk verification);
* ``DynamicsEvaluator.at(s, q, f', f'')`` for one point (one dynamics evaluation of (5.4), the compiled
  three-pass RNEA) and the same call on the Pinocchio fallback (three ``pin.rnea`` calls + friction);
* anchors: one ``pin.computeFrameJacobian`` call (the cheapest kinematics call there is), one
  ``pin.rnea`` call (for the dynamics line), the Pinocchio implementation of the scalar evaluate that
  the compiled kernel replaced (still the fallback: ``_prm = None``), and the same functions as they
  were at commit 9716a32 (before the float-path work), loaded from git into private modules, on the
  same segments and poses — their results are compared with today's (max |Δq|, |Δf'|, |Δf''|).

Run:  .venv/bin/python benchmarks/bench_paths.py       (--calls N, --repeats R; ~25 s)
Prints ratios; absolute times are printed for information only.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np
import pinocchio as pin

import copy

import pitom
from pitom.path import CartesianLine
from pitom.planning.dynamics import DynamicsEvaluator
from pitom.robot.ik import ik

BEFORE = "9716a32"  # the commit the "before" anchor is loaded from
ROOT = Path(__file__).resolve().parent.parent


def best_us(fn, calls, repeats):
    """Best over ``repeats`` of the mean time of ``calls`` calls [µs]."""
    fn()
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls)
    return 1e6 * best


def load_before():
    """pitom.robot.ik, pitom.path.curves and pitom.path.cartesian at commit BEFORE as private modules
    (None if git or the commit is not available)."""
    mods = {}
    for name, path, subs in (
        ("ik", "pitom/robot/ik.py", ()),
        ("curves", "pitom/path/curves.py", (("from ..robot.ik import", "from pitom.robot._before_ik import"),)),
        ("cartesian", "pitom/path/cartesian.py", (("from ..robot.ik import", "from pitom.robot._before_ik import"),
                                                  ("from .curves import", "from pitom.path._before_curves import"))),
    ):
        try:
            src = subprocess.run(["git", "show", f"{BEFORE}:{path}"], cwd=ROOT, capture_output=True, text=True,
                                 check=True).stdout
        except (OSError, subprocess.CalledProcessError):
            return None
        for a, b in subs:
            src = src.replace(a, b)
        pkg = "pitom.robot" if name == "ik" else "pitom.path"
        mod = types.ModuleType(f"{pkg}._before_{name}")
        mod.__package__ = pkg
        sys.modules[mod.__name__] = mod
        exec(compile(src, f"{BEFORE}:{path}", "exec"), mod.__dict__)
        mods[name] = mod
    return mods


def segments(robot, n, seed=11):
    """n seeded puma560 Cartesian lines (0.1–0.3 m, orientation change up to 0.3 rad) near ``qn``."""
    rng = np.random.default_rng(seed)
    base = np.array(robot.configurations["qn"], dtype=float)
    out = []
    while len(out) < n:
        q0 = base + rng.uniform(-0.5, 0.5, robot.dof)
        X0 = robot.fk(q0)
        X1 = X0.copy()
        d = rng.normal(size=3)
        X1[:3, 3] += rng.uniform(0.1, 0.3) * d / np.linalg.norm(d)
        r = rng.normal(size=3)
        X1[:3, :3] = pitom.robot.ik.rotation_exp(rng.uniform(0, 0.3) * r / np.linalg.norm(r)) @ X0[:3, :3]
        try:
            out.append((CartesianLine(robot, X0, X1, q0), X0, X1, q0))
        except pitom.PitomError:
            continue
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--segments", type=int, default=5)
    args = ap.parse_args(argv)
    print(f"pitom {pitom.__version__}, numpy {np.__version__}, pinocchio {pin.__version__}, "
          f"python {sys.version.split()[0]}")
    robot = pitom.load_robot("puma560")
    before = load_before()
    if before is None:
        print(f"(git or commit {BEFORE} not available: the 'before' columns are skipped)")
    model = robot.model
    data = model.createData()
    fid = [i for i, f in enumerate(model.frames) if f.name == "tcp"][-1]
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    c, r = args.calls, args.repeats
    rows = {k: [] for k in ("anchor", "s1", "s5", "s100", "ik", "b_s1", "b_s5", "b_s100", "b_ik", "py_s1",
                            "rnea", "dyn", "py_dyn")}
    diff = diff_py = diff_dyn = 0.0
    ev = DynamicsEvaluator(robot)
    ev_py = DynamicsEvaluator(robot, backend="pinocchio")  # the Pinocchio backend
    zero = np.zeros(robot.dof)
    s5, s100 = np.linspace(0.0, 1.0, 5), np.linspace(0.0, 1.0, 100)
    for seg, X0, X1, q0 in segments(robot, args.segments):
        q_mid = seg.evaluate(0.37)[0]
        X = seg.pose(0.37)
        rows["anchor"].append(best_us(lambda: pin.computeFrameJacobian(model, data, q_mid, fid, lwa), c, r))
        rows["s1"].append(best_us(lambda: seg.evaluate(0.37), c, r))
        rows["s5"].append(best_us(lambda: seg.evaluate(s5), c, r))
        rows["s100"].append(best_us(lambda: seg.evaluate(s100), max(c // 20, 5), r))
        rows["ik"].append(best_us(lambda: ik(robot, X, q_mid), c, r))
        py = copy.copy(seg)
        py._prm = None  # the Pinocchio implementation (the fallback)
        rows["py_s1"].append(best_us(lambda: py.evaluate(0.37), c, r))
        for a, b in zip(seg.evaluate(0.37), py.evaluate(0.37)):
            diff_py = max(diff_py, float(np.abs(a - b).max() / np.abs(b).max()))
        q, dq, ddq = seg.evaluate(0.37)
        rows["rnea"].append(best_us(lambda: pin.rnea(model, data, q, zero, dq), c, r))
        rows["dyn"].append(best_us(lambda: ev.at(0.37, q, dq, ddq), c, r))
        rows["py_dyn"].append(best_us(lambda: ev_py.at(0.37, q, dq, ddq), c, r))
        d1, d2 = ev.at(0.37, q, dq, ddq), ev_py.at(0.37, q, dq, ddq)
        for f in ("m", "b", "d", "e", "g"):
            diff_dyn = max(diff_dyn, float(np.abs(getattr(d1, f) - getattr(d2, f)).max() / np.abs(getattr(d2, f)).max()))
        if before is not None:
            old = before["cartesian"].CartesianLine(robot, X0, X1, q0)
            old_ik = before["ik"].ik
            rows["b_s1"].append(best_us(lambda: old.evaluate(0.37), max(c // 4, 5), r))
            rows["b_s5"].append(best_us(lambda: old.evaluate(s5), max(c // 4, 5), r))
            rows["b_s100"].append(best_us(lambda: old.evaluate(s100), max(c // 40, 5), r))
            rows["b_ik"].append(best_us(lambda: old_ik(robot, X, q_mid), max(c // 4, 5), r))
            for s in (0.37, s5, s100):
                for a, b in zip(seg.evaluate(s), old.evaluate(s)):
                    diff = max(diff, float(np.abs(np.asarray(a) - np.asarray(b)).max()))
            diff = max(diff, float(np.abs(ik(robot, X, q_mid) - old_ik(robot, X, q_mid)).max()))
    med = {k: float(np.median(v)) for k, v in rows.items() if v}
    a = med["anchor"]
    print(f"== puma560, {args.segments} Cartesian lines; median over segments of the best of {r} x {c} calls")
    print(f"  anchor pin.computeFrameJacobian: {a:.2f} us = 1")
    for key, label in (("s1", "CartesianLine.evaluate(s), scalar"), ("s5", "CartesianLine.evaluate(s), 5 points"),
                       ("s100", "CartesianLine.evaluate(s), 100 points"), ("ik", "ik(robot, X, q_near) (OPW)")):
        line = f"  {label:40s} {med[key]:8.1f} us = {med[key] / a:7.1f} x anchor"
        if "py_" + key in med:
            b = med["py_" + key]
            line += f";  Pinocchio path: {b:6.1f} us = {b / a:6.1f} x anchor"
        if "b_" + key in med:
            b = med["b_" + key]
            line += f";  at {BEFORE}: {b:8.1f} us = {b / a:7.1f} x anchor;  speed-up {b / med[key]:5.1f} x"
        print(line)
    ar = med["rnea"]
    print(f"  anchor pin.rnea: {ar:.2f} us = 1")
    print(f"  {'DynamicsEvaluator.at, one point':40s} {med['dyn']:8.1f} us = {med['dyn'] / ar:7.1f} x anchor;  "
          f"Pinocchio path (3 rnea): {med['py_dyn']:6.1f} us = {med['py_dyn'] / ar:6.1f} x anchor;  "
          f"speed-up {med['py_dyn'] / med['dyn']:5.1f} x")
    print(f"  largest relative difference to the Pinocchio paths: evaluate {diff_py:.2e}, DT {diff_dyn:.2e}")
    if before is not None:
        print(f"  largest difference to the {BEFORE} results (q, f', f'', ik): {diff:.2e}")


if __name__ == "__main__":
    main()
