"""Path distortion by a reference filter (thesis Section 4.1.2, Figure 4.4).

A filter averages present and past samples of the joint (or TCP) reference, so unless the path is a
straight line the filtered points leave the planned geometric path. This module measures by how
much: for each filtered TCP point, its Euclidean distance to the planned path, taken as the polyline
through the planned TCP samples (exact distance to the polyline: minimum over its segments of the
point-to-segment distance). On a sampled curve the polyline lies inside the curve by at most the
chord sagitta (R(1 − cos(Δθ/2)) on a circle of radius R sampled every Δθ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ShapingError

_CHUNK = 512


@dataclass(frozen=True)
class PathDistortion:
    """``distances`` [m] shape (M,): distance of each filtered point to the planned polyline;
    ``max`` and ``rms`` [m] over them."""

    distances: np.ndarray
    max: float
    rms: float


def _points(a, name: str) -> np.ndarray:
    try:
        a = np.asarray(a, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapingError(f"path_distortion: {name} must be numeric (N, 3), got {a!r:.60}") from exc
    if a.ndim != 2 or a.shape[0] == 0 or a.shape[1] == 0:
        raise ShapingError(f"path_distortion: {name} must have shape (N, 3), got {a.shape}")
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        i, j = bad[0]
        raise ShapingError(f"path_distortion: {name}[{i}, {j}] is {a[i, j]!r}")
    return a


def point_to_polyline(points, polyline) -> np.ndarray:
    """Distance [m] of each row of ``points`` (M, d) to the polyline through ``polyline`` (N, d),
    N ≥ 1 (one vertex: distance to the point)."""
    p = _points(points, "filtered")
    v = _points(polyline, "planned")
    if p.shape[1] != v.shape[1]:
        raise ShapingError(
            f"path_distortion: planned has {v.shape[1]} coordinates, filtered {p.shape[1]}"
        )
    if v.shape[0] == 1:
        return np.linalg.norm(p - v[0], axis=1)
    a, b = v[:-1], v[1:]
    ab = b - a
    ab2 = np.einsum("ij,ij->i", ab, ab)
    safe = np.where(ab2 > 0.0, ab2, 1.0)
    out = np.empty(p.shape[0])
    for start in range(0, p.shape[0], _CHUNK):
        q = p[start : start + _CHUNK]
        ap = q[:, None, :] - a[None, :, :]                       # (m, N-1, d)
        u = np.einsum("mnd,nd->mn", ap, ab) / safe
        u = np.where(ab2 > 0.0, np.clip(u, 0.0, 1.0), 0.0)
        diff = ap - u[:, :, None] * ab[None, :, :]
        out[start : start + _CHUNK] = np.sqrt(np.min(np.einsum("mnd,mnd->mn", diff, diff), axis=1))
    return out


def path_distortion(planned, filtered) -> PathDistortion:
    """Distortion of ``filtered`` TCP positions (M, 3) [m] from the path through ``planned`` TCP
    positions (N, 3) [m], sampled along the path in order (any common dimension works)."""
    d = point_to_polyline(filtered, planned)
    return PathDistortion(distances=d, max=float(np.max(d)), rms=float(np.sqrt(np.mean(d**2))))
