"""The ``pitom`` command line: ``pitom run PROGRAM``, ``pitom robot init FILE.urdf``, ``pitom robots``,
``pitom modes ROBOT``, ``pitom demo``, ``pitom study NAME``.

Conventions (every subcommand): ``pitom --version``; output paths (``--out``, ``--json``,
``--figures``) are checked before any work; a bad flag value is named with the value given;
exit codes 0 ok, 2 bad input, 3 safety stop (``pitom run``); waits longer than a second or two
show progress on stderr; tables fit 100 columns.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

from .errors import PitomError, shown

TABLE_WIDTH = 100


# ---------------------------------------------------------------------------- flag value types
def _number(flag: str, *, positive: bool = False, at_least: float | None = None, at_most: float | None = None,
            unit: str = "", inside: tuple[float, float] | None = None, above: float | None = None,
            below: float | None = None, integer: bool = False, why: str = ""):
    """An argparse type for a finite float (an int with ``integer``; in the open interval ``inside``, > ``above``,
    < ``below`` if given); the error names the flag and the value as typed (and ``why`` a lower bound, if given)."""

    def parse(text: str) -> float:
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            what = "an integer" if integer else "a number"
            raise argparse.ArgumentTypeError(f"{flag} needs {what}{unit and f' [{unit}]'}, got {shown(text)}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{flag} needs a finite number, got {shown(text)}")
        if positive and not v > 0:
            raise argparse.ArgumentTypeError(f"{flag} must be > 0{unit and ' ' + unit}, got {shown(text)}")
        if at_least is not None and v < at_least:
            raise argparse.ArgumentTypeError(f"{flag} must be >= {at_least:g}{unit and ' ' + unit}{why and f' ({why})'}, "
                                             f"got {shown(text)}")
        if at_most is not None and v > at_most:
            raise argparse.ArgumentTypeError(f"{flag} must be <= {at_most:g}{unit and ' ' + unit}, got {shown(text)}")
        if above is not None and not v > above:
            raise argparse.ArgumentTypeError(f"{flag} must be > {above:g}{unit and ' ' + unit}, got {shown(text)}")
        if below is not None and not v < below:
            raise argparse.ArgumentTypeError(f"{flag} must be < {below:g}{unit and ' ' + unit}, got {shown(text)}")
        if inside is not None and not inside[0] < v < inside[1]:
            raise argparse.ArgumentTypeError(f"{flag} must be > {inside[0]:g} and < {inside[1]:g}, got {shown(text)}")
        return v

    parse.__name__ = flag  # argparse names the type in its own messages
    return parse


# study flags that are physically positive (their modules declare them as plain floats)
_POSITIVE_STUDY_FLAGS = {"settle": "s", "bandwidth": "Hz", "zeta": "", "a": "", "following_error": "rad"}
# and their further bounds: a damping ratio of the poles asked (SPCGains.design: at most 1); the model error e scales
# the controllers' link inertia by 1 + e and their stiffness by 1 - e (studies/spc.py), both must stay > 0; the
# platform delay is a whole number of servo periods >= 0 (studies/spc.py PlatformDelay); the extra mode sits above
# the locked-motor frequency (ratio > 1) with a damping ratio in [0, 1) (pitom.sim.extramode.ExtraMode) — refused here
# naming the flag, not later by the classes naming themselves (user trial 3, F13). A study module's FLAG_BOUNDS adds
# its own (e.g. the --settle its measures need).
_STUDY_FLAG_BOUNDS = {"zeta": {"at_most": 1.0}, "model_error": {"inside": (-1.0, 1.0)},
                      "delay_samples": {"at_least": 0}, "extra_mode": {"above": 1.0},
                      "extra_mode_damping": {"at_least": 0.0, "below": 1.0}}


def _harden_study_flags(parser: argparse.ArgumentParser, bounds: dict | None = None) -> None:
    """Give a study's float and int options value checks that name the flag (`--settle -1` is refused at
    once, naming --settle and '-1', instead of failing inside the run); ``bounds``: the study's own, by dest
    (its module's FLAG_BOUNDS), on top of _STUDY_FLAG_BOUNDS."""
    for action in parser._actions:
        if action.type in (float, int) and action.option_strings:
            flag = action.option_strings[-1]
            unit = _POSITIVE_STUDY_FLAGS.get(action.dest)
            action.type = _number(flag, positive=unit is not None, unit=unit or "", integer=action.type is int,
                                  **_STUDY_FLAG_BOUNDS.get(action.dest, {}), **(bounds or {}).get(action.dest, {}))


# ---------------------------------------------------------------------------- output paths
def _writable_dir(path, option: str, create: bool = True) -> None:
    """Make sure ``path`` is (or, with ``create``, becomes) a writable folder, or raise PitomError naming ``option``."""
    p = Path(path)
    if p.exists() and not p.is_dir():  # (mkdir said only "File exists")
        raise PitomError(f"{option} {p}: is a file, not a folder; give a folder (e.g. {p.with_suffix('')}-out)")
    if create:
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise PitomError(f"{option} {p}: cannot create the folder: {exc.strerror or exc}") from None
    if not p.is_dir():
        raise PitomError(f"{option}: {p} is not an existing folder")
    if not os.access(p, os.W_OK):
        raise PitomError(f"{option}: the folder {p} is not writable")


def _not_an_input(args, option: str) -> None:
    """The file of ``option`` (``--json``) is none of the run's inputs (the program, the robot file), not the report
    it writes (``--out``/index.html) and not the ``--out`` folder or one above it: writing the record there would
    destroy it, or fail after the work."""
    target, out = Path(args.json).resolve(), Path(args.out).resolve()
    if target == out or target in out.parents:  # (it would be a folder once --out is made)
        raise PitomError(f"{option} {args.json}: is the --out folder or a folder above it; give the record a file "
                         f"name (e.g. {Path(args.out) / 'run.json'})")
    inputs = {"the program file": args.program, "the robot file": args.robot}
    taken = {what: Path(f) for what, f in inputs.items() if f and Path(f).exists()}  # (names of bundled ones: no file)
    taken["the report (--out/index.html)"] = Path(args.out) / "index.html"
    for what, f in taken.items():
        if f.resolve() == target:
            raise PitomError(f"{option} {args.json}: is {what}; give the record a file of its own "
                             f"(e.g. {Path(args.out) / 'run.json'})")


def _creatable_dir(path, option: str) -> None:
    """A folder that is writable or can be created (nothing made yet): the path is not a file and its nearest
    existing ancestor is a writable folder; else PitomError naming ``option``."""
    p = Path(path).resolve()
    if p.exists():
        _writable_dir(p, option, create=False)
        return
    a = p.parent
    while not a.exists():
        a = a.parent
    if not a.is_dir():
        raise PitomError(f"{option} {Path(path)}: cannot create the folder: {a} is a file")
    if not os.access(a, os.W_OK):
        raise PitomError(f"{option} {Path(path)}: cannot create the folder: {a} is not writable")


def _writable_file(path, option: str, example: str = "run.json") -> None:
    """A file that can be written: not a folder (the advice names ``example`` in it), in an existing writable
    folder."""
    p = Path(path)
    if p.is_dir():
        raise PitomError(f"{option} {p}: is a folder; give a file name (e.g. {p / example})")
    _writable_dir(p.resolve().parent, option, create=False)
    if p.exists() and not os.access(p, os.W_OK):
        raise PitomError(f"{option} {p}: the file is not writable")


# ---------------------------------------------------------------------------- progress
class _Heartbeat:
    """Elapsed time on stderr for work that cannot report its own progress (no silent waits), from ``after`` s on:
    on a terminal a tqdm counter redrawn every 0.5 s from a background thread; otherwise (a log file, a pipe, stderr
    merged with stdout) one whole line at ``after`` and every ``_LOG_EVERY`` s, so nothing is left without its
    newline."""

    def __init__(self, desc: str, after: float = 1.0):
        self.desc, self.after = desc, after
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        if self._stop.wait(self.after):
            return
        if not sys.stderr.isatty():
            t0 = time.perf_counter() - self.after
            while True:  # a line at ``after``, then one every _LOG_EVERY s
                print(f"{self.desc}: {time.perf_counter() - t0:.0f} s elapsed", file=sys.stderr, flush=True)
                if self._stop.wait(_LOG_EVERY):
                    return
        from tqdm import tqdm

        with tqdm(desc=self.desc, bar_format="{desc}: {elapsed}", file=sys.stderr, leave=False) as bar:
            while not self._stop.wait(0.5):
                bar.refresh()

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        return False


_LOG_EVERY = 10.0  # [s] between the progress lines written where stderr is not a terminal


class _RunProgress:
    """Progress over the simulated seconds of a ``pitom run`` (shown for runs longer than ~1 s): on a terminal a tqdm
    bar (cleared at the end); otherwise one whole line every ``_LOG_EVERY`` s of wall time (a bar redrawn with carriage
    returns in a log or a pipe never advanced past 0 % and left the summary glued to its last frame)."""

    def __init__(self):
        self.tty = sys.stderr.isatty()
        self.n = self.total = 0.0
        self.t0 = self.last = time.perf_counter()
        if self.tty:
            from tqdm import tqdm

            self.bar = tqdm(total=0.0, desc="simulating", unit="s sim", file=sys.stderr, delay=1.0, leave=False,
                            mininterval=0.5,
                            bar_format="{desc}: {percentage:3.0f}%|{bar:30}| {n:.1f}/{total:.1f} s simulated "
                                       "[{elapsed}<{remaining}]")

    def __call__(self, kind: str, value: float) -> None:
        if kind == "total":
            self.total = max(value, self.n)
            if self.tty:
                self.bar.total = self.total
                self.bar.refresh()
            return
        if self.n + value > self.total:  # the estimate was short
            self.total = self.n + value
            if self.tty:
                self.bar.total = self.total
        self.n += value
        if self.tty:
            self.bar.update(value)
            return
        now = time.perf_counter()
        if now - self.last >= _LOG_EVERY:
            self.last = now
            share = 100.0 * self.n / self.total if self.total > 0.0 else 100.0
            print(f"simulating: {share:3.0f}% ({self.n:.1f}/{self.total:.1f} s simulated, {now - self.t0:.0f} s "
                  f"elapsed)", file=sys.stderr, flush=True)

    def close(self):
        if self.tty:
            self.bar.close()


# ---------------------------------------------------------------------------- commands
def _cmd_robots(args) -> int:
    from .program.robotfile import wrapper_names
    from .robot import bundled_robots, load_robot, locked_motor_modes

    rows = []
    for name in bundled_robots():
        r = load_robot(name)
        f = locked_motor_modes(r, r.configuration("home")).frequencies
        rows.append([name, r.dof, ", ".join(f"{v:.2f}" for v in f[:3]), r.description])
    from .report.text import table

    width = TABLE_WIDTH - 3 * 2 - max(len(r[0]) for r in rows) - 3 - len("lowest modes at home [Hz]")
    for r in rows:
        if len(r[3]) > width:
            r[3] = r[3][: width - 3] + "..."
    print(table(["robot", "dof", "lowest modes at home [Hz]", "description"], rows, width=TABLE_WIDTH))
    wrappers = wrapper_names()
    if wrappers:
        print(f"URDF wrappers (need `pip install 'pitom[urdf]'`): {', '.join(wrappers)}")
    return 0


def _cmd_modes(args) -> int:
    from .program.robotfile import resolve_robot
    from .robot import locked_motor_modes

    r = resolve_robot(args.robot, "ROBOT")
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


def _cmd_study(args) -> int:
    from .report.text import rows_table

    if args.json:
        _writable_file(args.json, "--json")
    if getattr(args, "figures", None):
        _writable_dir(args.figures, "--figures")
    if hasattr(args, "cases") and not [c for c in str(args.cases).split(",") if c.strip()]:
        raise PitomError(f"--cases must name at least one case, got {args.cases!r}")
    if not _kernels_cached():
        print("(first run: compiling the numba kernels, about 40 s once)", file=sys.stderr, flush=True)
    with _Heartbeat(f"pitom study {args.study_name}: running"):
        rows = args.study_module.run(args)
    if not rows:
        raise PitomError(f"study {args.study_name} produced no rows")
    print(rows_table(rows, width=TABLE_WIDTH, key="case" if "case" in rows[0] else None))
    if args.json:  # (after the table: a failure to write names --json, the rows are on screen)
        _write_json(args.json, {"study": args.study_name, "rows": rows})
        print(f"rows written to {args.json}")
    return 0


def _parse_speeds(text: str) -> tuple:
    vals = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            v = float(part)
        except ValueError:
            raise PitomError(f"--speeds needs TCP speeds in mm/s separated by commas, got {shown(text)} ({shown(part)})") from None
        if not (math.isfinite(v) and v > 0):
            raise PitomError(f"--speeds: every speed must be finite and > 0 mm/s, got {shown(part)} in {shown(text)}")
        vals.append(1e-3 * v)
    if not vals:
        raise PitomError(f"--speeds must list at least one speed in mm/s, got {shown(text)}")
    return tuple(vals)


def _parse_schemes(text: str) -> tuple:
    from .job import SCHEMES

    if text.strip() == "all":
        return tuple(SCHEMES)
    names = [s.strip() for s in text.split(",") if s.strip()]
    if not names:
        raise PitomError(f"--scheme must name a scheme ({', '.join(SCHEMES)} or all), got {shown(text)}")
    for n in names:
        if n not in SCHEMES:
            raise PitomError(f"--scheme: unknown scheme {n!r} in {text!r} (known: {', '.join(SCHEMES)}, all)")
    return tuple(dict.fromkeys(names))


def _parse_prefilter(text):
    if text is None:
        return None
    if text.strip() == "auto":
        return "auto"
    try:
        v = float(text)
    except ValueError:
        raise PitomError(f"--prefilter must be 'auto' or a double-SMA length in ms, got {shown(text)}") from None
    if not (math.isfinite(v) and v >= 4):
        raise PitomError(f"--prefilter: the double-SMA length must be >= 4 ms (two trajectory periods), got {shown(text)}")
    return 1e-3 * v


def _write_json(path, record) -> None:
    """The run's record to ``--json``; a failure to write (a full disk, a file system refusing it) names the flag."""
    import json

    try:
        with open(path, "w") as fh:
            json.dump(record, fh, indent=2)
    except OSError as exc:
        raise PitomError(f"--json {path}: the record could not be written: {exc.strerror or exc}") from None


DEFAULT_PROGRAM = "chapter5"
DEFAULT_SPEEDS = "100,500,1000"  # [mm/s] the Chapter 5 experiment's, used with the default program


def _cmd_run(args) -> int:
    from . import __version__
    from .job import RunOptions, plan_job, run_job
    from .job.record import build_record, failure_record
    from .program import load_program
    from .program.robotfile import resolve_robot

    # every input and output checked before the work (a --json inside --out is checked once --out exists)
    _creatable_dir(args.out, "--out")
    page = Path(args.out) / "index.html"
    if page.is_dir() or (page.exists() and not os.access(page, os.W_OK)):
        raise PitomError(f"--out {args.out}: its index.html is {'a folder' if page.is_dir() else 'not writable'}; "
                         "the report is written there")
    if args.json:
        _not_an_input(args, "--json")
        if Path(args.json).resolve().parent != Path(args.out).resolve():
            _writable_file(args.json, "--json")
    program_arg = args.program or DEFAULT_PROGRAM
    # the Chapter 5 experiment's speeds with the bundled chapter5, given by name or left out
    default = args.program is None or (args.program == DEFAULT_PROGRAM and not Path(args.program).exists())
    speeds_text = args.speeds if args.speeds is not None else (DEFAULT_SPEEDS if default else None)
    options = RunOptions(
        schemes=_parse_schemes(args.scheme),
        speeds=None if speeds_text is None else _parse_speeds(speeds_text),
        prefilter=_parse_prefilter(args.prefilter),
        torque_scale=args.torque_scale,
        settle=args.settle,
        following_error=args.following_error,
        max_sim_time=args.max_sim_time,
    )
    program = load_program(program_arg)
    robot = resolve_robot(args.robot)
    from .job.pipeline import check_simulated_time
    from .program.compile import compile_program

    compile_program(program, robot)  # targets reachable, zones possible: before any output
    n_moves = sum(1 for i in program.instructions if i.kind != "WaitTime")
    speeds = "the program's speeds" if options.speeds is None else \
        ", ".join(f"{1e3 * v:g}" for v in options.speeds) + " mm/s"
    print(f"pitom run: {program.name} ({n_moves} moves) on {robot.name}; {', '.join(options.schemes)}; {speeds}",
          flush=True)
    if not _kernels_cached():
        print("(first run: compiling the numba kernels, about 40 s once)", file=sys.stderr, flush=True)
    wall0 = time.perf_counter()
    # the plans at every speed and the simulated time they need: before any output (a path that cannot be followed,
    # a motion or a pre-filter too long to simulate are errors here, with nothing written)
    runs = plan_job(program, robot, options)
    check_simulated_time(runs, options)
    _writable_dir(args.out, "--out")  # created only once the inputs are known good, before the simulations
    if args.json:
        _writable_file(args.json, "--json")
    bar = _RunProgress()
    try:
        result = run_job(program, robot, options, progress=bar, runs=runs)
    except (PitomError, KeyboardInterrupt) as exc:  # after the plans (e.g. --prefilter auto finding no filter, or
        bar.close()  # Ctrl-C during the simulations): keep them and the error
        why = str(exc) if isinstance(exc, PitomError) else "interrupted (Ctrl-C) during the simulations"
        record = failure_record(program, robot, options, runs, why, program_arg=program_arg,
                                robot_arg=args.robot, version=__version__, wall_time=time.perf_counter() - wall0)
        from .report.run_report import write_failure_report

        report = write_failure_report(record, args.out)
        if args.json:
            _write_json(args.json, record)
        print(f"report of the failed run: {report}" + (f"   record: {args.json}" if args.json else ""), file=sys.stderr)
        raise
    finally:
        bar.close()
    record = build_record(result, program_arg=program_arg, robot_arg=args.robot, version=__version__)
    from .report.run_report import write_report

    failed = None
    if args.json:  # the record first: it is the data (the report is drawn from it); both are tried
        try:
            _write_json(args.json, record)
        except PitomError as exc:
            failed = exc
    try:
        report = write_report(result, record, args.out)
    except OSError as exc:
        raise PitomError(f"--out {args.out}: the report could not be written: {exc.strerror or exc}"
                         + (f" (the record is in {args.json})" if args.json and failed is None else "")) from None
    if failed is not None:
        raise PitomError(f"{failed} (the report is in {report})")
    print(summary_text(result, record))
    print(f"report: {report}" + (f"   record: {args.json}" if args.json else ""))
    return result.exit_code


def summary_text(result, record) -> str:
    """The one-screen summary of a run in plain words."""
    from .report.text import table

    lines = []
    rows = []
    for r, rec in zip(result.runs, record["runs"]):
        for c, crec in zip(r.cases, rec["cases"]):
            m = crec["metrics"]

            def f(key, digits):
                v = m.get(key)
                return "-" if v is None else f"{v:.{digits}f}"

            rows.append([r.label, c.scheme.name + ("" if c.completed else " STOP"), f("cycle_time_s", 3),
                         f("path_dev_max_mm", 3), f("path_dev_corner_mm", 3), f("vibration_mm", 4),
                         f("motor_err_max_mrad", 3), f"{m['torque_peak_pct']:.0f} (j{m['torque_peak_joint']})"])
    lines.append(table(["speed", "scheme", "cycle [s]", "dev. [mm]", "at corners", "vibr. [mm]", "motor [mrad]",
                        "torque %"], rows, width=TABLE_WIDTH))
    lines.append("cycle: until the reference rests at the last target; dev.: largest distance of the tool from "
                 "the planned path while moving (at corners: within two zone radii of a waypoint); vibr.: tool "
                 "oscillation after the stop; motor: commanded minus measured motor position; torque %: peak motor "
                 "torque as a share of its limit (and its joint).")
    pf = []
    for name, p in record["prefilter"].items():
        s = f"{name} {1e3 * p['total_s']:.0f} ms"
        if "tried" in p:
            s += f" (auto: residual vibration {p['vibration_mm']:.3f} mm < {p['threshold_mm']:g} mm)"
        pf.append(s)
    lines.append("pre-filter (double moving average): " + "; ".join(pf))
    plan = ", ".join(f"{r.label} {1e3 * r.planning_time:.0f} ms" for r in result.runs)
    first = ", ".join(f"{1e3 * r.first_planning_time:.0f}" for r in result.runs)
    lines.append(f"planning time (warm): {plan}; first call, kernels loaded or compiled: {first} ms")
    for r, c in result.stopped:
        lines.append(f"SAFETY STOP: {c.scheme.name} at {r.label}: {c.stop_reason} at t = {c.stop_time:.3f} s "
                     f"({c.stop_message})")
    for n in record["notes"][:5]:
        lines.append(f"note: {n}")
    if len(record["notes"]) > 5:
        lines.append(f"({len(record['notes']) - 5} more notes in the report)")
    return "\n".join(_wrap(line) for line in lines)


def _wrap(line: str) -> str:
    import textwrap

    if "\n" in line or len(line) <= TABLE_WIDTH:
        return line
    return textwrap.fill(line, TABLE_WIDTH, subsequent_indent="  ")


def _cmd_robot_init(args) -> int:
    from .program.robotfile import skeleton

    urdf = Path(args.urdf)
    out = Path(args.output) if args.output else urdf.with_suffix(".toml")
    _writable_file(out, "-o", example=urdf.with_suffix(".toml").name)  # (a folder first: --force would not help)
    if out.exists() and not args.force:
        raise PitomError(f"-o {out}: the file exists; pass --force to overwrite it")
    text = skeleton(urdf, name=args.name)
    out.write_text(text)
    n = text.count("ASSUMPTION")
    print(f"wrote {out}: {args.name or urdf.stem} wrapping {urdf.name}; {n} numbers marked ASSUMPTION "
          f"(drives the URDF does not give) — review them, then: pitom run PROGRAM --robot {out}")
    return 0


def _cmd_demo(args) -> int:
    from .demo import demo_argv

    _writable_dir(args.out, "--out")
    return _cmd_run(build_parser().parse_args(demo_argv(args.out)))


def _kernels_cached() -> bool:
    """Whether numba's on-disk cache of the planner core exists (written next to the module on first use)."""
    pkg = Path(__file__).resolve().parent
    return any((pkg / "planning" / "__pycache__").glob("_core.*.nbi"))


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    p = argparse.ArgumentParser(prog="pitom", description="Path-invariant, time-optimal motion for elastic-joint robots")
    p.add_argument("--version", action="version", version=f"pitom {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sp = sub.add_parser("run", help="run a robot program through motion, pre-filter, servo and elastic plant; "
                                    "write an HTML report",
                        description="Run a robot program (RAPID-like text, TOML or JSON; docs/programs.md). "
                                    "Without PROGRAM: the thesis' Chapter 5 experiment (chapter5 at 100, 500, "
                                    "1000 mm/s). Exit codes: 0 ok, 2 bad input, 3 safety stop.")
    sp.add_argument("program", nargs="?", help="program file, or a bundled program name (default: chapter5)")
    sp.add_argument("--robot", default="puma560", help="bundled robot name, 'ur5', or a robot TOML file (default puma560)")
    sp.add_argument("--scheme", default="conventional,proposed",
                    help="conventional, proposed, fspc, comma-separated, or all (default conventional,proposed)")
    sp.add_argument("--speeds", help="TCP speeds in mm/s, comma-separated, replacing the program's "
                                     "(default for chapter5: 100,500,1000)")
    sp.add_argument("--prefilter", help="'auto' (the shortest double SMA that leaves no residual vibration) or its "
                                        "length in ms (default: each scheme's own, 160 / 80 ms)")
    sp.add_argument("--torque-scale", type=_number("--torque-scale", positive=True, at_most=1.0), default=0.8,
                    help="share of the torque limits the planner may use (default 0.8)")
    sp.add_argument("--settle", type=_number("--settle", at_least=0.3, unit="s"), default=0.6,
                    help="time simulated after the reference stops [s] (default 0.6)")
    sp.add_argument("--following-error", type=_number("--following-error", positive=True, unit="rad"), default=0.05,
                    help="safety stop: the largest servo following error on any joint, |motor setpoint - motor|/r "
                         "(the rigid scheme: |reference - motor/r|) [rad] (default 0.05)")
    sp.add_argument("--max-sim-time", type=_number("--max-sim-time", positive=True, unit="s"), default=600.0,
                    help="the most time the run may simulate, all cases and the auto search together [s] (default "
                         "600); checked before any output")
    sp.add_argument("--out", default="pitom-run", help="folder of the report index.html (default pitom-run)")
    sp.add_argument("--json", metavar="FILE", help="also write every metric, the robot, options, program hash as JSON")
    sp.set_defaults(func=_cmd_run)

    sp = sub.add_parser("robot", help="robot files")
    rsub = sp.add_subparsers(dest="robot_command", required=True, metavar="ROBOT_COMMAND")
    ri = rsub.add_parser("init", help="write a robot TOML skeleton wrapping a URDF (assumed drives marked)")
    ri.add_argument("urdf", help="the URDF file")
    ri.add_argument("-o", "--output", help="the TOML to write (default: next to the URDF, .toml)")
    ri.add_argument("--name", help="the robot's name (default: the URDF's file name)")
    ri.add_argument("--force", action="store_true", help="overwrite an existing file")
    ri.set_defaults(func=_cmd_robot_init)

    sp = sub.add_parser("robots", help="list the bundled robots")
    sp.set_defaults(func=_cmd_robots)
    sp = sub.add_parser("modes", help="locked-motor link modes (4.8) of a robot at a configuration")
    sp.add_argument("robot", help="bundled robot name or path to a robot TOML file")
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--q", type=_number("--q", unit="rad"), nargs="+", help="joint configuration [rad]")
    g.add_argument("--config", default="home", help="named configuration (default: home)")
    sp.set_defaults(func=_cmd_modes)
    sp = sub.add_parser("demo", help="the default job: the Chapter 5 experiment (= pitom run --out demo-out)")
    sp.add_argument("--out", default="demo-out", help="folder of the report (default demo-out)")
    sp.set_defaults(func=_cmd_demo)
    from .studies import available

    sp = sub.add_parser("study", help="reproduce one of the thesis' experiments")
    studies = sp.add_subparsers(dest="study_name", required=True, metavar="STUDY")
    for name, mod in sorted(available().items()):
        st = studies.add_parser(name, help=getattr(mod, "DESCRIPTION", ""))
        st.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
        if hasattr(mod, "configure"):
            mod.configure(st)
        _harden_study_flags(st, getattr(mod, "FLAG_BOUNDS", None))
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
