"""Path distortion (Figure 4.4): distance of filtered TCP points to the planned polyline."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pitom.shaping import (
    DoubleSma, Ei, ShapingError, Sma, Zv, ZvSma, path_distortion, point_to_polyline,
)

T = 0.002


def test_point_to_polyline_known_cases():
    poly = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    pts = np.array([
        [0.5, 0.2, 0.0],    # above the first segment
        [-1.0, 0.0, 0.0],   # before the start: distance to the first vertex
        [1.5, 0.5, 0.0],    # beside the second segment
        [2.0, 2.0, 0.0],    # past the end
        [0.5, 0.0, 0.3],    # out of plane
    ])
    np.testing.assert_allclose(point_to_polyline(pts, poly), [0.2, 1.0, 0.5, math.sqrt(2), 0.3], atol=1e-15)
    # one vertex and repeated vertices
    np.testing.assert_allclose(point_to_polyline(pts[:1], poly[:1]), [math.hypot(0.5, 0.2)], atol=1e-15)
    np.testing.assert_allclose(point_to_polyline(pts, np.repeat(poly, 2, axis=0)),
                               point_to_polyline(pts, poly), atol=1e-15)


def test_point_to_polyline_against_dense_resampling():
    """Independent check: nearest point of a densely resampled polyline (upper bound that converges
    to the exact distance within half the resampling step)."""
    rng = np.random.default_rng(9)
    poly = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    pts = rng.normal(size=(600, 3)) * 3 + poly.mean(axis=0)   # > one chunk of 512
    u = np.linspace(0, 1, 401)[:, None]
    dense = np.vstack([a + u * (b - a) for a, b in zip(poly[:-1], poly[1:])])
    step = max(np.linalg.norm(b - a) for a, b in zip(poly[:-1], poly[1:])) / 400
    brute = np.min(np.linalg.norm(pts[:, None, :] - dense[None, :, :], axis=2), axis=1)
    exact = point_to_polyline(pts, poly)
    assert np.all(exact <= brute + 1e-12)
    assert np.all(brute - exact <= step / 2 + 1e-12)


def _circle(R, duration, period):
    """Planar circle of radius R [m] traversed once, rest to rest, with a smooth-start time law
    (cycloidal: s = t/τ − sin(2πt/τ)/2π), sampled at the period."""
    t = np.arange(0.0, duration + period / 2, period)
    s = t / duration - np.sin(2 * np.pi * t / duration) / (2 * np.pi)
    phi = 2 * np.pi * s
    return np.column_stack([R * np.cos(phi), R * np.sin(phi), np.zeros_like(phi)])


def test_distortion_grows_with_filter_time_on_a_circle():
    R = 0.05
    planned = _circle(R, 1.0, T)
    # the shapers serve here as filters of growing length, not tuned to a mode: their detuning by
    # the 2 ms grid at 20–40 Hz (residual up to 6 %) is accepted knowingly
    loose = {"grid_tolerance": math.inf}
    for family in (
        [Sma(T, w) for w in (0.01, 0.02, 0.05, 0.1)],
        [Zv(T, f, **loose) for f in (40.0, 20.0, 10.0, 5.0)],
        [ZvSma(T, f, **loose) for f in (40.0, 20.0, 10.0)],
        [DoubleSma(T, w) for w in (0.01, 0.02, 0.04)],
        [Ei(T, f, **loose) for f in (30.0, 15.0, 7.5)],
    ):
        d = [path_distortion(planned, f.apply(planned, settle=True)) for f in family]
        maxes = [x.max for x in d]
        rms = [x.rms for x in d]
        assert all(b > 1.5 * a for a, b in zip(maxes, maxes[1:])), (family[0].name, maxes)
        assert all(b > a for a, b in zip(rms, rms[1:]))
        assert all(x.max >= x.rms > 0 for x in d)


def test_distortion_on_a_circle_matches_the_filter_gain():
    """At constant angular speed Ω the filtered circle has radius R|H(Ω)|, so each steady-state point
    lies R(1 − |H|) inside — up to the polyline's sagitta R(1 − cos(Δφ/2))."""
    R, Omega = 0.05, 2 * np.pi * 1.5       # 1.5 rev/s
    t = np.arange(0.0, 2.0, T)
    phi = Omega * t
    planned = np.column_stack([R * np.cos(phi), R * np.sin(phi), np.zeros_like(phi)])
    sagitta = R * (1 - math.cos(Omega * T / 2))
    for f in (Sma(T, 0.05), Zv(T, 8.0), ZvSma(T, 10.0), DoubleSma(T, 0.03)):
        filtered = f.apply(planned)
        d = path_distortion(planned, filtered).distances[f.length + 1 :]
        gain = abs(f.frequency_response(Omega / (2 * np.pi)))
        expect = R * (1 - gain)
        assert np.all(np.abs(d - expect) <= sagitta + 1e-12), f.name
        assert expect > 10 * sagitta


def test_bad_input():
    with pytest.raises(ShapingError, match=r"\(N, 3\)"):
        path_distortion(np.zeros(3), np.zeros((2, 3)))
    with pytest.raises(ShapingError, match="coordinates"):
        path_distortion(np.zeros((4, 3)), np.zeros((2, 2)))
    x = np.zeros((4, 3))
    x[2, 1] = np.nan
    with pytest.raises(ShapingError, match=r"filtered\[2, 1\]"):
        path_distortion(np.zeros((4, 3)), x)
    with pytest.raises(ShapingError, match="planned"):
        path_distortion(np.zeros((0, 3)), np.zeros((2, 3)))
