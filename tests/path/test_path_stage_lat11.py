"""The shortcuts of task lat11 decide and compute as the routes they bypass (main 8b5363f's, kept verbatim in
tests/path/lat11_reference.py), bit for bit.

* ``blend._clearly_within`` (the zone rule's "the radius is kept" decided on float chords): wherever it decides,
  ``_shrunk_radius`` on numpy's chords decides the same; near its bounds (and for NaN, inf, tiny radii) it leaves the
  rule to them; ``_cartesian_blend`` = the reference: transitions, reports and errors;
* ``LineCurve._from`` = ``LineCurve(np.array(p0), p1)``, and ``CartesianLine._lazy_after`` = the reference;
* the planner's (tvp) ``_phase_times_floats`` = the kernel ``_core.phase_times``; ``_times``, ``_same_floats`` and
  ``TVPPlanner._run`` = the references.
"""
import importlib
import math

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.path import CartesianLine, blend_transition
from pitom.path import cartesian as cart
from pitom.path.blend import blend_transition_from
from pitom.path.curves import LineCurve
from pitom.planning import _core

import lat11_reference as ref
from test_path_stage_lat8 import _bits, _pairs, _same_state

blend_mod = importlib.import_module("pitom.path.blend")  # (pitom.path.blend is also the function)
tvp = importlib.import_module("pitom.planning.tvp")

pytestmark = pytest.mark.portable  # (numpy's dots against float sums, within one environment: rerun in another)


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def _vectors(rng, n):
    """3-vectors of many scales and signs, with zeros, subnormals, huge, inf and NaN components."""
    special = [0.0, -0.0, 5e-324, 1e-160, 1e-155, 1e150, 1e154, 1e200, math.inf, -math.inf, math.nan]
    for _ in range(n):
        scale = 10.0 ** rng.uniform(-170, 170) if rng.random() < 0.7 else 10.0 ** rng.uniform(-3, 1)
        v = (rng.standard_normal(3) * scale).tolist()
        if rng.random() < 0.15:
            v[int(rng.integers(3))] = float(rng.choice(special))
        yield tuple(v)


def _norm(v):
    with np.errstate(over="ignore", invalid="ignore"):  # (huge components: inf, as in the blend)
        return float(blend_mod._norm(np.array(v)))


def test_zone_rule_decides_as_numpy():
    """_clearly_within(ρ, ca, cb) True only where _shrunk_radius on numpy's chords keeps ρ (and raises nothing); for
    radii well inside both half-chords it is True; at the knife edges (ρ = half a chord, ± ulps), tiny radii, NaN,
    inf it leaves the rule to numpy's chords."""
    rng = np.random.default_rng(1102)
    kept = edge = 0
    vs = list(_vectors(rng, 6000))
    for k in range(0, len(vs) - 1, 2):
        ca, cb = vs[k], vs[k + 1]
        na, nb = _norm(ca), _norm(cb)
        half = 0.5 * min(na, nb)
        radii = [float(rng.uniform(0, 1)) * half if math.isfinite(half) else 0.01, half, half * (1 - 1e-15),
                 half * (1 + 1e-15), float(np.nextafter(half, 0.0)), 1e-6, 0.9e-6, math.nan, math.inf, 0.02]
        for rho in radii:
            if not rho > 0.0:
                continue
            try:
                want = blend_mod._shrunk_radius(rho, na, nb, "m")
            except PathError:
                want = None
            if blend_mod._clearly_within(rho, ca, cb):
                kept += 1
                assert want == (rho, ""), (rho, ca, cb)
            else:
                edge += 1
                if want is not None and want[0] == rho and math.isfinite(half) and rho < 0.4 * min(na, nb):
                    assert rho < 1e-6 or not math.isfinite(na * nb), (rho, ca, cb)  # (left to numpy only there)
    assert kept > 1000 and edge > 1000


def _corners(puma, rng, count):
    """(seg_a, seg_b, zone, s_from) of L–L corners: zones well inside, at half a chord (± ulps: shrunk or not), larger
    (shrunk), tiny (refused), and the benchmark's 20 mm."""
    for a, b in _pairs(puma, rng, count):
        ca, cb = a._pos.length, b._pos.length
        half = 0.5 * min(ca, cb)
        for zone in (0.02, float(rng.uniform(0.05, 0.95)) * half, half, float(np.nextafter(half, 0.0)),
                     float(np.nextafter(half, 1.0)), 1.5 * half, 3.0 * max(ca, cb), 2e-7):
            yield a, b, zone, float(rng.uniform(0.0, 0.5))


def _blend_outcome(fn, a, b, zone, s_from=None):
    try:
        if s_from is None:
            return fn(a, b, zone, a.robot)
        return fn(a, b, zone, a.robot, s_from)
    except PathError as exc:
        return str(exc)


def test_blend_and_transition_as_reference(puma, monkeypatch):
    """_cartesian_blend = main's: the same transition (every attribute of its laws, its
    grid, segment array and evaluations), the same report fields, the same errors, with and without s_from; through
    blend_transition and blend_transition_from too."""
    rng = np.random.default_rng(1103)
    shrunk = errors = 0
    for a, b, zone, s_from in _corners(puma, rng, 12):
        for frm in (None, s_from):
            got = _blend_outcome(blend_mod._cartesian_blend, a, b, zone, frm)
            with monkeypatch.context() as m:
                m.setattr(blend_mod, "_cartesian_transition", ref.BLEND["_cartesian_transition"])
                want = _blend_outcome(ref.BLEND["_cartesian_blend"], a, b, zone, frm)
            if isinstance(want, str):
                errors += 1
                assert got == want
                continue
            (tg, rg), (tw, rw) = got, want
            shrunk += rw.reduced
            assert type(tg) is type(tw)
            assert sorted(vars(tg)) == sorted(vars(tw))
            for k in ("_pos", "_orient", "_grid_s", "_grid_q", "_prm", "translation_length", "length", "_branch"):
                _same_state(getattr(tg, k), getattr(tw, k), k)
            ss = np.linspace(0.0, 1.0, 7)
            for x, y in zip(tg.evaluate(ss), tw.evaluate(ss)):
                assert _bits(x) == _bits(y)
            for f in ("radius_requested", "radius_used", "reduced", "limited_by", "units", "s_cut_a", "s_cut_b", "kind",
                      "sd_factor_in", "sd_factor_out"):
                x, y = getattr(rg, f), getattr(rw, f)
                assert type(x) is type(y) and (x == y if not isinstance(x, float) else _bits(x) == _bits(y)), f
        tr, rp = blend_transition(a, b, 0.02, robot=puma)  # (the public routes on the new functions)
        tf, rf = blend_transition_from(a, b, 0.02, s_from, robot=puma)
        assert _bits(tr._prm) == _bits(tf._prm) and rp.s_cut_a == rf.s_cut_a
    assert shrunk > 10 and errors > 5


def test_line_from_floats():
    """LineCurve._from(p0, p1) = LineCurve(np.array(p0), p1): p0, d, length every bit, p1 the array given (a view
    stays a view), the overflow refusal's type and text."""
    rng = np.random.default_rng(1106)
    X = np.empty((4, 4))
    for v in list(_vectors(rng, 3000)) + [(0.0, 0.0, 0.0), (-0.0, 0.0, -0.0)]:
        p0 = tuple((rng.standard_normal(3) * float(rng.choice([1e-3, 1.0, 1e100]))).tolist())
        X[:3, 3] = v
        p1 = X[:3, 3]
        try:
            want = LineCurve(np.array(p0), p1)
        except PathError as exc:
            with pytest.raises(PathError) as got:
                LineCurve._from(p0, p1)
            assert str(got.value) == str(exc)
            continue
        got = LineCurve._from(p0, p1)
        assert list(vars(got)) == list(vars(want))
        assert got.p1 is p1 and want.p1 is p1
        for k in ("p0", "d", "length"):
            _same_state(getattr(got, k), getattr(want, k), k)


def test_lazy_after_as_reference(puma):
    """CartesianLine._lazy_after (its LineCurve from floats) = main's: the same segment, every attribute, and the same
    refusals (targets beyond 1e150 m, not finite, not a pose)."""
    rng = np.random.default_rng(1107)
    old = classmethod(ref.CART["_lazy_after"]).__get__(None, CartesianLine)
    opts = cart.lazy_options("CartesianLine", 201)
    n = 0
    for a, b in _pairs(puma, rng, 8, turn=False):
        end = cart._still_end(a)
        targets = [b.pose(1.0), b.pose(0.5)]
        far = b.pose(1.0)
        far[0, 3] = 1e151
        nan = b.pose(1.0)
        nan[1, 3] = math.nan
        bad = b.pose(1.0)
        bad[:3, :3] *= 1.1
        for X1 in targets + [far, nan, bad]:
            for zone in (0.0, 0.02, 0.5):
                outs = []
                for fn in (CartesianLine._lazy_after, old):
                    try:
                        outs.append(fn(puma, end, X1, a.q_end, opts, a._ctx, zone=zone))
                    except pitom.PitomError as exc:
                        outs.append((type(exc), str(exc)))
                got, want = outs
                if isinstance(want, tuple):
                    assert got == want
                    continue
                n += 1
                assert list(vars(got)) == list(vars(want))
                for k in vars(want):
                    if k in ("robot", "_ctx", "_kin", "_solver", "_opts", "_kargs"):
                        continue
                    _same_state(vars(got)[k], vars(want)[k], k)
                _same_state(got._kargs[2], want._kargs[2], "prm")
    assert n > 20


def test_phase_times_floats_as_kernel():
    """_phase_times_floats = the kernel _core.phase_times (every bit: zero, negative and NaN lengths, zero, negative,
    NaN and infinite speeds), and _times = main's (the kernel's route) on the same shapes."""
    rng = np.random.default_rng(1108)
    special = [0.0, -0.0, 5e-324, -1e-300, 1.0, 0.5, 1.0 - 1e-16, 2.0, 1e300, math.inf, -math.inf, math.nan]
    finite = 0
    for _ in range(30000):
        vals = [float(rng.choice(special)) if rng.random() < 0.2 else
                float(rng.uniform(-0.1, 1.1)) if rng.random() < 0.5 else float(rng.exponential(3.0)) for _ in range(5)]
        sd0, sdf, v, s_a, s_c = vals
        shv = [sd0, sdf, float(rng.uniform(0, 9)), float(rng.uniform(-9, 0)), v, s_a, s_c]
        want = _core.phase_times(np.array(shv))
        assert _bits(tvp._phase_times_floats(sd0, sdf, v, s_a, s_c)) == _bits(want)
        if math.isfinite(want[2]):
            finite += 1
            got, old = tvp._times(shv, tvp.RegionType.OTHER), ref.TVP["_times"](shv, tvp.RegionType.OTHER)
            assert _bits(got) == _bits(old)
    assert finite > 3000


def test_same_floats_as_reference():
    """_same_floats (a loop over the zeros' signs) = main's (all() of a generator): signed zeros, NaN, lengths."""
    rng = np.random.default_rng(1109)
    pool = [0.0, -0.0, 1.0, -1.0, math.nan, math.inf, 5e-324]
    nan = math.nan
    cases = [([0.0], [-0.0]), ([-0.0], [-0.0]), ([nan], [nan]), ([1.0, 0.0], [1.0, 0.0]), ([], []), ([0.0], [0.0, 1.0])]
    for _ in range(20000):
        a = [float(rng.choice(pool)) for _ in range(int(rng.integers(0, 8)))]
        b = list(a)
        if b and rng.random() < 0.5:
            k = int(rng.integers(len(b)))
            b[k] = float(rng.choice(pool))
        cases.append((a, b))
    for a, b in cases:
        assert tvp._same_floats(a, b) == ref.TVP["_same_floats"](a, b), (a, b)


def test_run_as_reference(puma, monkeypatch):
    """TVPPlanner._run (its _times in floats, _same_floats a loop) = main's: every field of the plans (the times, the
    shape, the report with its lowerings, the checkpoints and the KLC), both modes, lines and parts, from rest and
    between speeds (the dense guarantee's rescaled shapes, where _times runs, among them)."""
    from pitom.planning import PlannerMode, TVPPlanner

    rng = np.random.default_rng(1110)
    old = ref.TVP["_run"]
    times = tvp._times
    calls = []
    monkeypatch.setattr(tvp, "_times", lambda *a: calls.append(1) or times(*a))  # (the new route's _times: counted)
    for mode in (PlannerMode.GUARANTEED, PlannerMode.THESIS):
        planner = TVPPlanner(puma, mode=mode)
        for a, b in _pairs(puma, rng, 6, turn=None):
            for path in (a, b, a.sub(0.2, 0.9), b.sub(0.05, 1.0)):
                for sd0, sdf in ((0.0, 0.0), (float(rng.uniform(0, 30)), 0.0), (float(rng.uniform(0, 30)),
                                                                              float(rng.uniform(0, 30)))):
                    args = (path, tvp._boundary_speed("sd0", sd0), tvp._boundary_speed("sdf", sdf), math.inf)
                    got, want = planner._run(*args), old(planner, *args)
                    for f in ("duration", "t_a", "t_c", "t_f", "s_a", "s_c", "sd0", "sdf", "sd_cruise", "sdd_start",
                              "sdd_end", "checkpoint_s", "checkpoint_sd", "checkpoint_sdd", "checkpoint_torque"):
                        _same_state(getattr(got, f), getattr(want, f), f)
                    _same_state(got.klc._v, want.klc._v, "klc")
                    rg, rw = got.report, want.report
                    assert (rg.dynamics_evaluations, rg.path_evaluations, rg.region, rg.tuning, rg.verified) == \
                           (rw.dynamics_evaluations, rw.path_evaluations, rw.region, rw.tuning, rw.verified)
                    assert [vars(x) for x in rg.lowerings] == [vars(x) for x in rw.lowerings]
                    _same_state([rg.verify_torque_ratio, rg.verify_speed_ratio],
                                [rw.verify_torque_ratio, rw.verify_speed_ratio], "ratios")
    assert len(calls) > 5  # (the shapes the dense guarantee changed: their times by _times)
