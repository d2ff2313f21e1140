"""Support polygon and the signed distance of the ZMP to its edge.

* Single support: the stance sole's rectangle (``robot.sole_rectangle`` placed by the sole frame's pose).
* Double support: the convex hull of both soles' corners (Andrew's monotone chain on the 8 corners).
* Flight: no polygon (NaN vertices, zero count).

The signed distance is positive inside (the ZMP stability margin, the distance to the nearest edge) and negative
outside (minus the Euclidean distance to the polygon); NaN where the polygon or the point is undefined. Computed in
one compiled pass over the samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["SupportPolygon", "support_polygon", "signed_distance", "distance_sample", "hull_sample", "MAX_VERTICES"]

MAX_VERTICES = 8


@dataclass(frozen=True, eq=False)
class SupportPolygon:
    """Support polygons for samples (N, T).

    Attributes:
        vertices: (N, T, 8, 2) counter-clockwise vertices [m], NaN-padded after ``count``.
        count: (N, T) number of vertices (0 in flight, 4 single support, ≤ 8 double support).
        center: (N, T, 2) reference centre used by J_h: the stance sole centre, or the midpoint of both sole
            centres in double support [m]; NaN in flight.
    """

    vertices: np.ndarray
    count: np.ndarray
    center: np.ndarray


@njit(cache=True, nogil=True)
def hull_sample(i, sole_pos, sole_rot, local, use, verts, count, pts, hull):  # pragma: no cover - numba
    """Support polygon of sample ``i`` into ``verts[i]``, ``count[i]``; ``pts`` (8, 2), ``hull`` (17, 2) scratch."""
    n = 0
    for s in range(2):
        if use[i, s]:
            for c in range(4):  # corner = sole origin + R · local corner, projected on the floor
                for r in range(2):
                    pts[n, r] = (sole_pos[i, s, r] + sole_rot[i, s, r, 0] * local[c, 0]
                                 + sole_rot[i, s, r, 1] * local[c, 1] + sole_rot[i, s, r, 2] * local[c, 2])
                n += 1
    for v in range(8):
        verts[i, v, 0] = np.nan
        verts[i, v, 1] = np.nan
    if n == 0:
        count[i] = 0
        return
    for a in range(n):  # a non-finite corner (a pose of nan or inf) has no polygon; its comparisons below would
        if not (np.isfinite(pts[a, 0]) and np.isfinite(pts[a, 1])):  # never pop, and the hull would overrun verts
            count[i] = 0
            return
    # insertion sort by (x, y)
    for a in range(1, n):
        x = pts[a, 0]
        y = pts[a, 1]
        b = a - 1
        while b >= 0 and (pts[b, 0] > x or (pts[b, 0] == x and pts[b, 1] > y)):
            pts[b + 1, 0] = pts[b, 0]
            pts[b + 1, 1] = pts[b, 1]
            b -= 1
        pts[b + 1, 0] = x
        pts[b + 1, 1] = y
    k = 0
    for a in range(n):  # lower hull
        while k >= 2 and ((hull[k - 1, 0] - hull[k - 2, 0]) * (pts[a, 1] - hull[k - 2, 1])
                          - (hull[k - 1, 1] - hull[k - 2, 1]) * (pts[a, 0] - hull[k - 2, 0])) <= 0:
            k -= 1
        hull[k, 0] = pts[a, 0]
        hull[k, 1] = pts[a, 1]
        k += 1
    lo = k + 1
    for a in range(n - 2, -1, -1):  # upper hull
        while k >= lo and ((hull[k - 1, 0] - hull[k - 2, 0]) * (pts[a, 1] - hull[k - 2, 1])
                           - (hull[k - 1, 1] - hull[k - 2, 1]) * (pts[a, 0] - hull[k - 2, 0])) <= 0:
            k -= 1
        hull[k, 0] = pts[a, 0]
        hull[k, 1] = pts[a, 1]
        k += 1
    k = min(k - 1, MAX_VERTICES)  # the last point repeats the first; at most 8 corners even if products overflow
    for v in range(k):
        verts[i, v, 0] = hull[v, 0]
        verts[i, v, 1] = hull[v, 1]
    count[i] = k


@njit(cache=True, nogil=True)
def _hull_kernel(sole_pos, sole_rot, local, use, verts, count):  # pragma: no cover - numba
    pts = np.empty((8, 2))
    hull = np.empty((17, 2))
    for i in range(sole_pos.shape[0]):
        hull_sample(i, sole_pos, sole_rot, local, use, verts, count, pts, hull)


@njit(cache=True, nogil=True)
def distance_sample(verts, count, i, px, py):  # pragma: no cover - numba
    """Signed distance of (px, py) to the polygon of sample ``i`` (NaN if either is undefined)."""
    n = count[i]
    if n < 3 or not (np.isfinite(px) and np.isfinite(py)):
        return np.nan
    inside = True
    d_line = np.inf
    d_seg = np.inf
    for v in range(n):
        ax = verts[i, v, 0]
        ay = verts[i, v, 1]
        w = (v + 1) % n
        ex = verts[i, w, 0] - ax
        ey = verts[i, w, 1] - ay
        ll = np.sqrt(ex * ex + ey * ey)
        if ll <= 0.0:
            continue
        cr = (ex * (py - ay) - ey * (px - ax)) / ll  # > 0: left of a CCW edge, i.e. inside
        if cr < 0.0:
            inside = False
        d_line = min(d_line, cr)
        t = ((px - ax) * ex + (py - ay) * ey) / (ll * ll)
        t = min(1.0, max(0.0, t))
        dx = px - (ax + t * ex)
        dy = py - (ay + t * ey)
        d_seg = min(d_seg, np.sqrt(dx * dx + dy * dy))
    return d_line if inside else -d_seg


@njit(cache=True, nogil=True)
def _distance_kernel(verts, count, point, out):  # pragma: no cover - numba
    for i in range(verts.shape[0]):
        out[i] = distance_sample(verts, count, i, point[i, 0], point[i, 1])


def support_polygon(
    sole_pos: np.ndarray,
    sole_rot: np.ndarray,
    contact: np.ndarray,
    rectangle: tuple[float, float, float, float],
    sole_center: np.ndarray | None = None,
) -> SupportPolygon:
    """Support polygon of each sample.

    Args:
        sole_pos: (N, T, 2, 3) sole frame origins [m]. sole_rot: (N, T, 2, 3, 3) their rotations.
        contact: (N, T, 2) bool [left, right]. rectangle: ``robot.sole_rectangle`` (x_min, x_max, y_min, y_max)
            in the sole frame [m]. sole_center: (N, T, 2, 3) sole centres [m] (default: rectangle centre).
    """
    x0, x1, y0, y1 = rectangle
    local = np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]])
    shape = contact.shape[:-1]
    m = int(np.prod(shape))
    verts = np.empty((m, MAX_VERTICES, 2))
    count = np.empty(m, dtype=np.int64)
    use = np.ascontiguousarray(contact, dtype=np.bool_).reshape(m, 2)
    _hull_kernel(np.ascontiguousarray(sole_pos, dtype=np.float64).reshape(m, 2, 3),
                 np.ascontiguousarray(sole_rot, dtype=np.float64).reshape(m, 2, 3, 3), local, use, verts, count)
    if sole_center is None:
        sole_center = sole_pos + sole_rot @ np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0])
    c = sole_center[..., :2]
    w = np.asarray(contact, dtype=float)
    nc = w[..., 0] + w[..., 1]
    center = (w[..., 0, None] * c[..., 0, :] + w[..., 1, None] * c[..., 1, :]) / np.where(nc > 0, nc, 1.0)[..., None]
    center[nc == 0] = np.nan
    return SupportPolygon(verts.reshape(*shape, MAX_VERTICES, 2), count.reshape(shape), center)


def signed_distance(polygon: SupportPolygon, point: np.ndarray) -> np.ndarray:
    """(N, T) signed distance [m] of ``point`` (N, T, 2) to the polygon edge: > 0 inside, < 0 outside, NaN if
    either is undefined."""
    shape = polygon.count.shape
    m = int(np.prod(shape))
    out = np.empty(m)
    _distance_kernel(
        np.ascontiguousarray(polygon.vertices).reshape(m, MAX_VERTICES, 2),
        np.ascontiguousarray(polygon.count).reshape(m),
        np.ascontiguousarray(point, dtype=np.float64).reshape(m, 2),
        out,
    )
    return out.reshape(shape)
