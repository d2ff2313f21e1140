"""Sole trajectories: a stance sole is flat and exactly still; a swing sole moves between footprints, C².

A swing from footprint x₀ to x₁ lifts during the flight that starts it, moves forward while the other foot stands,
and comes down during the flight that ends it (docs/model.md §4): x = x₀ + (x₁ − x₀)·w(u_x), z = h_sw·w(u_up)·w(u_down)
with w(u) = 10u³ − 15u⁴ + 6u⁵ (w′ = w″ = 0 at both ends: lift-off and touch-down are C²) and u_x, u_up, u_down the
normalised times of the three motions. The soles stay flat (identity orientation) throughout. Vectorised over N and
T; loops over the few contact intervals.
"""

from __future__ import annotations

import numpy as np

from .timeline import ContactInterval, Timeline

__all__ = ["sole_motion"]

def _smoothstep(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic 10u³ − 15u⁴ + 6u⁵ and its derivatives in u."""
    return u**3 * (10 - 15 * u + 6 * u**2), 30 * u**2 * (1 - u) ** 2, 60 * u * (1 - u) * (1 - 2 * u)


def _airborne(contacts: tuple[ContactInterval, ...], t: np.ndarray, side: int) -> np.ndarray:
    """(N,) bool: the foot of ``contacts`` is off the ground just after (side +1) or before (−1) the times t."""
    eps = 1e-9 * side
    on = np.zeros(t.shape, dtype=bool)
    for c in contacts:
        on |= (t + eps >= c.start) & (t + eps <= c.end)
    return ~on


def _one_sole(tt: np.ndarray, contacts: tuple[ContactInterval, ...], lateral: float, swing_height: float,
              flight: np.ndarray, other: tuple[ContactInterval, ...]
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    pos = np.zeros(tt.shape + (3,))
    vel = np.zeros_like(pos)
    acc = np.zeros_like(pos)
    pos[..., 0] = contacts[0].x[:, None]
    pos[..., 1] = lateral
    on = np.zeros(tt.shape, dtype=bool)
    for c in contacts:
        on |= (tt >= c.start[:, None]) & (tt <= c.end[:, None])
    for prev, nxt in zip(contacts[:-1], contacts[1:], strict=True):
        dur = (nxt.start - prev.end)[:, None]
        u = (tt - prev.end[:, None]) / dur
        swing = (u > 0) & (u < 1)
        pos[..., 0] = np.where(u >= 1, nxt.x[:, None], pos[..., 0])
        # the swing's samples lie in one band of columns (times increase along them): work on that band only
        cols = np.nonzero(swing.any(axis=0))[0]
        if cols.size == 0:
            continue
        band = slice(cols[0], cols[-1] + 1)
        tb, sw = tt[:, band], swing[:, band]
        dx = (nxt.x - prev.x)[:, None]
        # forward only between the flights that start and end the swing (the other foot's stance): in flight the
        # sole moves vertically, so the legs exchange no horizontal momentum with the trunk
        lead0 = np.where(_airborne(other, prev.end, +1), flight, 0.0)[:, None]
        # a swing that starts in single support (the start's first) lifts a little before it moves forward: the
        # stance foot's yaw friction limit is low while the body crouches from rest
        lead = np.maximum(lead0, 0.05 * dur)
        trail = np.where(_airborne(other, nxt.start, -1), flight, 0.0)[:, None]
        span = dur - lead - trail
        wx, dwx, ddwx = _smoothstep(np.clip((tb - prev.end[:, None] - lead) / span, 0.0, 1.0))
        px, vx, ax = pos[:, band, 0], vel[:, band, 0], acc[:, band, 0]
        pos[:, band, 0] = np.where(sw, prev.x[:, None] + dx * wx, px)
        vel[:, band, 0] = np.where(sw, dx * dwx / span, vx)
        acc[:, band, 0] = np.where(sw, dx * ddwx / span**2, ax)
        # vertical: up over the flight that starts the swing, down over the one that ends it; a swing end without
        # a flight (the start's first, the stop's last) takes a third of the swing: in single support a fast
        # vertical foot motion costs ZMP and yaw margin
        up = np.where(lead0[:, 0] > 0, flight, dur[:, 0] / 3)[:, None]
        down = np.where(trail[:, 0] > 0, flight, dur[:, 0] / 3)[:, None]
        za, dza, ddza = _smoothstep(np.clip((tb - prev.end[:, None]) / up, 0.0, 1.0))
        zb, dzb, ddzb = _smoothstep(np.clip((nxt.start[:, None] - tb) / down, 0.0, 1.0))
        h = za * zb
        dh = dza / up * zb - za * dzb / down
        ddh = ddza / up**2 * zb - 2 * dza * dzb / (up * down) + za * ddzb / down**2
        pos[:, band, 2] = np.where(sw, swing_height * h, pos[:, band, 2])
        vel[:, band, 2] = np.where(sw, swing_height * dh, vel[:, band, 2])
        acc[:, band, 2] = np.where(sw, swing_height * ddh, acc[:, band, 2])
    return pos, vel, acc, on


def sole_motion(t: np.ndarray, tl: Timeline, hip_width: float, swing_height: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Both soles at times ``t`` (T,) or (N, T): position, velocity, acceleration (N, T, 2, 3) and contact
    (N, T, 2)."""
    n = tl.bounds.shape[0]
    tt = np.broadcast_to(np.asarray(t, dtype=float), (n, np.shape(t)[-1]))
    half = 0.5 * hip_width
    flight = np.maximum(tl.flight_time, 1e-6)
    s = [_one_sole(tt, tl.contacts[k], lat, swing_height, flight, tl.contacts[1 - k]) for k, lat in
         enumerate((half, -half))]
    return (np.stack([x[0] for x in s], axis=2), np.stack([x[1] for x in s], axis=2),
            np.stack([x[2] for x in s], axis=2), np.stack([x[3] for x in s], axis=-1))
