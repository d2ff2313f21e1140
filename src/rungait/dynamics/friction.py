"""Friction-moment limit of a flat rectangular sole (half length X, half width Y), three models.

* ``"rigid"`` — **a rigid flat sole on its contact points** (default). The sole rests on the robot's floor contact
  points r_i (``robot.mjcf.sole_contact``: the centres of an nx × ny grid of equal cells, each with a torsional
  friction length k_t chosen so that a centred load gives exactly the uniform-pressure limit below). A rigid plate
  on equally compliant points carries the normal-force shares of least squares that put the centre of pressure
  at the CoP c and stay non-negative,

      p_i = max(0, λ₀ + λ_x x_i + λ_y y_i),   Σ p_i = 1,   Σ p_i r_i = c,

  (the points under the raised side lift off; this is also what MuJoCo's regularised soft contact converges to,
  tested). Spinning about its CoP, point i resists with μ p_i F_z √(|r_i − c|² + k_t²) (an elliptic cone with a
  torsional coefficient μ k_t), so

      |M_z about the foot's CoP| ≤ μ F_z κ(c),   κ(c) = Σ p_i √(|r_i − c|² + k_t²),

  κ = k (37.1 mm for the default robot) at the centre, falling to 0.57 k at (40, 10) mm from it and to 0.49 k in the
  middle of the front row of points; a CoP between the points' hull and the sole's edge is taken on the hull, and
  outside the sole κ = 0 (it tips). This is the model of the physics engine's plant and of a rubber pad
  under a stiff foot, and the one the optimiser uses: the pivot model below over-estimates the limit by up to 2×
  just where running gaits need it, with the ZMP near the toe (docs/simulation.md).
* ``"pivot"`` — **uniform pressure, pivoting about the sole centre**. With the normal force F_z spread
  evenly over the sole and the sole starting to spin about its centre, every element resists with μ p dA at lever
  r, so the largest yaw moment is

      |M_z| ≤ μ F_z k,   k = (1/A) ∫ r dA = (1/3)[d + X²/(2Y)·ln((Y + d)/X) + Y²/(2X)·ln((X + d)/Y)],  d = √(X²+Y²),

  the mean distance of the sole's points from its centre (k = 31.2 mm for a 0.10 × 0.06 m sole).
* ``"cwc"`` — **contact wrench cone**, Caron, Pham & Nakamura, "Stability of surface contacts for humanoid
  robots: closed-form formulae of the contact wrench cone for rectangular support areas", ICRA 2015. With the
  wrench at the sole centre in the sole frame (f, τ):

      τ_max =  μ(X+Y) f_z − |Y f_x + μ τ_x| − |X f_y + μ τ_y|,
      τ_min = −μ(X+Y) f_z + |Y f_x − μ τ_x| + |X f_y − μ τ_y|.

  It is exact for four corner contacts with linearised (pyramid) friction, so it accounts for the CoP and for the
  friction the tangential force already uses; with f_x = f_y = 0 and the CoP at the centre it is μ(X+Y)F_z.

**Why the rigid model is the default** (it was ``pivot`` up to 2026-12-16). The pivot model depends only on F_z
and is exact for a centred load on a uniformly pressed sole, but a real flat sole does not keep a uniform pressure
when its CoP moves towards the toe: part of it unloads, and the remaining points sit nearer the CoP. Planned with
the pivot limit, the nominal gait needs μ = 0.47 not to spin, but in MuJoCo it spins on every floor below
μ ≈ 0.9. The rigid model's critical friction predicts that (0.84). The CWC's optimum concentrates the pressure at
the corners, which neither a compliant pad nor MuJoCo's contact does, and it allows 2.6× the pivot limit at the
centre; it is kept for comparison. The tangential force's own use of friction is checked separately by the
``friction_cone`` constraint.

**Double support**: the limit is the sum of the two soles' own limits, each with its share of the wrench
(:mod:`rungait.dynamics.contact`). This ignores the extra resistance from the lever arm between the two feet, so
it is conservative.

Bounds are returned on M_z *about the ZMP* (the yaw moment of docs/model.md §8): for the CWC a centre
moment τ_z becomes M_z = Σ_i [τ_z,i + ((c_i − p) × f_i)_z], so each foot's bounds shift by that lever term.
Soles are taken as flat (sole z axis = world z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from ..config import PARALLEL_MIN_SAMPLES
from ..errors import ConfigError
from ..robot.mjcf import SoleContact
from ..robot.model import rectangle_mean_distance

__all__ = [
    "DEFAULT_FRICTION_MODEL",
    "FRICTION_MODELS",
    "FrictionBounds",
    "cwc_yaw_bounds",
    "friction_moment_limit",
    "pivot_radius",
    "rigid_sole_pressure",
    "rigid_sole_yaw_radius",
    "rigid_yaw_bounds",
]

FRICTION_MODELS = ("rigid", "pivot", "cwc")
DEFAULT_FRICTION_MODEL = "rigid"
_INSET = 1e-7  # [m] a CoP on the points' hull is moved this far inside (the pressure is then a line load)


def pivot_radius(half_x: float, half_y: float) -> float:
    """Mean distance k [m] of the points of a 2X × 2Y rectangle from its centre (closed form)."""
    return rectangle_mean_distance(half_x, half_y)


def cwc_yaw_bounds(
    force: np.ndarray, torque: np.ndarray, mu: float, half_x: float, half_y: float
) -> tuple[np.ndarray, np.ndarray]:
    """Caron et al. (ICRA 2015) bounds (τ_min, τ_max) on the yaw moment at the sole centre [N·m].

    Args:
        force: (…, 3) contact force in the sole frame [N]. torque: (…, 3) moment about the sole centre, sole
            frame [N·m]. mu: friction coefficient. half_x, half_y: sole half sizes X, Y [m].
    """
    fx, fy, fz = force[..., 0], force[..., 1], force[..., 2]
    tx, ty = torque[..., 0], torque[..., 1]
    X, Y = half_x, half_y
    tmax = mu * (X + Y) * fz - np.abs(Y * fx + mu * tx) - np.abs(X * fy + mu * ty)
    tmin = -mu * (X + Y) * fz + np.abs(Y * fx - mu * tx) + np.abs(X * fy - mu * ty)
    return tmin, tmax


@njit(cache=True, nogil=True)
def _shares(points, cx, cy, lam, p):  # pragma: no cover - numba
    """Rigid-plate pressure shares p (P,) [-] for a CoP (cx, cy) [m] inside the points' bounding box, by a
    semismooth Newton iteration on the dual of min ½‖p‖² s.t. Σ p_i (1, x_i, y_i) = (1, cx, cy), p ≥ 0 (strictly
    convex: p_i = max(0, λ·a_i) at its optimum), with step halving whenever the dual objective
    φ(λ) = ½Σ max(0, λ·a_i)² − λ·(1, cx, cy) rises. ``lam`` (3,) holds the start (the previous sample's multipliers)
    and returns them; returns False if the iteration did not settle (the shares are then the last iterate's)."""
    n = points.shape[0]
    f_prev = np.inf
    s0 = s1 = s2 = 0.0
    t = 1.0
    scale = abs(cx) + abs(cy) + 1.0
    for _it in range(80):
        g0 = g1 = g2 = f = 0.0
        h00 = h01 = h02 = h11 = h12 = h22 = 0.0
        for i in range(n):
            ax = points[i, 0]
            ay = points[i, 1]
            v = lam[0] + lam[1] * ax + lam[2] * ay
            if v > 0.0:
                p[i] = v
                f += 0.5 * v * v
                g0 += v
                g1 += v * ax
                g2 += v * ay
                h00 += 1.0
                h01 += ax
                h02 += ay
                h11 += ax * ax
                h12 += ax * ay
                h22 += ay * ay
            else:
                p[i] = 0.0
        f -= lam[0] + lam[1] * cx + lam[2] * cy
        g0 -= 1.0
        g1 -= cx
        g2 -= cy
        if abs(g0) + (abs(g1) + abs(g2)) / scale < 1e-13:
            return True
        if f > f_prev + 1e-15 * (abs(f_prev) + 1.0) and t > 1e-10:  # the last step overshot: halve it
            t *= 0.5
            lam[0] += t * s0
            lam[1] += t * s1
            lam[2] += t * s2
            continue
        if h00 == 0.0:  # nothing pressed: start over from uniform pressure
            lam[0] = 1.0 / n
            lam[1] = 0.0
            lam[2] = 0.0
            f_prev = np.inf
            continue
        reg = 1e-14 * (h00 + h11 + h22)
        h00 += reg
        h11 += reg
        h22 += reg
        # Newton step s = H⁻¹ g (3 × 3 symmetric, by cofactors)
        c00 = h11 * h22 - h12 * h12
        c01 = h02 * h12 - h01 * h22
        c02 = h01 * h12 - h02 * h11
        det = h00 * c00 + h01 * c01 + h02 * c02
        if not abs(det) > 0.0:
            return False
        c11 = h00 * h22 - h02 * h02
        c12 = h01 * h02 - h00 * h12
        c22 = h00 * h11 - h01 * h01
        s0 = (c00 * g0 + c01 * g1 + c02 * g2) / det
        s1 = (c01 * g0 + c11 * g1 + c12 * g2) / det
        s2 = (c02 * g0 + c12 * g1 + c22 * g2) / det
        f_prev = f
        t = 1.0
        lam[0] -= s0
        lam[1] -= s1
        lam[2] -= s2
    return False


@njit(cache=True, nogil=True)
def _onto_hull(box, cx, cy):  # pragma: no cover - numba
    """The CoP (cx, cy) [m] moved into the points' box ``box[0:4]``, _INSET inside its edges (on a box of zero
    width, its middle)."""
    if box[1] - box[0] > 4.0 * _INSET:
        cx = min(max(cx, box[0] + _INSET), box[1] - _INSET)
    else:
        cx = 0.5 * (box[0] + box[1])
    if box[3] - box[2] > 4.0 * _INSET:
        cy = min(max(cy, box[2] + _INSET), box[3] - _INSET)
    else:
        cy = 0.5 * (box[2] + box[3])
    return cx, cy


@njit(cache=True, nogil=True)
def _yaw_radius(points, kt, box, cx, cy, lam, p):  # pragma: no cover - numba
    """κ(c) = Σ p_i √(|r_i − c|² + k_t²) [m] for the CoP (cx, cy) in the sole frame: 0 outside the sole (box[4:8]);
    a CoP between the points' hull (box[0:4]) and the sole's edge is taken on the hull."""
    if not (box[4] - 1e-12 <= cx <= box[5] + 1e-12 and box[6] - 1e-12 <= cy <= box[7] + 1e-12):
        return 0.0
    cx, cy = _onto_hull(box, cx, cy)
    if points.shape[0] == 1:
        return kt
    _shares(points, cx, cy, lam, p)
    r = 0.0
    for i in range(points.shape[0]):
        dx = points[i, 0] - cx
        dy = points[i, 1] - cy
        r += p[i] * np.sqrt(dx * dx + dy * dy + kt * kt)
    return r


@njit(cache=True, nogil=True)
def _rigid_row(n, cw, sc, sr, zmp, valid, mu, points, kt, box, upper, lower):  # pragma: no cover - numba
    nan = np.nan
    lam = np.zeros((2, 3))
    for f in range(2):
        lam[f, 0] = 1.0 / points.shape[0]
    p = np.empty(points.shape[0])
    for t in range(zmp.shape[1]):
        if not valid[n, t]:
            upper[n, t] = nan
            lower[n, t] = nan
            continue
        lever = 0.0
        cap = 0.0
        for f in range(2):
            fx = cw[n, t, f, 0]
            fy = cw[n, t, f, 1]
            fz = cw[n, t, f, 2]
            if not fz > 1e-9:
                continue
            c0 = sc[n, t, f, 0]
            c1 = sc[n, t, f, 1]
            c2 = sc[n, t, f, 2]
            # moment about the sole centre, then the sole frame
            m0 = cw[n, t, f, 3] - (c1 * fz - c2 * fy)
            m1 = cw[n, t, f, 4] - (c2 * fx - c0 * fz)
            fsz = sr[n, t, f, 0, 2] * fx + sr[n, t, f, 1, 2] * fy + sr[n, t, f, 2, 2] * fz
            m2 = cw[n, t, f, 5] - (c0 * fy - c1 * fx)
            msx = sr[n, t, f, 0, 0] * m0 + sr[n, t, f, 1, 0] * m1 + sr[n, t, f, 2, 0] * m2
            msy = sr[n, t, f, 0, 1] * m0 + sr[n, t, f, 1, 1] * m1 + sr[n, t, f, 2, 1] * m2
            lx = -msy / fsz
            ly = msx / fsz
            # the foot's CoP in the world (flat sole) and the lever of its force about the ZMP
            wx = c0 + sr[n, t, f, 0, 0] * lx + sr[n, t, f, 0, 1] * ly
            wy = c1 + sr[n, t, f, 1, 0] * lx + sr[n, t, f, 1, 1] * ly
            lever += (wx - zmp[n, t, 0]) * fy - (wy - zmp[n, t, 1]) * fx
            lam_f = lam[f]
            cap += mu * fz * _yaw_radius(points, kt, box, lx, ly, lam_f, p)
        upper[n, t] = lever + cap
        lower[n, t] = lever - cap


@njit(cache=True, nogil=True, parallel=True)
def _rigid_parallel(cw, sc, sr, zmp, valid, mu, points, kt, box, upper, lower):  # pragma: no cover - numba
    for n in prange(zmp.shape[0]):
        _rigid_row(n, cw, sc, sr, zmp, valid, mu, points, kt, box, upper, lower)


@njit(cache=True, nogil=True)
def _rigid_serial(cw, sc, sr, zmp, valid, mu, points, kt, box, upper, lower):  # pragma: no cover - numba
    for n in range(zmp.shape[0]):
        _rigid_row(n, cw, sc, sr, zmp, valid, mu, points, kt, box, upper, lower)


def _points_box(points: np.ndarray, rectangle: tuple[float, float, float, float] | None = None) -> np.ndarray:
    """[x_min, x_max, y_min, y_max] of the points, then of the sole (the points' box if ``rectangle`` is None)."""
    b = [points[:, 0].min(), points[:, 0].max(), points[:, 1].min(), points[:, 1].max()]
    return np.array(b + (b if rectangle is None else [float(v) for v in rectangle]), dtype=np.float64)


def _contact_points(points: np.ndarray) -> np.ndarray:
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
        raise ValueError(f"points: expected shape (P, 2), got {pts.shape}")
    return pts


def rigid_sole_pressure(points: np.ndarray, cop: np.ndarray) -> np.ndarray | None:
    """Normal-force shares (P,) [-] of a rigid flat sole on the contact points ``points`` (P, 2) [m] (a rectangular
    grid, sole frame) for a centre of pressure ``cop`` (2,) [m]: p_i = max(0, λ₀ + λ_x x_i + λ_y y_i), Σ p_i = 1,
    Σ p_i r_i = cop. None if the CoP is outside the points' hull (the sole tips over); a CoP on the hull is moved
    0.1 µm inside it."""
    pts = _contact_points(points)
    box = _points_box(pts)
    cx, cy = (float(v) for v in np.asarray(cop, dtype=np.float64)[:2])
    if not (box[0] - 1e-12 <= cx <= box[1] + 1e-12 and box[2] - 1e-12 <= cy <= box[3] + 1e-12):
        return None
    if pts.shape[0] == 1:
        return np.ones(1)
    cx, cy = _onto_hull(box, cx, cy)
    lam = np.array([1.0 / len(pts), 0.0, 0.0])
    p = np.empty(len(pts))
    _shares(pts, cx, cy, lam, p)
    return p


def rigid_sole_yaw_radius(points: np.ndarray, torsion_length: float, cop: np.ndarray,
                          sole_rectangle: tuple[float, float, float, float] | None = None) -> float:
    """κ(cop) [m]: the largest yaw moment about ``cop`` that a rigid flat sole on ``points`` (P, 2) [m] holds,
    per unit μ F_z (each point resists with its sliding friction at lever |r_i − cop| and its torsional friction
    μ k_t, ``torsion_length`` k_t [m]). Equal to the uniform-pressure k for a centred load on
    ``sole_contact``'s grid; less off the centre. ``sole_rectangle`` (x_min, x_max, y_min, y_max) [m] is the sole
    (default: the points' box): a CoP between the points' hull and the sole's edge is taken on the hull (the grid
    discretises the sole; there the edge row carries the load), and outside the sole κ = 0 (it tips)."""
    pts = _contact_points(points)
    if not (math.isfinite(torsion_length) and torsion_length >= 0.0):
        raise ValueError(f"torsion_length = {torsion_length!r}: must be finite and >= 0")
    c = np.asarray(cop, dtype=np.float64)
    if not np.all(np.isfinite(c[:2])):
        raise ValueError(f"cop = {cop!r}: must be finite")
    lam = np.array([1.0 / len(pts), 0.0, 0.0])
    return float(_yaw_radius(pts, float(torsion_length), _points_box(pts, sole_rectangle), float(c[0]), float(c[1]),
                             lam, np.empty(len(pts))))


def rigid_yaw_bounds(contact_wrench: np.ndarray, sole_origin: np.ndarray, sole_rot: np.ndarray, zmp: np.ndarray,
                     mu: float, points: np.ndarray, torsion_length: float,
                     sole_rectangle: tuple[float, float, float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rigid-sole bounds (lower, upper) (N, T) on M_z about the ZMP [N·m]: Σ over the loaded feet of the lever
    ((c_i − p) × f_i)_z of the foot's force at its own CoP c_i, ± μ F_z,i κ(c_i). NaN where the ZMP is undefined.

    Args:
        contact_wrench: (N, T, 2, 6) per-foot wrench [f, n_O], world frame about the origin [N, N·m].
        sole_origin: (N, T, 2, 3) origins of the ``*_sole`` frames, in which ``points`` are given [m].
        sole_rot: (N, T, 2, 3, 3) sole rotations (world from sole). zmp: (N, T, 2) [m], NaN where undefined.
        mu: friction coefficient [-]. points: (P, 2) contact points, torsion_length: k_t [m], from
            :func:`rungait.robot.mjcf.sole_contact`. sole_rectangle: the sole (x_min, x_max, y_min, y_max) in the
            sole frame [m], see :func:`rigid_sole_yaw_radius` (default: the points' box).
    """
    zmp = np.ascontiguousarray(zmp, dtype=np.float64)
    shape = zmp.shape[:-1]
    n = int(np.prod(shape[:-1])) if len(shape) > 1 else 1
    t = int(shape[-1])
    cw = np.ascontiguousarray(contact_wrench, dtype=np.float64).reshape(n, t, 2, 6)
    sc = np.ascontiguousarray(sole_origin, dtype=np.float64).reshape(n, t, 2, 3)
    sr = np.ascontiguousarray(sole_rot, dtype=np.float64).reshape(n, t, 2, 3, 3)
    z = zmp.reshape(n, t, 2)
    valid = np.isfinite(z[..., 0]) & np.isfinite(z[..., 1])
    pts = np.ascontiguousarray(points, dtype=np.float64)
    upper = np.empty((n, t))
    lower = np.empty((n, t))
    args = (cw, sc, sr, z, valid, float(mu), pts, float(torsion_length), _points_box(pts, sole_rectangle), upper,
            lower)
    if n >= 2 and numba.get_num_threads() >= 2 and n * t >= PARALLEL_MIN_SAMPLES:
        _rigid_parallel(*args)
    else:
        _rigid_serial(*args)
    return lower.reshape(shape), upper.reshape(shape)


@dataclass(frozen=True, eq=False)
class FrictionBounds:
    """Friction bounds on the yaw moment about the ZMP, for samples (N, T); NaN where the ZMP is undefined.

    Attributes:
        lower, upper: lower ≤ M_z ≤ upper [N·m].
        limit: min(upper, −lower), the symmetric bound drawn as ± in Fig. 10 [N·m] (for ``pivot`` = upper).
        model: ``"rigid"``, ``"pivot"`` or ``"cwc"``.
    """

    lower: np.ndarray
    upper: np.ndarray
    limit: np.ndarray
    model: str

    def margin(self, yaw: np.ndarray) -> np.ndarray:
        """min(upper − M_z, M_z − lower) [N·m]: ≥ 0 when the sole does not spin."""
        return np.minimum(self.upper - yaw, yaw - self.lower)

    def excess(self, yaw: np.ndarray) -> np.ndarray:
        """max(M_z − upper, lower − M_z) [N·m], NaN only where both are (np.fmax): > 0 when the sole spins."""
        return np.fmax(yaw - self.upper, self.lower - yaw)

    def usage(self, yaw: np.ndarray) -> np.ndarray:
        """|M_z − m| / h, the share of the bounds' half width h the yaw moment uses, about their centre m [-]: 1 on
        a bound (for the rigid and pivot models, m does not depend on μ and h is proportional to it)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.abs(yaw - 0.5 * (self.upper + self.lower)) / (0.5 * (self.upper - self.lower))


def friction_moment_limit(
    contact_wrench: np.ndarray,
    sole_center: np.ndarray,
    sole_rot: np.ndarray,
    zmp: np.ndarray,
    mu: float,
    half_sizes: tuple[float, float],
    model: str = DEFAULT_FRICTION_MODEL,
    *,
    sole_origin: np.ndarray | None = None,
    contact: SoleContact | None = None,
    sole_rectangle: tuple[float, float, float, float] | None = None,
) -> FrictionBounds:
    """Friction bounds on M_z about the ZMP, summed over the feet in contact.

    Args:
        contact_wrench: (N, T, 2, 6) per-foot wrench [f, n_O], world frame about the origin (zero for a foot in
            the air) [N, N·m].
        sole_center: (N, T, 2, 3) sole centres [m]. sole_rot: (N, T, 2, 3, 3) sole rotations (world from sole).
        zmp: (N, T, 2) [m], NaN where undefined. mu: friction coefficient [-]. half_sizes: (X, Y) [m].
        model: ``"rigid"`` (default), ``"pivot"`` or ``"cwc"``.
        sole_origin: (N, T, 2, 3) ``*_sole`` frame origins [m] and contact: the sole's floor contact
            (``robot.mjcf.sole_contact(robot)``), both needed by the rigid model, and the sole
            (``robot.sole_rectangle``, in the sole frame).
    """
    if model not in FRICTION_MODELS:
        raise ConfigError([f"friction model {model!r}: use one of {', '.join(FRICTION_MODELS)}"], source="friction")
    if model == "rigid":
        if sole_origin is None or contact is None:
            raise ValueError("the rigid friction model needs sole_origin and contact (robot.mjcf.sole_contact)")
        lower, upper = rigid_yaw_bounds(contact_wrench, sole_origin, sole_rot, zmp, mu, contact.points,
                                        contact.torsion_length, sole_rectangle)
        return FrictionBounds(lower=lower, upper=upper, limit=np.minimum(upper, -lower), model=model)
    X, Y = half_sizes
    valid = np.isfinite(zmp[..., 0])
    f = contact_wrench[..., :3]
    if model == "pivot":
        upper = mu * pivot_radius(X, Y) * np.clip(f[..., 2], 0.0, None).sum(axis=-1)
        lower = -upper
    else:
        n_c = contact_wrench[..., 3:] - np.cross(sole_center, f)  # moment about each sole centre
        rt = np.swapaxes(sole_rot, -1, -2)
        f_s = np.einsum("...ij,...j->...i", rt, f)
        n_s = np.einsum("...ij,...j->...i", rt, n_c)
        tmin, tmax = cwc_yaw_bounds(f_s, n_s, mu, X, Y)
        d = sole_center[..., :2] - zmp[..., None, :]
        lever = d[..., 0] * f[..., 1] - d[..., 1] * f[..., 0]
        carries = np.abs(f).sum(axis=-1) > 0  # a foot in the air contributes nothing (its bounds would be 0 anyway)
        upper = np.where(carries, tmax + lever, 0.0).sum(axis=-1)
        lower = np.where(carries, tmin + lever, 0.0).sum(axis=-1)
    upper = np.where(valid, upper, np.nan)
    lower = np.where(valid, lower, np.nan)
    return FrictionBounds(lower=lower, upper=upper, limit=np.minimum(upper, -lower), model=model)
