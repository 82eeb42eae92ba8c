"""The Cartesian blend's points in floats (task bez2, pitom.path.blend): ``_tcp_floats`` and ``_point_tangent`` give the
floats of the array routes they replace (``_tcp_point``, ``_pos_point``: a line's p0 + s d, an arc's chord form and
tangent), bit for bit, on seeded lines and arcs at scales 1e-3–1e2 m (and far from the origin), at the ends, the cuts and
inside."""
from __future__ import annotations

import importlib

import numpy as np
import pytest

from pitom.path.curves import ArcCurve, BezierCurve, LineCurve

blend = importlib.import_module("pitom.path.blend")


def _curves():
    rng = np.random.default_rng(3112)
    out = []
    for scale in (1e-3, 0.1, 1.0, 1e2):
        for _ in range(15):
            off = rng.normal(size=3) * 10.0 ** rng.integers(-2, 4)
            out.append(LineCurve(off + scale * rng.normal(size=3), off + scale * rng.normal(size=3)))
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            v = np.cross(u, rng.normal(size=3))
            v /= np.linalg.norm(v)
            r = scale * rng.uniform(0.1, 2.0)
            phi0 = rng.uniform(-np.pi, np.pi)
            c = off + scale * rng.normal(size=3)
            start = c + r * (np.cos(phi0) * u + np.sin(phi0) * v)
            out.append(ArcCurve(c, u, v, r, rng.uniform(-2 * np.pi, 2 * np.pi), phi0, start=start))
    out.append(BezierCurve(rng.normal(size=(4, 3))))
    return out


S = (0.0, 1.0, 0.5, 1e-3, 1.0 - 1e-3, 0.1234567, 0.987654321)


@pytest.mark.portable
def test_points_and_tangents_are_the_arrays_floats():
    for pos in _curves():
        for s in S:
            assert np.array(blend._tcp_floats(pos, s)).tobytes() == blend._tcp_point(pos, s).tobytes()
            p, d = blend._point_tangent(pos, s)
            p_ref, d_ref = blend._pos_point(pos, s)
            assert p.tobytes() == np.asarray(p_ref).tobytes() and d.tobytes() == np.asarray(d_ref).tobytes()
