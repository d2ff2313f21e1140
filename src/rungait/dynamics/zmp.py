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
from numba import njit

__all__ = ["FZ_MIN_FRACTION", "zmp_and_yaw", "zmp_point"]

#: f_z threshold of the masking rule, as a fraction of m·g [-]. The plan's force is exactly zero at every touchdown
#: and take-off and rises through 10 % of m·g within about two milliseconds: below that the CoP is the ratio of two
#: vanishing numbers (docs/model.md §7).
FZ_MIN_FRACTION = 0.10


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def zmp_point(fx, fy, fz, nx, ny, nz):  # pragma: no cover - numba
    """The one implementation of the ZMP and the yaw moment about it: for a ground wrench (f, n_O) about the world
    origin [N, N·m], p = (−n_Oy / f_z, n_Ox / f_z) [m] and M_z = n_Oz − p_x f_y + p_y f_x [N·m] (non-finite where
    f_z = 0). Inlined into the compiled post-processing (:mod:`rungait.dynamics._post`, with the masking rule) and
    into :func:`zmp_and_yaw`."""
    px = -ny / fz
    py = nx / fz
    return px, py, nz - px * fy + py * fx


@njit(cache=True, nogil=True, error_model="numpy")
def _zmp_rows(w, zmp, yaw):  # pragma: no cover - numba
    for i in range(w.shape[0]):
        zmp[i, 0], zmp[i, 1], yaw[i] = zmp_point(w[i, 0], w[i, 1], w[i, 2], w[i, 3], w[i, 4], w[i, 5])


def zmp_and_yaw(wrench: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ZMP p (…, 2) [m] on z = 0 and the yaw moment about it, M_z = n_Oz − p_x f_y + p_y f_x (…) [N·m], of
    ground wrenches (…, 6) [f, n_O] about the world origin, without the masking rule (non-finite where f_z = 0):
    :func:`zmp_point` over the rows (for the planner and the controller, which apply their own masks)."""
    w = np.asarray(wrench, dtype=np.float64)
    if w.shape[-1:] != (6,):
        raise ValueError(f"wrench must be (..., 6), got shape {w.shape}")
    shape = w.shape[:-1]
    flat = np.ascontiguousarray(w.reshape(-1, 6))
    zmp, yaw = np.empty((flat.shape[0], 2)), np.empty(flat.shape[0])
    _zmp_rows(flat, zmp, yaw)
    return zmp.reshape(*shape, 2), yaw.reshape(shape)
