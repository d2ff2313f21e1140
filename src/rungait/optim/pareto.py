"""Pareto machinery: constraint violation, constraint domination, non-dominated sorting, crowding, bounded archive.

Constraint domination follows Deb's feasibility rules (Deb 2000, "An efficient constraint handling method for
genetic algorithms"; also used by NSGA-II): a feasible point beats any infeasible one; of two infeasible points the
one with the smaller total violation wins; of two feasible points Pareto dominance decides. A row with any non-finite
value in ``F`` or ``G`` gets violation ``+inf``: it is infeasible, loses to every finite row, and :class:`Archive`
never admits it.

Everything is vectorised over the population; the only Python loops are over fronts and archive removals.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Archive",
    "alpha_dominated",
    "constraint_violation",
    "crowding_distance",
    "dominance_cross",
    "dominance_matrix",
    "dominates",
    "hv_contributions_2d",
    "non_dominated_mask",
    "non_dominated_sort",
    "rank_crowding_order",
    "scalar_better",
    "truncate",
    "truncate_nearest",
    "truncate_reference",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]


def constraint_violation(F: FloatArray, G: FloatArray, n_eq: int = 0, eq_tol: float = 1e-4) -> FloatArray:
    """Total violation per row ``(N,)``; 0 means feasible; ``+inf`` if the row has NaN or inf.

    The first ``n_constr - n_eq`` columns of ``G`` are inequalities ``g <= 0`` and contribute ``max(g, 0)``; the
    last ``n_eq`` columns are equalities ``h = 0``, satisfied within ``eq_tol``, and contribute
    ``max(|h| - eq_tol, 0)`` (the usual tolerance form, e.g. CEC 2006 and pymoo, with 1e-4 as there).
    """
    F = np.asarray(F, dtype=float)
    G = np.asarray(G, dtype=float)
    n = F.shape[0]
    if G.size:
        if n_eq:
            G = np.concatenate([G[:, : G.shape[1] - n_eq], np.abs(G[:, G.shape[1] - n_eq :]) - eq_tol], axis=1)
        with np.errstate(invalid="ignore"):
            cv = np.sum(np.maximum(G, 0.0), axis=1)
        bad = ~np.all(np.isfinite(G), axis=1)
    else:
        cv = np.zeros(n)
        bad = np.zeros(n, dtype=bool)
    # reshape(n, -1) cannot infer the width of an empty array (an empty archive), so that case is spelled out.
    bad |= ~np.all(np.isfinite(F.reshape(n, -1) if n else np.zeros((0, 0))), axis=1)
    cv = np.where(bad | ~np.isfinite(cv), np.inf, cv)
    return cv.astype(float)


def dominates(Fa: FloatArray, cva: FloatArray, Fb: FloatArray, cvb: FloatArray) -> BoolArray:
    """Row-wise constraint domination: ``out[i]`` is True when ``(Fa[i], cva[i])`` dominates ``(Fb[i], cvb[i])``."""
    fa = cva == 0
    fb = cvb == 0
    with np.errstate(invalid="ignore"):
        pareto = np.all(Fa <= Fb, axis=1) & np.any(Fa < Fb, axis=1)
    return (fa & ~fb) | (fa & fb & pareto) | (~fa & ~fb & (cva < cvb))


def dominance_matrix(F: FloatArray, cv: FloatArray) -> BoolArray:
    """``D[i, j]`` is True when row ``i`` constraint-dominates row ``j``; ``(N, N)``."""
    feas = cv == 0
    with np.errstate(invalid="ignore"):
        le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
        lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    both = feas[:, None] & feas[None, :]
    d = both & le & lt
    d |= feas[:, None] & ~feas[None, :]
    d |= ~feas[:, None] & ~feas[None, :] & (cv[:, None] < cv[None, :])
    return d


def dominance_cross(Fa: FloatArray, cva: FloatArray, Fb: FloatArray, cvb: FloatArray) -> BoolArray:
    """``D[i, j]`` is True when row ``i`` of set a constraint-dominates row ``j`` of set b; ``(Na, Nb)``."""
    fa = cva == 0
    fb = cvb == 0
    with np.errstate(invalid="ignore"):
        le = np.all(Fa[:, None, :] <= Fb[None, :, :], axis=2)
        lt = np.any(Fa[:, None, :] < Fb[None, :, :], axis=2)
    d = fa[:, None] & fb[None, :] & le & lt
    d |= fa[:, None] & ~fb[None, :]
    d |= ~fa[:, None] & ~fb[None, :] & (cva[:, None] < cvb[None, :])
    return d


def non_dominated_mask(F: FloatArray, cv: FloatArray) -> BoolArray:
    """Mask of the rows that no other row constraint-dominates."""
    if F.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    return ~np.any(dominance_matrix(F, cv), axis=0)


def non_dominated_sort(F: FloatArray, cv: FloatArray) -> IntArray:
    """Front index per row (0 = non-dominated), under constraint domination."""
    n = F.shape[0]
    rank = np.full(n, -1, dtype=np.intp)
    if n == 0:
        return rank
    d = dominance_matrix(F, cv)
    counts = d.sum(axis=0)
    front = 0
    current = np.flatnonzero(counts == 0)
    while current.size:
        rank[current] = front
        counts = counts - d[current].sum(axis=0)
        counts[rank >= 0] = -1
        current = np.flatnonzero(counts == 0)
        front += 1
    return rank


def crowding_distance(F: FloatArray) -> FloatArray:
    """NSGA-II crowding distance ``(N,)``: boundary points get ``inf``; each objective is scaled by its range."""
    n, m = F.shape
    if n <= 2:
        return np.full(n, np.inf)
    order = np.argsort(F, axis=0, kind="stable")
    Fs = np.take_along_axis(F, order, axis=0)
    span = Fs[-1] - Fs[0]
    span = np.where(span > 0, span, 1.0)
    gaps = (Fs[2:] - Fs[:-2]) / span
    cd_sorted = np.zeros((n, m))
    cd_sorted[0] = np.inf
    cd_sorted[-1] = np.inf
    cd_sorted[1:-1] = gaps
    cd = np.zeros((n, m))
    np.put_along_axis(cd, order, cd_sorted, axis=0)
    return cd.sum(axis=1)


def hv_contributions_2d(F: FloatArray) -> FloatArray:
    """Exclusive hypervolume contribution of each point of a mutually non-dominated 2-objective set.

    The two extreme points get ``inf`` (their contribution depends on the reference point, and they anchor the
    spread). Interior point i, in f1 order: ``(f1[i+1] - f1[i]) * (f2[i-1] - f2[i])``.
    """
    n = F.shape[0]
    if n <= 2:
        return np.full(n, np.inf)
    order = np.lexsort((F[:, 1], F[:, 0]))
    Fs = F[order]
    c = np.full(n, np.inf)
    c[1:-1] = (Fs[2:, 0] - Fs[1:-1, 0]) * (Fs[:-2, 1] - Fs[1:-1, 1])
    out = np.empty(n)
    out[order] = c
    return out


def alpha_dominated(F: FloatArray, alpha: float) -> BoolArray:
    """Mask of the rows ``(N,)`` alpha-dominated by another row (Ikeda, Kita & Kobayashi 2001), in objectives scaled
    to [0, 1] by the rows' own range: x alpha-dominates y when, for every objective i,
    ``(z_i(x) - z_i(y)) + alpha * sum_{j != i} (z_j(x) - z_j(y)) <= 0``, with strict inequality for one. With
    ``alpha = 0`` this is Pareto dominance; with ``alpha > 0`` a point that is better than another in one objective by
    less than ``alpha`` times what it loses in the others counts as dominated (a "dominance resistant" point)."""
    n = F.shape[0]
    if n < 2:
        return np.zeros(n, dtype=bool)
    lo, hi = F.min(axis=0), F.max(axis=0)
    Z = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    diff = Z[:, None, :] - Z[None, :, :]  # diff[x, y] = z(x) - z(y)
    g = (1.0 - alpha) * diff + alpha * diff.sum(axis=2, keepdims=True)
    dom = np.all(g <= 0.0, axis=2) & np.any(g < 0.0, axis=2)
    np.fill_diagonal(dom, False)
    return np.any(dom, axis=0)


def truncate_reference(F: FloatArray, capacity: int, mode: str = "crowding") -> BoolArray:
    """Mask of the points kept when removing, one at a time, the smallest crowding distance (or 2-D HV
    contribution), recomputed from scratch after each removal; ties go to the lowest index. The specification of
    :func:`truncate`, which gives the same result faster."""
    alive = np.ones(len(F), dtype=bool)
    while alive.sum() > capacity:
        idx = np.flatnonzero(alive)
        key = hv_contributions_2d(F[idx]) if mode == "hv" and F.shape[1] == 2 else crowding_distance(F[idx])
        alive[idx[int(np.argmin(key))]] = False
    return alive


def truncate_nearest(F: FloatArray, capacity: int) -> BoolArray:
    """SPEA2-style truncation (Zitzler, Laumanns & Thiele 2001), two-neighbour form: repeatedly remove the point
    closest to its nearest neighbour (ties: to its second nearest), in objectives scaled to [0, 1]."""
    n = F.shape[0]
    alive = np.ones(n, dtype=bool)
    if n <= capacity:
        return alive
    lo, hi = F.min(axis=0), F.max(axis=0)
    Z = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    D = np.sqrt(((Z[:, None, :] - Z[None, :, :]) ** 2).sum(axis=2))
    np.fill_diagonal(D, np.inf)
    part = np.partition(D, 1, axis=1)[:, :2]
    n_alive = n
    while n_alive > capacity:
        d1 = np.where(alive, part[:, 0], np.inf)
        cand = np.flatnonzero(d1 == d1.min())
        j = int(cand[np.argmin(part[cand, 1])])
        alive[j] = False
        # Only rows that had j among their two nearest neighbours change.
        hit = np.flatnonzero(alive & (D[:, j] <= part[:, 1]))
        D[j, :] = np.inf
        D[:, j] = np.inf
        if hit.size:
            part[hit] = np.partition(D[hit], 1, axis=1)[:, :2]
        n_alive -= 1
    return alive


def truncate(F: FloatArray, capacity: int, mode: str = "crowding") -> BoolArray:
    """Same result as :func:`truncate_reference`, updating only the removed point's neighbours (linked lists)."""
    n, m = F.shape
    alive = np.ones(n, dtype=bool)
    if n <= capacity:
        return alive
    if mode == "nearest":
        return truncate_nearest(F, capacity)
    if m == 1 or n <= 3:
        return truncate_reference(F, capacity, mode)
    hv = mode == "hv" and m == 2
    orders = [np.lexsort((F[:, 1], F[:, 0]))] if hv else [np.argsort(F[:, k], kind="stable") for k in range(m)]
    prev = np.full((len(orders), n), -1, dtype=np.intp)
    nxt = np.full((len(orders), n), -1, dtype=np.intp)
    for k, o in enumerate(orders):
        prev[k, o[1:]] = o[:-1]
        nxt[k, o[:-1]] = o[1:]
    span = np.array([F[o[-1], k] - F[o[0], k] for k, o in enumerate(orders)]) if not hv else np.ones(1)
    span = np.where(span > 0, span, 1.0)

    def value(i: int) -> float:
        if hv:
            p, q = prev[0, i], nxt[0, i]
            if p < 0 or q < 0:
                return np.inf
            return float((F[q, 0] - F[i, 0]) * (F[p, 1] - F[i, 1]))
        total = 0.0
        for k in range(m):
            p, q = prev[k, i], nxt[k, i]
            if p < 0 or q < 0:
                return np.inf
            total += (F[q, k] - F[p, k]) / span[k]
        return total

    key = hv_contributions_2d(F) if hv else crowding_distance(F)
    # Removed points get +inf; alive boundary points (inf) get the largest float so that argmin never picks a
    # removed point while an alive one exists, and ties still resolve to the lowest index.
    big = np.finfo(float).max
    sort_key = np.where(np.isinf(key), big, key)
    n_alive = n
    # Greedy removal is inherently sequential (each removal changes its neighbours' values), so this loop runs
    # once per excess point, with O(n_obj) work each; everything per-point above is vectorised.
    while n_alive > capacity:
        j = int(np.argmin(sort_key))
        if sort_key[j] == big:
            # Only boundary points are left: removing one changes spans and boundaries, so redo it from scratch.
            idx = np.flatnonzero(alive)
            sub = truncate_reference(F[idx], capacity, mode)
            alive[idx[~sub]] = False
            return alive
        alive[j] = False
        sort_key[j] = np.inf
        n_alive -= 1
        touched = []
        for k in range(len(orders)):
            p, q = prev[k, j], nxt[k, j]
            if p >= 0:
                nxt[k, p] = q
                touched.append(p)
            if q >= 0:
                prev[k, q] = p
                touched.append(q)
        for i in touched:
            v = value(i)
            sort_key[i] = big if np.isinf(v) else v
    return alive


def rank_crowding_order(F: FloatArray, cv: FloatArray) -> tuple[IntArray, IntArray, FloatArray]:
    """Order rows best first by (front ascending, crowding descending); return ``(order, rank, crowding)``.

    For one objective this is the order of Deb's feasibility rules: feasible by ``F`` ascending, then infeasible
    by violation ascending.
    """
    n = F.shape[0]
    cd = np.zeros(n)
    if F.shape[1] > 1:
        rank = non_dominated_sort(F, cv)
        for r in np.unique(rank):
            # Rows with NaN/inf (violation inf) form the last front; their distances would be NaN, so they get 0.
            idx = np.flatnonzero((rank == r) & np.isfinite(cv))
            cd[idx] = crowding_distance(F[idx])
        order = np.lexsort((-cd, rank))
    else:
        # A single objective has total order within the feasible set; crowding would only add noise.
        key = np.where(cv == 0, F[:, 0], np.inf)
        order = np.lexsort((np.arange(n), key, cv))
        rank = np.empty(n, dtype=np.intp)
        rank[order] = np.arange(n)
    return order.astype(np.intp), rank, cd


def scalar_better(fa: FloatArray, cva: FloatArray, fb: FloatArray, cvb: FloatArray) -> BoolArray:
    """Feasibility rules for one scalar per row: True where ``a`` is strictly better than ``b``."""
    fa_ok = cva == 0
    fb_ok = cvb == 0
    return (fa_ok & ~fb_ok) | (fa_ok & fb_ok & (fa < fb)) | (~fa_ok & ~fb_ok & (cva < cvb))


class Archive:
    """Bounded external archive of mutually non-dominated points (constraint domination).

    When more than ``capacity`` points are non-dominated, the most redundant point is removed one at a time and the
    measure is updated after each removal; removing all excess points at once would empty whole crowded regions.
    The measure (``truncation``) is the exact 2-D hypervolume contribution (``hv``, SMS-EMOA), the distance to the
    nearest neighbour (``nearest``, SPEA2) or the crowding distance (``crowding``, NSGA-II and SMPSO's archive);
    ``auto`` is ``hv`` for 2 objectives and ``nearest`` for more. Leaders are still chosen on crowding distance.
    Rows with NaN or inf anywhere are never admitted. Points with identical objective vectors are kept once (the
    earliest).

    Attributes:
        capacity: the maximum number of members.
        X, F, G, cv: the members, in admission order.
        crowding: crowding distance of each member (``inf`` at the extremes), used for leader selection.
    """

    def __init__(
        self, capacity: int, n_var: int, n_obj: int, n_constr: int, truncation: str = "auto", leader_alpha: float = 0.0
    ) -> None:
        if capacity < 1:
            raise ValueError(f"archive capacity must be >= 1, got {capacity}")
        if truncation not in ("auto", "crowding", "hv", "nearest"):
            raise ValueError(f"archive truncation must be 'auto', 'crowding', 'hv' or 'nearest', got {truncation!r}")
        self.capacity = int(capacity)
        # "hv" removes the smallest exclusive hypervolume contribution (exact for 2 objectives, SMS-EMOA's rule);
        # with 3 or more objectives exact contributions are too costly, so it falls back to "nearest" (SPEA2-style),
        # which measured better than crowding there. "auto" is "hv" for 2 objectives and "nearest" for more.
        if n_obj == 1:
            truncation = "crowding"  # capacity 1 holds the single best point; any rule gives the same
        elif truncation == "auto" or (truncation == "hv" and n_obj != 2):
            truncation = "hv" if n_obj == 2 else "nearest"
        self.truncation = truncation
        # Leaders only from the members no other member alpha-dominates (3 or more objectives; see select_leaders).
        self.leader_alpha = float(leader_alpha) if n_obj >= 3 else 0.0
        self.leader_ok: BoolArray | None = None
        self.X = np.zeros((0, n_var))
        self.F = np.zeros((0, n_obj))
        self.G = np.zeros((0, n_constr))
        self.cv = np.zeros(0)
        self.crowding = np.zeros(0)

    def __len__(self) -> int:
        return int(self.X.shape[0])

    def update(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray | None = None) -> None:
        """Offer a batch of evaluated points; keep the non-dominated ones, truncated to ``capacity``."""
        if cv is None:
            cv = constraint_violation(F, G)
        ok = np.isfinite(cv)
        if not np.any(ok):
            return
        Fb, cb = F[ok], cv[ok]
        # The archive is already mutually non-dominated, so only archive-vs-new and new-vs-new pairs are needed.
        new_ok = ~np.any(dominance_cross(self.F, self.cv, Fb, cb), axis=0) & ~np.any(dominance_matrix(Fb, cb), axis=0)
        old_ok = ~np.any(dominance_cross(Fb, cb, self.F, self.cv), axis=0)
        Xa = np.concatenate([self.X[old_ok], X[ok][new_ok]])
        Fa = np.concatenate([self.F[old_ok], Fb[new_ok]])
        Ga = np.concatenate([self.G[old_ok], G[ok][new_ok]])
        ca = np.concatenate([self.cv[old_ok], cb[new_ok]])
        # Duplicates in objective space add no information and would crowd out real diversity.
        _, first = np.unique(np.column_stack([Fa, ca]), axis=0, return_index=True)
        keep = np.sort(first)
        Xa, Fa, Ga, ca = Xa[keep], Fa[keep], Ga[keep], ca[keep]
        alive = truncate(Fa, self.capacity, self.truncation)
        self.X, self.F, self.G, self.cv = Xa[alive], Fa[alive], Ga[alive], ca[alive]
        self.crowding = crowding_distance(self.F) if self.F.shape[1] > 1 else np.full(len(self), np.inf)
        if self.leader_alpha > 0.0:
            self.leader_ok = ~alpha_dominated(self.F, self.leader_alpha) if len(self) > 2 else None

    def select_leaders(self, rng: np.random.Generator, n: int) -> IntArray:
        """Binary tournament on crowding distance (larger wins): ``n`` member indices, one per particle. With
        ``leader_alpha > 0`` (3 or more objectives) both contestants are drawn from the members that no other member
        alpha-dominates (:func:`alpha_dominated`), when there are at least two of them."""
        size = len(self)
        if size == 0:
            raise RuntimeError("cannot select a leader from an empty archive")
        if self.leader_ok is not None and int(self.leader_ok.sum()) >= 2:
            # leader_alpha > 0: the tournament is among the members that no other member alpha-dominates.
            pool = np.flatnonzero(self.leader_ok)
            pairs = pool[rng.integers(0, len(pool), size=(n, 2))]
        else:
            pairs = rng.integers(0, size, size=(n, 2))
        a, b = pairs[:, 0], pairs[:, 1]
        return np.where(self.crowding[a] >= self.crowding[b], a, b).astype(np.intp)
