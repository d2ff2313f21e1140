"""Zero-moment point on the ground plane z = 0, full multibody and point-mass (paper eq. 2, y-term corrected).

From the ground wrench (f, n_O) about the world origin, the point p = (p_x, p_y, 0) about which the horizontal
moment vanishes is

    p_x = −n_Oy / f_z,        p_y = n_Ox / f_z.

* **Full ZMP**: (f, n_O) is the Newton–Euler ground wrench, i.e. the rate of change of the centroidal momentum
  minus gravity, including every link's rotational inertia.
* **Point-mass ZMP** (paper eq. 2): the same with the links' rotational-inertia moments removed, which gives

      x_zmp = Σ m_i[(z̈_i + g) x_i − ẍ_i z_i] / Σ m_i(z̈_i + g),
      y_zmp = Σ m_i[(z̈_i + g) y_i − ÿ_i z_i] / Σ m_i(z̈_i + g).

  The paper prints ẍ_i z_i in the y-row too; that is a typo (the y-row must use ÿ_i), corrected here.

**Masking rule**: the ZMP exists only while the ground can push. It is defined (finite) on samples where at least
one foot is in contact *and* f_z > ``fz_min``; everywhere else it is NaN. The default threshold is 1 % of the
robot's weight (:data:`FZ_MIN_FRACTION`): below it the division by f_z amplifies noise into metres of ZMP motion.
A contact sample with f_z ≤ 0 is a separate violation (the plan needs the ground to pull), reported by the
objectives as the ``normal_force`` constraint.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FZ_MIN_FRACTION", "zmp_mask", "zmp_from_wrench", "zmp_pointmass_links"]

#: f_z threshold of the masking rule, as a fraction of m·g [-]. The plan's force is exactly zero at every touchdown
#: and take-off and rises through 10 % of m·g within about two milliseconds: below that the CoP is the ratio of two
#: vanishing numbers (docs/model.md §7).
FZ_MIN_FRACTION = 0.10


def zmp_mask(ground_wrench: np.ndarray, contact: np.ndarray, fz_min: float) -> np.ndarray:
    """(…,) bool: samples where the ZMP is defined (a foot in contact and f_z > fz_min [N])."""
    return np.asarray(contact).any(axis=-1) & (ground_wrench[..., 2] > fz_min)


def zmp_from_wrench(ground_wrench: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """ZMP (…, 2) [m] on z = 0 of a wrench (…, 6) [f, n_O] about the world origin; NaN where ``mask`` is False.

    Without a mask, samples with f_z ≤ 0 are NaN.
    """
    fz = ground_wrench[..., 2]
    ok = (fz > 0) if mask is None else np.asarray(mask, dtype=bool)
    safe = np.where(ok, fz, 1.0)
    out = np.stack([-ground_wrench[..., 4] / safe, ground_wrench[..., 3] / safe], axis=-1)
    out[~ok] = np.nan
    return out


def zmp_pointmass_links(mass: np.ndarray, com: np.ndarray, com_acc: np.ndarray, gravity: float) -> np.ndarray:
    """Paper eq. 2 (y-term corrected), literally, from per-link CoMs.

    Args:
        mass: (B,) [kg]. com, com_acc: (…, B, 3) link CoM positions [m] and accelerations [m/s²].
        gravity: g [m/s²].

    Returns:
        (…, 2) [m]; NaN where Σ m_i(z̈_i + g) ≤ 0.
    """
    x, y, z = com[..., 0], com[..., 1], com[..., 2]
    ax, ay, az = com_acc[..., 0], com_acc[..., 1], com_acc[..., 2]
    den = np.sum(mass * (az + gravity), axis=-1)
    num_x = np.sum(mass * ((az + gravity) * x - ax * z), axis=-1)
    num_y = np.sum(mass * ((az + gravity) * y - ay * z), axis=-1)
    ok = den > 0
    safe = np.where(ok, den, 1.0)
    out = np.stack([num_x / safe, num_y / safe], axis=-1)
    out[~ok] = np.nan
    return out
