"""Friction-moment limit of a flat rectangular sole (half length X, half width Y), two models.

* ``"pivot"`` — **uniform pressure, pivoting about the sole centre** (default). With the normal force F_z spread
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

**Why the pivot model is the default.** It is the conservative one where it matters for yaw slip: at the sole
centre with no tangential load it allows μ·31 mm·F_z, the CWC μ·80 mm·F_z (2.6× more), because the CWC's optimum
concentrates the pressure at the corners, which a compliant sole pad does not do. It also depends only on F_z,
not on the tangential forces and CoP of a *planned* (kinematic) motion, so the constraint and Fig. 10 stay
smooth in the gait parameters. Its weakness — it ignores the friction used by tangential force — is what
``friction_model="cwc"`` is for.

**Double support**: the limit is the sum of the two soles' own limits, each with its share of the wrench
(:mod:`rungait.dynamics.contact`). This ignores the extra resistance from the lever arm between the two feet, so
it is conservative.

Bounds are returned on M_z *about the ZMP* (the yaw moment of docs/model.md §8): for the CWC a centre
moment τ_z becomes M_z = Σ_i [τ_z,i + ((c_i − p) × f_i)_z], so each foot's bounds shift by that lever term.
Soles are taken as flat (sole z axis = world z).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..robot.model import rectangle_mean_distance

__all__ = [
    "DEFAULT_FRICTION_MODEL",
    "FRICTION_MODELS",
    "FrictionBounds",
    "cwc_yaw_bounds",
    "friction_moment_limit",
    "pivot_radius",
]

FRICTION_MODELS = ("pivot", "cwc")
DEFAULT_FRICTION_MODEL = "pivot"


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


@dataclass(frozen=True, eq=False)
class FrictionBounds:
    """Friction bounds on the yaw moment about the ZMP, for samples (N, T); NaN where the ZMP is undefined.

    Attributes:
        lower, upper: lower ≤ M_z ≤ upper [N·m].
        limit: min(upper, −lower), the symmetric bound drawn as ± in Fig. 10 [N·m] (for ``pivot`` = upper).
        model: ``"pivot"`` or ``"cwc"``.
    """

    lower: np.ndarray
    upper: np.ndarray
    limit: np.ndarray
    model: str

    def margin(self, yaw: np.ndarray) -> np.ndarray:
        """min(upper − M_z, M_z − lower) [N·m]: ≥ 0 when the sole does not spin."""
        return np.minimum(self.upper - yaw, yaw - self.lower)


def friction_moment_limit(
    contact_wrench: np.ndarray,
    sole_center: np.ndarray,
    sole_rot: np.ndarray,
    zmp: np.ndarray,
    mu: float,
    half_sizes: tuple[float, float],
    model: str = DEFAULT_FRICTION_MODEL,
) -> FrictionBounds:
    """Friction bounds on M_z about the ZMP, summed over the feet in contact.

    Args:
        contact_wrench: (N, T, 2, 6) per-foot wrench [f, n_O], world frame about the origin (zero for a foot in
            the air) [N, N·m].
        sole_center: (N, T, 2, 3) sole centres [m]. sole_rot: (N, T, 2, 3, 3) sole rotations (world from sole).
        zmp: (N, T, 2) [m], NaN where undefined. mu: friction coefficient [-]. half_sizes: (X, Y) [m].
        model: ``"pivot"`` (default) or ``"cwc"``.
    """
    if model not in FRICTION_MODELS:
        raise ConfigError([f"friction model {model!r}: use one of {', '.join(FRICTION_MODELS)}"], source="friction")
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
