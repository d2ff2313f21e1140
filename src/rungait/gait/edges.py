"""Contact edges: the instants where a check that masks small normal forces switches on or off, and a dense
cluster of probe instants at each, so that what happens between the regular samples there is seen.

The ZMP, the yaw moment and the friction ratio are only defined where the normal force exceeds a fraction of
m g (:data:`~rungait.dynamics.zmp.FZ_MIN_FRACTION`, the cone's ``cone_fz_min_fraction``). After a touchdown and
before a take-off f_z crosses that threshold between two regular samples, and the margins are smallest right
there (the ZMP is a moment over a small force). A grid of period h misses up to h of the defined set at each
crossing; the 1 kHz check that accepts a gait sees it. The probes fill that gap with the 1 kHz check's own
instants (the grid j·δ, δ = duration / round(duration / :data:`EDGE_SPACING`), the instants of
``GaitOptions(sample_rate=1000).sample_times()``), K = ⌈h / δ⌉ of them per cluster:

=======================  ===================================================================================
edge                     probe instants
=======================  ===================================================================================
touchdown (flight →      :data:`EDGE_GUARD` grid instants before t* and the first K at or after it; t* is the
stance)                  instant the CoM plan's f_z = m (c̈_z + g) rises through f·m g on the stance's first
                         half (bisection), for each threshold fraction f
take-off (stance →       the last K grid instants at or before t* and :data:`EDGE_GUARD` after it; t* is where
flight)                  f_z falls through f·m g on the stance's second half
lift-off, touchdown in   the K grid instants on each side of the boundary b between double and single
double support           support (the support polygon changes there; f_z stays near m g)
=======================  ===================================================================================

Every cluster also carries :data:`EDGE_STENCIL` grid instants at either end: the neighbours the 1 kHz check's
estimate between its samples (h²/8·|f″| from second differences) needs, so that the probes repeat that estimate
on every interval of the cluster (``objectives._lower_between_samples`` with the probes' grid indices,
:func:`contact_edge_indices`), from the values the 1 kHz check has there (to rounding: the rigid sole's pressure solve
starts from the previous sample's solution, so a probe's yaw excess can differ from the sample's by ~1e-12 N·m).

The first regular sample on the defined side lies within K grid instants of t* (at 250 Hz every fourth 1 kHz
instant is a regular one), so a cluster holds every 1 kHz instant of the gap, and there the evaluation at any rate
agrees with the 1 kHz check, samples and estimate; at 1 kHz the probes are regular samples. It is
not a bound: between the 1 kHz instants, and at the threshold itself, the margin can be smaller still
(docs/model.md §11 gives the numbers). The crossing is found on the planned CoM (the motion's own f_z agrees with
it to the base spline's interpolation error, hence the guard instants), and bisection finds one crossing: a stance
whose f_z rose, fell and rose again within its first half would be probed at one of them. A stance whose f_z never
reaches the threshold before its middle is probed at the middle, harmlessly.
"""

from __future__ import annotations

import math

import numpy as np

from ._kernels import phase_crossing
from .com import ComPlan
from .timeline import PHASE_DOUBLE, PHASE_FLIGHT, PHASE_STANCE, Timeline

__all__ = ["EDGE_GUARD", "EDGE_RATE", "EDGE_SPACING", "EDGE_STENCIL", "contact_edge_indices", "contact_edge_times",
           "edge_times", "force_crossing", "grid_period"]

#: the rate of the check the probes sit on [Hz] (the 1 kHz acceptance check's)
EDGE_RATE = 1000.0
#: the probes' largest spacing [s] (the 1 kHz check's period)
EDGE_SPACING = 1.0 / EDGE_RATE
#: grid instants probed on the masked side of each threshold crossing as well: t* is found on the planned CoM, and
#: the motion's own f_z differs from the plan's by the base spline's interpolation error (a review found 0.0566
#: against 0.0492 m g 1 ms before a take-off), so the first instant the check defines can lie before t* (after it,
#: for a take-off);
#: a guard instant where f_z is below the threshold is masked and costs nothing but its evaluation
EDGE_GUARD = 2
#: grid instants added at both ends of every cluster: the neighbours the 1 kHz check's estimate between its samples
#: (h²/8·|f″| from second differences, objectives._lower_between_samples) needs at each end of each interval, so
#: that the probes repeat that estimate on every interval of the cluster and the one after it
EDGE_STENCIL = 2
#: bisection steps of the threshold crossing (a stance half of 0.1 s to 0.1 s / 2^30 ≈ 0.1 ns)
_BISECTION_STEPS = 30


def force_crossing(com: ComPlan, lo: np.ndarray, hi: np.ndarray, fraction: np.ndarray | float, gravity: float,
                   rising: np.ndarray | bool) -> np.ndarray:
    """(N, E) the instants [s] in [lo, hi] (N, E) where the planned normal force m (c̈_z + g) crosses
    ``fraction``·m g (upwards where ``rising``; both scalars or (E,)), by bisection on the CoM plan's polynomials
    (compiled: :func:`rungait.gait._kernels.phase_crossing`); ``hi`` (rising) or ``lo`` (falling) where it never
    reaches it there."""
    e = np.shape(lo)[1]
    target = (np.broadcast_to(np.asarray(fraction, dtype=float), (e,)) - 1.0) * gravity  # c̈_z: m(c̈_z + g) = f m g
    up = np.broadcast_to(np.asarray(rising, dtype=bool), (e,))
    return phase_crossing(com.bounds, com.coef, lo, hi, 2, target, up, _BISECTION_STEPS)


def grid_period(tl: Timeline) -> np.ndarray:
    """(N, 1) the period δ [s] of the grid the probes sit on: the 1 kHz check's, duration / n with
    n = round(duration · :data:`EDGE_RATE`), the very division ``GaitOptions(sample_rate=1000).sample_times()``
    makes (``np.linspace`` puts its instants at j·δ), so that every probe instant is one of its samples."""
    return tl.bounds[:, -1:] / _grid_intervals(tl)


def _grid_intervals(tl: Timeline) -> np.ndarray:
    """(N, 1) n = round(duration · :data:`EDGE_RATE`) (at least 1), the grid's intervals and its last index."""
    return np.maximum(np.round(tl.bounds[:, -1:] * EDGE_RATE), 1.0)


def edge_times(tl: Timeline, index: np.ndarray) -> np.ndarray:
    """(N, E) the instants [s] of grid indices ``index`` (N, E) (:func:`contact_edge_indices`): index · δ, the
    grid's end at its last index."""
    return np.clip(index * grid_period(tl), tl.bounds[:, :1], tl.bounds[:, -1:])


def contact_edge_times(tl: Timeline, com: ComPlan, gravity: float, fractions: tuple[float, ...],
                       sample_period: float) -> np.ndarray:
    """Probe instants (N, E) [s] of :func:`contact_edge_indices` (the same arguments)."""
    return edge_times(tl, contact_edge_indices(tl, com, gravity, fractions, sample_period))


def contact_edge_indices(tl: Timeline, com: ComPlan, gravity: float, fractions: tuple[float, ...],
                         sample_period: float) -> np.ndarray:
    """Probe instants (N, E) as indices on the grid of :func:`grid_period` (int), sorted per gait and each once
    (a row with fewer repeats its last), at every contact edge of the plan (the table above).

    Args:
        tl, com: the gaits' timeline and CoM plan. gravity: g [m/s²].
        fractions: the normal-force thresholds, fractions of m g, whose crossings are probed.
        sample_period: h, the regular samples' period [s]: each cluster holds the K = ⌈h / δ⌉ grid instants from
            the edge, every 1 kHz instant up to the first regular sample.
    """
    if not (math.isfinite(sample_period) and sample_period > 0):
        raise ValueError(f"sample_period = {sample_period!r}: must be a finite number > 0 [s]")
    kind, bounds = tl.kind, tl.bounds
    delta = grid_period(tl)
    k_n = max(1, math.ceil(sample_period / EDGE_SPACING - 1e-9))
    s_n = EDGE_STENCIL

    def after(t: np.ndarray, guard: int = 0) -> np.ndarray:  # the first K grid instants at or after t (N,)
        return np.ceil(t[:, None] / delta - 1e-9) + np.arange(-guard - s_n, k_n + s_n)[None, :]

    def before(t: np.ndarray, guard: int = 0) -> np.ndarray:  # the last K grid instants at or before t
        return np.floor(t[:, None] / delta + 1e-9) - np.arange(-guard - s_n, k_n + s_n)[None, :]

    # the edges: (lo, hi, fraction, rising) of each threshold crossing, and the double-support boundaries
    los, his, fracs, ups, bounds_ds = [], [], [], [], []
    for ph in np.nonzero(kind == PHASE_STANCE)[0]:
        t0, t1 = bounds[:, ph], bounds[:, ph + 1]
        mid = 0.5 * (t0 + t1)
        for side, other in ((0, ph - 1), (1, ph + 1)):
            if not 0 <= other < kind.size:
                continue
            if kind[other] == PHASE_FLIGHT:
                for f in sorted(set(fractions)):
                    los.append(t0 if side == 0 else mid)
                    his.append(mid if side == 0 else t1)
                    fracs.append(f)
                    ups.append(side == 0)
            elif kind[other] == PHASE_DOUBLE:
                bounds_ds.append(t0 if side == 0 else t1)
    out = []
    if los:
        up = np.array(ups)
        tc = force_crossing(com, np.stack(los, axis=1), np.stack(his, axis=1), np.array(fracs), gravity, up)
        out += [after(tc[:, j], EDGE_GUARD) if up[j] else before(tc[:, j], EDGE_GUARD) for j in range(up.size)]
    for b in bounds_ds:
        out += [after(b), before(b)]
    if not out:
        return np.zeros((bounds.shape[0], 0), dtype=np.int64)
    index = np.clip(np.concatenate(out, axis=1), 0.0, _grid_intervals(tl))
    return _distinct(np.sort(index, axis=1).astype(np.int64))


def _distinct(t: np.ndarray) -> np.ndarray:
    """Sorted integer rows (N, E) without their repeats (the clusters of the two thresholds at one edge overlap), as
    (N, E') with E' the most distinct instants of any row; shorter rows end by repeating their last instant."""
    new = np.ones(t.shape, dtype=bool)
    new[:, 1:] = t[:, 1:] != t[:, :-1]
    count = new.sum(axis=1)
    width = int(count.max()) if t.size else 0
    order = np.argsort(~new, axis=1, kind="stable")[:, :width]  # the distinct instants first, in order
    out = np.take_along_axis(t, order, axis=1)
    last = np.take_along_axis(out, (count - 1)[:, None], axis=1)
    return np.where(np.arange(width)[None, :] < count[:, None], out, last)
