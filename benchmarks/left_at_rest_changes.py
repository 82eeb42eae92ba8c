"""How far issue 11 leftovers' at-rest changes (items 4, 5) move results while moving: this tree's
DoubleSma.derivatives and ElasticFeedforward (damped models) against a base ref's (default ``main``), on a
MoveJ through the double SMA on planar2-vertical D = [200, 50] and heavy6 D = 200 N·m·s/rad.

Usage: .venv/bin/python benchmarks/left_at_rest_changes.py [REF]
Prints the largest differences while the reference moves (not a timing)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import pitom
from pitom.control import ElasticFeedforward, TrajectoryReference
from pitom.motion import MoveJ, plan_motion
from pitom.shaping import DoubleSma


def _old(ref, rel, name, pkg):
    src = subprocess.run(["git", "show", f"{ref}:{rel}"], check=True, capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp()) / f"{name}.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location(f"{pkg}.{name}", path)
    mod = importlib.util.module_from_spec(spec)
    mod.__package__ = pkg
    spec.loader.exec_module(mod)
    return mod


def main(ref="main"):
    ff_old = _old(ref, "pitom/control/feedforward.py", "_ff_base", "pitom.control")
    ma_old = _old(ref, "pitom/shaping/moving_average.py", "_ma_base", "pitom.shaping")
    for name, damping in (("planar2-vertical", [200.0, 50.0]), ("heavy6", [200.0] * 6)):
        r = pitom.load_robot(name).with_drive(damping=damping)
        q0 = r.configurations["qn" if "qn" in r.configurations else next(iter(r.configurations))]
        step = np.where(np.arange(r.dof) % 2 == 0, 0.2, -0.15)
        tr = plan_motion(r, q0, [MoveJ(q0 + step, 0.6)])
        ref_new = TrajectoryReference(tr, filter=DoubleSma(0.002, 0.05, 0.03))
        a, b = ElasticFeedforward(r), ff_old.ElasticFeedforward(r)
        dq = du = dqd = 0.0
        T = 0.0004
        for i in range(int(ref_new.rest_time / T)):
            t = i * T
            s = ref_new.sample(t)
            if not np.any(s.qd):
                continue
            ma, mb = a.at(s, t - s.t), b.at(s, t - s.t)
            dq = max(dq, np.abs(ma.q_m - mb.q_m).max() / np.abs(mb.q_m).max())
            dqd = max(dqd, np.abs(ma.qd_m - mb.qd_m).max())
            du = max(du, np.abs(ma.u_ff - mb.u_ff).max())
        print(f"{name} D={damping}: feedforward while moving (the same reference): max relative Δq_m {dq:.2e}, "
              f"max |Δq̇_m| {dqd:.2e} rad/s, max |Δu_ff| {du:.2e} N·m")
        t = np.arange(int(np.ceil(tr.duration / 0.002)) + 60) * 0.002
        q = tr.at_time(np.minimum(t, tr.duration))[0]
        dn = DoubleSma(0.002, 0.05, 0.03).derivatives(q)
        do = ma_old.DoubleSma(0.002, 0.05, 0.03).derivatives(q)
        same = all(np.array_equal(dn[i], do[i]) for i in range(3))
        print(f"{name}: DoubleSma.derivatives max |Δq⁽³⁾| {np.abs(dn[3] - do[3]).max():.2e}, |Δq⁽⁴⁾| "
              f"{np.abs(dn[4] - do[4]).max():.2e} (peak |q⁽⁴⁾| {np.abs(do[4]).max():.3g}); q, q̇, q̈ bit for bit: {same}")


if __name__ == "__main__":
    main(*sys.argv[1:])
