"""The ``pitom`` command line: ``pitom robots``, ``pitom modes ROBOT``, ``pitom demo``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from .errors import PitomError


def _cmd_robots(args) -> int:
    from .robot import bundled_robots, load_robot, locked_motor_modes

    print(f"{'robot':<10} {'dof':>3}  lowest locked-motor modes at 'home' [Hz]  description")
    for name in bundled_robots():
        r = load_robot(name)
        f = locked_motor_modes(r, r.configuration("home")).frequencies
        modes = ", ".join(f"{v:.2f}" for v in f[:3])
        print(f"{name:<10} {r.dof:>3}  {modes:<40}  {r.description}")
    return 0


def _cmd_modes(args) -> int:
    from .robot import load_robot, locked_motor_modes

    r = load_robot(args.robot)
    if args.q is not None:
        q = np.array(args.q, dtype=float)
        if q.shape != (r.dof,):
            raise PitomError(f"--q needs {r.dof} values for {r.name}, got {q.size}")
        where = "q = " + np.array2string(q, precision=4)
        lo, hi = r.limits.q_min, r.limits.q_max
        for j in np.flatnonzero((q < lo) | (q > hi)):
            print(f"pitom: note: joint {j + 1} at {q[j]:.4g} rad is outside its range [{lo[j]:.4g}, {hi[j]:.4g}] rad",
                  file=sys.stderr)
    else:
        q = r.configuration(args.config)
        where = f"configuration '{args.config}'"
    m = locked_motor_modes(r, q)
    print(f"{r.name}: locked-motor link modes (4.8) at {where}")
    print(f"{'mode':>4} {'f [Hz]':>10}  dominant joint  shape (normalized)")
    for i, f in enumerate(m.frequencies):
        shape = m.shapes[:, i] / np.max(np.abs(m.shapes[:, i]))
        print(f"{i + 1:>4} {f:>10.3f}  {int(np.argmax(np.abs(shape))) + 1:>14}  {np.array2string(shape, precision=3)}")
    return 0


def _cmd_demo(args) -> int:
    from .demo import run_demo

    _writable_dir(args.out, "--out")  # before the run, not after it
    print("pitom demo: puma560, TCP half circle of 50 mm in a vertical plane from home, rest to rest, time-optimal",
          flush=True)
    if not _kernels_cached():
        print("(first run: compiling the numba kernels of the planner, path and plant, about 40 s once; "
              "later runs take a few seconds)", flush=True)
    res = run_demo(out=args.out)
    print(f"path: CartesianArc, {1e3 * res.path_length:.1f} mm of TCP travel; lowest mode (4.8) {res.first_mode:.2f} Hz")
    print(f"plan: online TVP (5.2), {res.plan_duration:.3f} s, {res.dynamics_evaluations} dynamics and "
          f"{res.jacobian_evaluations} Jacobian evaluations")
    print("servo 2.5 kHz, reference 500 Hz, elastic plant (3.1):")
    print(f"  {'scheme':<34} {'cycle [s]':>9} {'path err [mm]':>13} {'vibration [mm]':>14} {'motor err [mrad]':>16}")
    for c in res.cases:
        print(f"  {c.label:<34} {c.cycle_time:>9.3f} {1e3 * c.path_error:>13.3f} {1e3 * c.vibration:>14.4f} "
              f"{1e3 * c.motor_error:>16.3f}" + ("" if c.completed else f"  stopped: {c.message}"))
    print("path err: TCP distance to the programmed half circle while moving; vibration: residual TCP "
          "oscillation after the stop")
    for f in res.figures:
        print(f"figure: {f}")
    return 0


def _cmd_study(args) -> int:
    import json

    from .studies import format_table

    if args.json:
        _writable_dir(Path(args.json).resolve().parent, "--json", create=False)
    rows = args.study_module.run(args)
    print(format_table(rows))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"study": args.study_name, "rows": rows}, fh, indent=2)
        print(f"rows written to {args.json}")
    return 0


def _kernels_cached() -> bool:
    """Whether numba's on-disk cache of the planner core exists (written next to the module on first use)."""
    pkg = Path(__file__).resolve().parent
    return any((pkg / "planning" / "__pycache__").glob("_core.*.nbi"))


def _writable_dir(path, option: str, create: bool = True) -> None:
    """Make sure ``path`` is (or, with ``create``, becomes) a writable folder, or raise PitomError naming ``option``."""
    p = Path(path)
    if create:
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise PitomError(f"{option} {p}: cannot create the folder: {exc.strerror or exc}") from None
    if not p.is_dir():
        raise PitomError(f"{option}: {p} is not an existing folder")
    if not os.access(p, os.W_OK):
        raise PitomError(f"{option}: the folder {p} is not writable")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pitom", description="Path-invariant, time-optimal motion for elastic-joint robots")
    sub = p.add_subparsers(dest="command", required=True)
    sp = sub.add_parser("robots", help="list the bundled robots")
    sp.set_defaults(func=_cmd_robots)
    sp = sub.add_parser("modes", help="locked-motor link modes (4.8) of a robot at a configuration")
    sp.add_argument("robot", help="bundled robot name or path to a robot TOML file")
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--q", type=float, nargs="+", help="joint configuration [rad]")
    g.add_argument("--config", default="home", help="named configuration (default: home)")
    sp.set_defaults(func=_cmd_modes)
    sp = sub.add_parser("demo", help="the main job on the embedded default (puma560 half circle, two schemes)")
    sp.add_argument("--out", default="demo-out", help="folder for the figures (default demo-out)")
    sp.set_defaults(func=_cmd_demo)
    from .studies import available

    sp = sub.add_parser("study", help="reproduce one of the thesis' experiments")
    studies = sp.add_subparsers(dest="study_name", required=True)
    for name, mod in sorted(available().items()):
        st = studies.add_parser(name, help=getattr(mod, "DESCRIPTION", ""))
        st.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
        if hasattr(mod, "configure"):
            mod.configure(st)
        st.set_defaults(func=_cmd_study, study_module=mod)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except PitomError as exc:
        print(f"pitom: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. a figure or JSON file that cannot be written
        print(f"pitom: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
