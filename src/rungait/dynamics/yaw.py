"""Yaw moment about the ZMP: the paper's eq. 1 and the full multibody version.

The ground wrench (f, n_O) about the world origin, moved to the ZMP p = (p_x, p_y, 0), has no horizontal moment;
its vertical moment is the yaw moment the friction under the sole must resist:

    M_z = n_Oz − p_x f_y + p_y f_x.

* **Full** (default): (f, n_O) from Newton–Euler, so M_z includes Σ d(I_i ω_i)/dt · e_z, the links' rotational
  inertia (leg and trunk yaw).
* **Point-mass** (paper eq. 1): the same with the rotational-inertia moments removed and p the point-mass ZMP,
  which is exactly

      M_z = Σ m_i ÿ_i (x_i − x_zmp) − Σ m_i ẍ_i (y_i − y_zmp).

  For purely sagittal motion (all ω along y) the rotational terms have no z component, and the two agree.

Both are NaN where the ZMP is (flight, or f_z below the masking threshold).
"""

from __future__ import annotations

import numpy as np

__all__ = ["yaw_moment", "yaw_moment_pointmass_links"]


def yaw_moment(ground_wrench: np.ndarray, zmp: np.ndarray) -> np.ndarray:
    """M_z (…,) [N·m] of a wrench (…, 6) [f, n_O] about the point ``zmp`` (…, 2) on z = 0 (NaN propagates)."""
    f = ground_wrench
    return f[..., 5] - zmp[..., 0] * f[..., 1] + zmp[..., 1] * f[..., 0]


def yaw_moment_pointmass_links(mass: np.ndarray, com: np.ndarray, com_acc: np.ndarray, zmp: np.ndarray) -> np.ndarray:
    """Paper eq. 1, literally, from per-link CoMs: Σ m_i ÿ_i (x_i − x_zmp) − Σ m_i ẍ_i (y_i − y_zmp) [N·m].

    Args:
        mass: (B,) [kg]. com, com_acc: (…, B, 3) [m], [m/s²]. zmp: (…, 2) [m].
    """
    dx = com[..., 0] - zmp[..., None, 0]
    dy = com[..., 1] - zmp[..., None, 1]
    return np.sum(mass * (com_acc[..., 1] * dx - com_acc[..., 0] * dy), axis=-1)
