"""Contact rules: which foot carries the ground wrench, and the physical residual of flight phases.

* **Single support**: the stance foot carries the whole ground wrench (f, n_O).
* **Double support** (start and stop of the procedure): the wrench is split by the *ZMP-projection rule*.
  Let c_L, c_R be the two sole centres and p the ZMP (all on the ground plane z = 0). The right foot's share is

      α_R = clip( (p - c_L)·(c_R - c_L) / |c_R - c_L|², 0, 1 ),   α_L = 1 - α_R,

  i.e. the foot nearer the ZMP carries more (Kajita et al.'s ankle-torque distribution, linearised). Foot i gets
  the force α_i f, acting at its own centre of pressure c_i + δ with the common shift
  δ = p - (α_L c_L + α_R c_R) (zero when the ZMP lies on the segment between the centres), plus the share
  α_i M_z of the free yaw moment about the ZMP. The two wrenches sum exactly to the total one. If the total
  normal force is below the ZMP threshold the split is 50 / 50.
* **Flight**: there is no ground wrench. The wrench the planned motion would need is a residual, a measure of its
  physical inconsistency: its force part ‖m(c̈ − g)‖ [N] and the rate of centroidal angular momentum ‖L̇_G‖
  [N·m], reported per sample with their time integrals over the flight samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["FlightResidual", "double_support_share", "mask_runs"]


@njit(cache=True, nogil=True)
def double_support_share(px: float, py: float, clx: float, cly: float, crx: float, cry: float) -> float:
    """Share α_R ∈ [0, 1] of the ground wrench carried by the right foot in double support (ZMP-projection rule).

    Args:
        px, py: ZMP [m]. clx, cly / crx, cry: left / right sole centre [m].
    """
    ux = crx - clx
    uy = cry - cly
    uu = ux * ux + uy * uy
    if uu <= 1e-18:
        return 0.5
    a = ((px - clx) * ux + (py - cly) * uy) / uu
    return min(1.0, max(0.0, a))


def mask_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open index ranges ``[start, stop)`` where the 1-D ``mask`` holds, in order."""
    d = np.diff(np.concatenate([[0], np.asarray(mask, bool).astype(np.int8), [0]]))
    return [(int(a), int(b)) for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True)]


@dataclass(frozen=True, eq=False)
class FlightResidual:
    """The ground wrench a planned motion would need while no foot touches the ground.

    Attributes:
        force: (N, T) ‖m(c̈ − g)‖ on flight samples, 0 elsewhere [N].
        moment: (N, T) ‖L̇_G‖ on flight samples, 0 elsewhere [N·m].
        moment_rate: (N, T, 3) L̇_G itself (world axes) on flight samples, 0 elsewhere [N·m].
        force_integral: (N,) ∫ force dt [N·s]. moment_integral: (N,) ∫ moment dt [N·m·s].
        flight_duration: (N,) total flight time in the samples [s].
        relative: (N,) force_integral / (m g · flight_duration): the mean residual in body weights [-] (0 when a
            gait has no flight).
        moment_integral_max: (N,) the largest ∫ moment dt of one flight (a run of flight samples) [N·m·s] (0 when a
            gait has no flight, NaN if a flight sample's moment is not finite).
    """

    force: np.ndarray
    moment: np.ndarray
    force_integral: np.ndarray
    moment_integral: np.ndarray
    flight_duration: np.ndarray
    relative: np.ndarray
    moment_integral_max: np.ndarray
    moment_rate: np.ndarray
