"""Sole trajectories: a stance sole is flat and exactly still; a swing sole moves between footprints, C².

A swing from footprint x₀ to x₁ lifts during the flight that starts it, moves forward while the other foot stands,
and comes down during the flight that ends it (docs/model.md §4): x = x₀ + (x₁ − x₀)·w(u_x), z = h_sw·w(u_up)·w(u_down)
with w(u) = 10u³ − 15u⁴ + 6u⁵ (w′ = w″ = 0 at both ends: lift-off and touch-down are C²) and u_x, u_up, u_down the
normalised times of the three motions. The soles stay flat (identity orientation) throughout. Compiled: one
sample per loop iteration, over the few contact intervals.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .timeline import ContactInterval, Timeline

__all__ = ["sole_motion"]

@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _smoothstep(u):  # pragma: no cover - numba
    """Quintic 10u³ − 15u⁴ + 6u⁵ and its derivatives in u."""
    return (math.pow(u, 3.0) * (10 - 15 * u + 6 * (u * u)), 30 * (u * u) * ((1 - u) * (1 - u)),
            60 * u * (1 - u) * (1 - 2 * u))


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _airborne(starts, ends, p, t, side):  # pragma: no cover - numba
    """The foot with contact intervals ``starts``/``ends`` (N, C) is off the ground just after (side +1) or
    before (−1) the time t in row p."""
    te = t + 1e-9 * side
    for c in range(starts.shape[1]):
        if te >= starts[p, c] and te <= ends[p, c]:
            return False
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def _one_sole(tt, starts, ends, xs, o_starts, o_ends, lateral, swing_height, flight, f, pos, vel, acc, on
              ):  # pragma: no cover - numba
    """Sole ``f``'s rows of :func:`sole_motion` (written into (N, T, 2, 3) and (N, T, 2)) from its contact intervals
    (N, C) and the other foot's."""
    n, n_t = tt.shape
    n_c = starts.shape[1]
    for p in range(n):
        for k in range(n_t):
            t = tt[p, k]
            px, py, pz, vx, vz, ax, az = xs[p, 0], lateral, 0.0, 0.0, 0.0, 0.0, 0.0
            contact = False
            for c in range(n_c):
                if t >= starts[p, c] and t <= ends[p, c]:
                    contact = True
            for j in range(n_c - 1):
                p_end, n_start = ends[p, j], starts[p, j + 1]
                dur = n_start - p_end
                u = (t - p_end) / dur
                if u >= 1:
                    px = xs[p, j + 1]
                if not (u > 0 and u < 1):
                    continue
                dx = xs[p, j + 1] - xs[p, j]
                # forward only between the flights that start and end the swing (the other foot's stance): in
                # flight the sole moves vertically, so the legs exchange no horizontal momentum with the trunk
                lead0 = flight[p] if _airborne(o_starts, o_ends, p, p_end, 1) else 0.0
                # a swing that starts in single support (the start's first) lifts a little before it moves
                # forward: the stance foot's yaw friction limit is low while the body crouches from rest
                lead = max(lead0, 0.05 * dur)
                trail = flight[p] if _airborne(o_starts, o_ends, p, n_start, -1) else 0.0
                span = dur - lead - trail
                wx, dwx, ddwx = _smoothstep(min(max((t - p_end - lead) / span, 0.0), 1.0))
                px = xs[p, j] + dx * wx
                vx = dx * dwx / span
                ax = dx * ddwx / (span * span)
                # vertical: up over the flight that starts the swing, down over the one that ends it; a swing end
                # without a flight (the start's first, the stop's last) takes a third of the swing: in single
                # support a fast vertical foot motion costs ZMP and yaw margin
                up = flight[p] if lead0 > 0 else dur / 3
                down = flight[p] if trail > 0 else dur / 3
                za, dza, ddza = _smoothstep(min(max((t - p_end) / up, 0.0), 1.0))
                zb, dzb, ddzb = _smoothstep(min(max((n_start - t) / down, 0.0), 1.0))
                pz = swing_height * (za * zb)
                vz = swing_height * (dza / up * zb - za * dzb / down)
                az = swing_height * (ddza / (up * up) * zb - 2 * dza * dzb / (up * down) + za * ddzb / (down * down))
            pos[p, k, f, 0], pos[p, k, f, 1], pos[p, k, f, 2] = px, py, pz
            vel[p, k, f, 0], vel[p, k, f, 1], vel[p, k, f, 2] = vx, 0.0, vz
            acc[p, k, f, 0], acc[p, k, f, 1], acc[p, k, f, 2] = ax, 0.0, az
            on[p, k, f] = contact


def _intervals(contacts: tuple[ContactInterval, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Starts, ends and footholds (N, C) of one foot's contact intervals."""
    def column(name: str) -> np.ndarray:
        return np.ascontiguousarray(np.stack([getattr(c, name) for c in contacts], axis=1), dtype=np.float64)

    return column("start"), column("end"), column("x")


def sole_motion(t: np.ndarray, tl: Timeline, hip_width: float, swing_height: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Both soles at times ``t`` (T,) or (N, T): position, velocity, acceleration (N, T, 2, 3) and contact
    (N, T, 2)."""
    n = tl.bounds.shape[0]
    tt = np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=np.float64), (n, np.shape(t)[-1])))
    half = 0.5 * hip_width
    flight = np.ascontiguousarray(np.maximum(tl.flight_time, 1e-6), dtype=np.float64)
    pos, vel, acc = (np.empty(tt.shape + (2, 3)) for _ in range(3))
    on = np.empty(tt.shape + (2,), dtype=np.bool_)
    feet = [_intervals(c) for c in tl.contacts]
    for k, lat in enumerate((half, -half)):
        starts, ends, xs = feet[k]
        _one_sole(tt, starts, ends, xs, feet[1 - k][0], feet[1 - k][1], float(lat), float(swing_height), flight, k,
                  pos, vel, acc, on)
    return pos, vel, acc, on
