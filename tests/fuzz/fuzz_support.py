"""Hypothesis strategies for the fuzz properties of tests/fuzz (issue 10, item 4).

* :func:`robot_files`: a bundled robot TOML (or the URDF-backed test robot) mutated one to three times
  — lines deleted, values replaced by values of another TOML type, numbers replaced by extreme ones,
  arrays shortened, junk inserted — and then possibly damaged as bytes (another encoding, a foreign
  byte, a flipped byte, a truncation).
* :func:`joint_line_args`, :func:`joint_bezier_args`, :func:`cartesian_args`: arguments of the path
  constructors, mostly near valid ones (so the checks beyond the argument types are reached) and
  otherwise of the wrong type, shape or magnitude.

The property every test checks is :func:`within_contract`: the call returns or raises a PitomError,
nothing else, in less than :data:`TIME_LIMIT` seconds (a contract of the library's input handling,
not a benchmark: the calls take milliseconds, the limit is a generous bound that a call that loops
or builds an absurd grid breaks by orders of magnitude).
"""

from __future__ import annotations

import json
import math
import re
import time
from functools import lru_cache
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import pitom
from pitom.errors import PitomError
from pitom.robot.ik import IKMethod

TIME_LIMIT = 1.0  # s, per example (call and the checks on its result)
LIB = Path(pitom.__file__).parent / "robot" / "library"
DATA = Path(__file__).parent.parent / "data"

# CI (`make test`) runs FAST examples per property, `make test-slow` SLOW; derandomized: the same examples
# on every run and machine (hypothesis draws them from a seed fixed by the test's name)
FAST, SLOW = 60, 2000


def weighted(*pairs):
    """One of the strategies, drawn with the given integer weights: weighted((3, a), (1, b)) is a 3 times in 4
    (st.one_of ignores repeated strategies, so weights go through an index)."""
    index = [i for i, (w, _) in enumerate(pairs) for _ in range(w)]
    return st.sampled_from(index).flatmap(lambda i: pairs[i][1])


def fuzz_settings(max_examples: int):
    return settings(max_examples=max_examples, derandomize=True, database=None, deadline=None, print_blob=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


def within_contract(call, *args, **kwargs):
    """call(*args, **kwargs) → (result or None, the PitomError or None); asserts it took < TIME_LIMIT.
    Any other exception propagates (and fails the property).

    The time is the wall-clock time (time.perf_counter). A call over the limit passes only if this
    process spent less than a quarter of the limit on the CPU meanwhile: the machine, not the call, took
    the time (a loaded 2-core CI machine stalls a 5 ms robot load for a second now and then, measured);
    a call that loops or builds an absurd grid burns the CPU and fails."""
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        out, err = call(*args, **kwargs), None
    except PitomError as exc:
        out, err = None, exc
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    assert wall < TIME_LIMIT or cpu < 0.25 * TIME_LIMIT, (
        f"{getattr(call, '__name__', call)} took {wall:.3f} s ({cpu:.3f} s CPU) (contract: < {TIME_LIMIT} s)")
    return out, err


@lru_cache(maxsize=None)
def robot(name: str):
    return pitom.load_robot(name)


# ---------------------------------------------------------------------------------------------- robot files
BASES = {name: (LIB / f"{name}.toml").read_text(encoding="utf-8") for name in ("planar2", "puma560", "heavy6")}
BASES["planar2_urdf"] = (DATA / "planar2_urdf.toml").read_text(encoding="utf-8")
URDF_TEXT = (DATA / "planar2.urdf").read_text(encoding="utf-8")

EXTREME_NUMBERS = ("1e300", "-1e300", "1e-300", "5e-324", "0", "-0.0", "nan", "inf", "-inf", "1e6", "-1e20", "1e20",
                   "1" + "0" * 400, "-1", "1.7976931348623157e308", "2e-3", "12345678901234567890")
_KEY_LINE = re.compile(r'^(\s*"?[\w.\-]+"?\s*=\s*)(.+)$')
_NUMBER = re.compile(r"(?<![\w.])[-+]?\d+(\.\d+)?([eE][-+]?\d+)?(?![\w.])")


def _toml(value) -> str:
    """A TOML literal for a Python value (int, float, bool, str, list, dict)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string (JSON's escapes are TOML's)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return "{" + ", ".join(f"k{i} = {_toml(v)}" for i, v in enumerate(value.values())) + "}"


_scalars = st.one_of(st.integers(-(10**25), 10**25), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                     st.text(max_size=6), st.sampled_from([0, 1, -1, 0.5, 1e300, "dh", "urdf", "planar2.urdf"]))
toml_values = st.recursive(_scalars, lambda inner: st.one_of(st.lists(inner, max_size=7),
                                                             st.dictionaries(st.text(max_size=3), inner, max_size=3)),
                           max_leaves=12)
_index = st.integers(0, 10**6)  # taken modulo the number of candidates (shrinks towards the first)

text_mutations = st.one_of(
    st.tuples(st.just("delete"), _index),
    st.tuples(st.just("value"), _index, toml_values),
    st.tuples(st.just("number"), _index, _index, st.sampled_from(EXTREME_NUMBERS)),
    st.tuples(st.just("shorten"), _index),
    st.tuples(st.just("insert"), _index, st.sampled_from(["[drive]", "[x]", "a = 1", "[[limits]]", "= 3", '"', "[",
                                                          "gear_ratio = [1.0, 1.0]", "type = \"urdf\"",
                                                          "[provenance]\nsources = true"])),
)
byte_damage = weighted(
    (8, st.just(("none",))),
    (1, st.tuples(st.just("encode"), st.sampled_from(["utf-16", "utf-32", "utf-8-sig"]))),
    (1, st.tuples(st.just("byte"), _index, st.integers(0x80, 0xFF))),
    (1, st.tuples(st.just("flip"), _index, st.integers(0, 7))),
    (1, st.tuples(st.just("truncate"), _index)),
)


def _mutate(text: str, m) -> str:
    lines = text.split("\n")
    kind = m[0]
    if kind == "delete":
        del lines[m[1] % len(lines)]
    elif kind in ("value", "shorten"):
        keyed = [i for i, ln in enumerate(lines) if _KEY_LINE.match(ln)]
        i = keyed[m[1] % len(keyed)]
        head, value = _KEY_LINE.match(lines[i]).groups()
        if kind == "value":
            lines[i] = head + _toml(m[2])
        elif "," in value:  # drop the last element of the array (and close the brackets left open)
            prefix = value[: value.rfind(",")]
            lines[i] = head + prefix + "]" * max(prefix.count("[") - prefix.count("]"), 0)
    elif kind == "number":
        numbered = [i for i, ln in enumerate(lines) if _KEY_LINE.match(ln) and _NUMBER.search(_KEY_LINE.match(ln).group(2))]
        i = numbered[m[1] % len(numbered)]
        head, value = _KEY_LINE.match(lines[i]).groups()
        found = list(_NUMBER.finditer(value))
        hit = found[m[2] % len(found)]
        lines[i] = head + value[: hit.start()] + m[3] + value[hit.end():]
    elif kind == "insert":
        lines.insert(m[1] % (len(lines) + 1), m[2])
    return "\n".join(lines)


def _damage(data: bytes, d) -> bytes:
    kind = d[0]
    if kind == "encode":
        return data.decode("utf-8").encode(d[1])
    if kind == "byte":
        i = d[1] % (len(data) + 1)
        return data[:i] + bytes([d[2]]) + data[i:]
    if kind == "flip":
        i = d[1] % len(data)
        return data[:i] + bytes([data[i] ^ (1 << d[2])]) + data[i + 1:]
    if kind == "truncate":
        return data[: d[1] % (len(data) + 1)]
    return data


@st.composite
def robot_files(draw):
    """(name of the base file, the mutated file's bytes, the mutations) — a robot file damaged as above."""
    name = draw(st.sampled_from(sorted(BASES)))
    mutations = draw(st.lists(text_mutations, min_size=1, max_size=3))
    text = BASES[name]
    for m in mutations:
        text = _mutate(text, m)
    damage = draw(byte_damage)
    return name, _damage(text.encode("utf-8"), damage), (mutations, damage)


urdf_numbers = st.lists(st.tuples(_index, st.sampled_from(EXTREME_NUMBERS[:12] + ("abc", "", "1 2"))), min_size=1,
                        max_size=3)


def mutate_urdf(edits) -> str:
    """The test URDF with some of its numeric attribute values replaced by extreme or malformed ones."""
    text = URDF_TEXT
    for i, new in edits:
        found = list(re.finditer(r'(?<==")[-+0-9.eE ]+(?=")', text))
        hit = found[i % len(found)]
        text = text[: hit.start()] + new + text[hit.end():]
    return text


# ---------------------------------------------------------------------------------------------- path arguments
BAD_OBJECTS = (None, "0.5", b"1", True, 1 + 2j, {}, object(), [], [[]], [1.0, "a"], [[0.0], [0.0, 1.0]], math.nan,
               math.inf, 1e308, 5e-324, np.array([1 + 1j, 0.0]), np.zeros((2, 2, 2)), "planar2")
coords = st.floats(-3.0, 3.0)
extreme_coords = st.one_of(st.sampled_from([0.0, -0.0, 1e-13, 1e3, -1e3, 1e6, 1e308, -1e308, 5e-324, math.nan, math.inf]),
                           st.floats(allow_nan=True, allow_infinity=True))


def vectors(n: int):
    """(n,) vectors: 70 % plain coordinates, 10 % with an extreme or non-finite one, 20 % of the wrong
    length, a numpy array of another kind, or not a vector at all."""
    good = st.lists(coords, min_size=n, max_size=n)
    extreme = st.tuples(good, st.integers(0, n - 1), extreme_coords).map(lambda t: t[0][: t[1]] + [t[2]] + t[0][t[1] + 1:])
    wrong = st.one_of(st.lists(coords, min_size=0, max_size=n + 2), good.map(lambda v: np.array(v, dtype=object)),
                      st.sampled_from(BAD_OBJECTS))
    return weighted((7, good), (1, extreme), (2, wrong))


def _near(base, scale):
    return st.lists(st.floats(-scale, scale), min_size=len(base), max_size=len(base)).map(
        lambda d: (np.asarray(base, float) + np.asarray(d)).tolist())


ROBOT_CHOICES = (None, "planar2", "puma560")


@st.composite
def joint_line_args(draw):
    """(q0, q1, robot) for JointLine: the robot None, a Robot or not a robot at all."""
    which = draw(st.sampled_from(ROBOT_CHOICES + ("not a robot",)))
    rob = robot(which) if which in ("planar2", "puma560") else (None if which is None else draw(st.sampled_from(BAD_OBJECTS)))
    n = rob.dof if rob is not None and not isinstance(rob, str) and hasattr(rob, "dof") else draw(st.integers(1, 6))
    q0 = draw(weighted((3, _near(np.zeros(n), 2.5)), (1, vectors(n))))
    near = isinstance(q0, list) and len(q0) == n and all(isinstance(x, float) and abs(x) < 1e3 for x in q0)
    q1 = draw(weighted((3, _near(q0, 1.0)), (1, vectors(n)))) if near else draw(vectors(n))
    return q0, q1, rob


@st.composite
def joint_bezier_args(draw):
    """(ctrl_pts, robot) for JointBezier: 0 to 5 control points of a dof-vector, or a bad object."""
    which = draw(st.sampled_from(ROBOT_CHOICES))
    rob = robot(which) if which else None
    n = rob.dof if rob is not None else draw(st.integers(1, 6))
    k = draw(st.sampled_from([3, 3, 3, 4, 4, 4, 0, 1, 2, 5]))
    start = draw(_near(np.zeros(n), 2.0))
    rows = [start] + [draw(weighted((8, _near(start, 1.0)), (1, vectors(n)))) for _ in range(max(k - 1, 0))]
    ctrl = draw(weighted((8, st.just(rows[:k])), (1, st.just(rows[:k]).map(lambda r: np.array(r, dtype=object))),
                         (1, st.sampled_from(BAD_OBJECTS))))
    return ctrl, rob


_OPTION_VALUES = {
    "check_points": weighted((4, st.integers(3, 400)), (1, st.integers(-3, 2)),
                             (1, st.sampled_from([2.5, True, "201", None, math.nan, 201.0]))),
    "singular_tol": weighted((4, st.floats(0, 1)), (1, st.sampled_from([0.0, -1.0, math.nan, math.inf, "a", 1e-300]))),
    "rotation_length": weighted((4, st.floats(0, 10)), (1, st.sampled_from([0.0, -0.1, math.inf, None, 1e300]))),
    "start_tol": weighted((4, st.floats(0, 1)), (1, st.sampled_from([0.0, math.nan, 1e300]))),
    "method": st.sampled_from(list(IKMethod) + ["auto", "dls", "analytic", "opw", 3, None]),
}
_options_drawn = st.lists(st.sampled_from(sorted(_OPTION_VALUES)), max_size=3, unique=True).flatmap(
    lambda keys: st.fixed_dictionaries({k: _OPTION_VALUES[k] for k in keys}))
cartesian_options = weighted((9, _options_drawn), (1, _options_drawn.map(lambda o: {**o, "bogus": 1})))


@st.composite
def poses(draw, rob, q):
    """A TCP pose near fk(q) (planar2: a position (3,)), sometimes not a pose at all."""
    X = rob.fk(np.asarray(q, float))
    kind = draw(st.sampled_from(["fk", "fk", "fk", "moved", "scaled", "bad"]))
    if kind == "moved":
        X = X.copy()
        X[:3, 3] += np.asarray(draw(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3)))
    elif kind == "scaled":
        X = X.copy()
        X[draw(st.integers(0, 3)), draw(st.integers(0, 3))] *= draw(st.sampled_from([1 + 1e-9, -1.0, 1e300, 0.0, math.nan]))
    elif kind == "bad":
        return draw(st.one_of(st.sampled_from(BAD_OBJECTS), vectors(3), vectors(16)))
    return X[:3, 3].copy() if rob.dof == 2 else X


@st.composite
def cartesian_args(draw, kind: str):
    """(robot, positional arguments after robot, options) for CartesianLine ("line"), CartesianArc ("arc"),
    CartesianBezier ("bezier"): the poses near fk of a configuration inside the range and of one near it."""
    rob = robot(draw(st.sampled_from(["planar2", "puma560"])))
    lo, hi = np.maximum(rob.limits.q_min, -3.0), np.minimum(rob.limits.q_max, 3.0)
    u = np.asarray(draw(st.lists(st.floats(0.05, 0.95), min_size=rob.dof, max_size=rob.dof)))
    q0 = lo + u * (hi - lo)
    q1 = q0 + np.asarray(draw(st.lists(st.floats(-0.6, 0.6), min_size=rob.dof, max_size=rob.dof)))
    qm = 0.5 * (q0 + q1) + np.asarray(draw(st.lists(st.floats(-0.3, 0.3), min_size=rob.dof, max_size=rob.dof)))
    X0, X1 = draw(poses(rob, q0)), draw(poses(rob, q1))
    q_start = draw(weighted((4, st.just(q0)), (1, st.just(q0.tolist())), (1, vectors(rob.dof))))
    point = weighted((4, st.just(rob.fk(qm)[:3, 3])), (1, vectors(3)))
    if kind == "line":
        args = (X0, X1, q_start)
    elif kind == "arc":
        args = (X0, draw(point), X1, q_start)
    else:
        inner = draw(weighted((4, st.lists(point, min_size=1, max_size=2)), (1, st.lists(point, min_size=0, max_size=3)),
                              (1, st.sampled_from(BAD_OBJECTS))))
        args = (X0, X1, inner, q_start)
    opts = draw(cartesian_options)
    if opts.get("method") in (IKMethod.DLS, "dls"):
        # DLS solves each check point by Newton (0.5 ms a pose, docs/paths.md): 201 points are 0.1-0.3 s,
        # within the contract but not by the margin a loaded machine needs; fewer points test the same code
        opts["check_points"] = draw(st.integers(3, 60))
    return rob, args, opts


s_values = st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, 1.0, -1e-12, 1.0 + 1e-12, math.nan, "0.5", None, 2]),
                     st.lists(st.floats(0.0, 1.0), min_size=0, max_size=6).map(np.array))


def check_evaluation(seg, s) -> None:
    """seg.evaluate(s): shapes (dof,) or (N, dof) and finite values, or a PitomError (any other
    exception fails). Assumes s came from :data:`s_values`."""
    out, err = within_contract(seg.evaluate, s)
    if err is None:
        assert len(out) == 3
        for a in out:
            assert a.shape[-1] == seg.dof and np.all(np.isfinite(a)), (type(seg).__name__, s, a)
