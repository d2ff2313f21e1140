"""The whole-body CoM plan: a polynomial per phase that obeys Newton in flight and a unilateral, friction-bounded
force in stance.

Every phase's CoM c(s) = (x, y, z) is a polynomial in the phase's normalised time s = (t − t_0)/T ∈ [0, 1].
Per phase, with P(s) = z̈ + g = f_z/m [m/s²] and ζ = 2s − 1:

=================  ==========================================================================================
phase              CoM
=================  ==========================================================================================
flight             c̈ = (0, 0, −g): the exact parabola of the take-off state, ẋ = S_f, ż(t_off) = √(2 g H_f)
running stance     P = F·(1 − ζ^(2n)) (zero at touchdown and take-off, largest at mid-stance); F from the impulse
                   balance ∫P dt = 2√(2gH_f) + g T_s; z is symmetric, so it leaves as it landed
start stance       z̈ + g = (1 − s^(2n))(g + b s + c s²): from rest (f_z = m g) to the take-off state
                   (z_st, √(2gH_f), −g); b, c from the take-off speed and height
stop stance        the start stance's profile over T_st reversed in time: from the landing state to rest
any stance         ẍ = P·(φ₀ + φ₁ζ), ÿ = P·(ψ₀ + ψ₁ζ): the horizontal force is a linear-in-time fraction of the
                   vertical one (|f_xy|/f_z = |(φ, ψ)| is the friction the step needs), solved from the phase's
                   end states; it vanishes wherever f_z does
double support     x, y: quintic from rest to the next stance's first state (start), and from rest to rest (stop)
=================  ==========================================================================================

So position, velocity and acceleration of the CoM are continuous at every phase boundary (the force is zero on
both sides of each touchdown and take-off), and the flight is ballistic exactly.

Horizontal distances (the redundancy of the six parameters, docs/model.md §3): a flight covers exactly S_f·T_f, so
the landing offset d_xs′ and the take-off offset d_xe′ used are d_xs and d_xe shifted by half the mismatch
m = D_s − d_xs − d_xe − S_f·T_f each: d_xs′ + d_xe′ + S_f T_f = D_s holds exactly, and the stance absorbs m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robot import Robot
from ._kernels import phase_polynomials, polynomial_product, polynomial_values
from .timeline import PHASE_DOUBLE, PHASE_FLIGHT, GaitOptions, Timeline

__all__ = ["ComPlan", "DEGREE", "plan_com", "poly_value", "quintic_hermite", "standing_com_height", "standing_offset"]

#: polynomial coefficients per phase and axis (degree DEGREE − 1)
DEGREE = 14


# ---------------------------------------------------------------- batched polynomials in s (ascending powers)


def _poly(*coefs: np.ndarray | float, shape: tuple[int, ...]) -> np.ndarray:
    out = np.zeros(shape + (DEGREE,))
    for j, c in enumerate(coefs):
        out[..., j] = c
    return out


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return polynomial_product(a, b)


def _integ(c: np.ndarray) -> np.ndarray:
    out = np.zeros_like(c)
    out[..., 1:] = c[..., :-1] / np.arange(1, DEGREE)
    return out


def _deriv(c: np.ndarray) -> np.ndarray:
    out = np.zeros_like(c)
    out[..., :-1] = c[..., 1:] * np.arange(1, DEGREE)
    return out


def poly_value(c: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """Horner: the polynomial with ascending coefficients c (..., D) at s (broadcast against c[..., 0]); compiled
    (:func:`rungait.gait._kernels.polynomial_values`)."""
    return polynomial_values(c, s)


def quintic_hermite(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray, v1: np.ndarray, a1: np.ndarray,
              dur: np.ndarray) -> np.ndarray:
    """Quintic in s with position, velocity [·/s] and acceleration [·/s²] p0, v0, a0 at s = 0 and p1, v1, a1 at
    s = 1 over a phase of ``dur`` seconds."""
    v0, v1, a0, a1 = v0 * dur, v1 * dur, a0 * dur**2, a1 * dur**2
    c3 = 10 * (p1 - p0) - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1
    c4 = -15 * (p1 - p0) + 8 * v0 + 7 * v1 + 1.5 * a0 - a1
    c5 = 6 * (p1 - p0) - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1
    return _poly(p0, v0, 0.5 * a0, c3, c4, c5, shape=np.shape(p0))


# ---------------------------------------------------------------- the plan


@dataclass(frozen=True, eq=False)
class ComPlan:
    """The CoM of N gaits as polynomials per phase.

    Attributes:
        bounds: (N, P + 1) phase boundaries [s].
        coef: (N, P, 3, D) x, y, z coefficients in the normalised phase time s [m].
        landing_offset, takeoff_offset: (N,) d_xs′ and d_xe′ actually used [m]. step_mismatch: (N,) m [m].
        stance_dip: (N,) depth of the periodic stance CoM below its touchdown height [m].
    """

    bounds: np.ndarray
    coef: np.ndarray
    landing_offset: np.ndarray
    takeoff_offset: np.ndarray
    step_mismatch: np.ndarray
    stance_dip: np.ndarray

    def rows(self, rows: slice) -> ComPlan:
        """The plan of the gaits ``rows`` only."""
        return ComPlan(self.bounds[rows], self.coef[rows], self.landing_offset[rows], self.takeoff_offset[rows],
                       self.step_mismatch[rows], self.stance_dip[rows])

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM position [m], velocity [m/s] and acceleration [m/s²], each (N, T, 3), at times ``t`` (T,) or (N, T).

        A time on a phase boundary takes the later phase (both agree to rounding: the plan is C² there).
        """
        n = self.bounds.shape[0]
        tt = np.broadcast_to(np.asarray(t, dtype=float), (n, np.shape(t)[-1]))
        return phase_polynomials(self.bounds, self.coef, tt)


def standing_com_height(robot: Robot, hip_height_ratio: float) -> float:
    """Whole-body CoM height [m] with the hip ``hip_height_ratio``·(thigh + shank) above the ankles, legs straight
    below it and the trunk upright."""
    return robot.ankle_height + hip_height_ratio * (robot.thigh_length + robot.shank_length) + standing_offset(robot)


def standing_offset(robot: Robot) -> float:
    """Height of the whole-body CoM above the hip centre when standing upright with straight legs [m] (< 0: the
    legs put it below the hips)."""
    tree = robot.tree
    z = np.zeros(tree.n_bodies)
    for b in range(1, tree.n_bodies):
        z[b] = z[tree.parent[b]] + tree.joint_origin[b, 2]
    return float((tree.mass * (z + tree.com[:, 2])).sum() / tree.mass.sum())


def _reverse(c: np.ndarray) -> np.ndarray:
    """Coefficients of p(1 − s) from those of p(s)."""
    one_minus = _poly(1.0, -1.0, shape=c.shape[:-1])
    out = np.zeros_like(c)
    power = _poly(1.0, shape=c.shape[:-1])
    for j in range(DEGREE):
        out = out + c[..., j : j + 1] * power
        power = _mul(power, one_minus)
    return out


def _from_rest(z: float, v_up: np.ndarray, dur: np.ndarray, g: float, k: int) -> np.ndarray:
    """Vertical CoM of a stance that starts at rest at height z (f_z = m g) and takes off at (z, v_up, −g):
    z̈ + g = (1 − s^(2k))·(g + b s + c s²), b and c from the take-off speed and height [m]."""
    n = v_up.shape[0]
    s2k = _poly(*([0.0] * (2 * k) + [1.0]), shape=(n,))
    base = _poly(1.0, shape=(n,)) - s2k
    terms = [_mul(base, _poly(*([0.0] * j + [1.0]), shape=(n,))) for j in range(3)]  # (1 − s^2k) s^j
    i1 = [_integ(t_) for t_ in terms]
    i2 = [_integ(t_) for t_ in i1]
    # ż(1) = T ∫(P − g) = v_up, z(1) − z = T² ∫∫(P − g) = 0
    r1 = v_up / dur + g - g * poly_value(i1[0], 1.0)
    r2 = 0.5 * g - g * poly_value(i2[0], 1.0)
    a11, a12, a21, a22 = poly_value(i1[1], 1.0), poly_value(i1[2], 1.0), poly_value(i2[1], 1.0), poly_value(i2[2], 1.0)
    det = a11 * a22 - a12 * a21
    b = (r1 * a22 - a12 * r2) / det
    c = (a11 * r2 - a21 * r1) / det
    p = g * terms[0] + b[:, None] * terms[1] + c[:, None] * terms[2]
    return _poly(z, shape=(n,)) + dur[:, None] ** 2 * _integ(_integ(p - _poly(g, shape=(n,))))


def _solve_ratio(p: np.ndarray, x0: np.ndarray, v0: np.ndarray, x1: np.ndarray | None, v1: np.ndarray,
                 dur: np.ndarray, zeta: np.ndarray, free_end: bool) -> np.ndarray:
    """Horizontal CoM of one stance, ẍ = P(φ₀ + φ₁ζ), from (x0, v0) to (x1, v1); with ``free_end`` x1 is free
    and φ(1) = 0 instead (the body comes to rest with no horizontal force). Returns its coefficients."""
    i1p, i1q = _integ(p), _integ(_mul(p, zeta))
    i2p, i2q = _integ(i1p), _integ(i1q)
    a11, a12 = poly_value(i1p, 1.0), poly_value(i1q, 1.0)
    r1 = (v1 - v0) / dur
    if free_end:  # φ₀ + φ₁ = 0 and the velocity condition
        phi0 = r1 / (a11 - a12)
        phi1 = -phi0
    else:
        a21, a22 = poly_value(i2p, 1.0), poly_value(i2q, 1.0)
        assert x1 is not None
        r2 = (x1 - x0 - v0 * dur) / dur**2
        det = a11 * a22 - a12 * a21
        phi0 = (r1 * a22 - a12 * r2) / det
        phi1 = (a11 * r2 - a21 * r1) / det
    c = _poly(x0, v0 * dur, shape=np.shape(x0))
    return c + dur[:, None] ** 2 * (phi0[:, None] * i2p + phi1[:, None] * i2q)


def _start_x(p: np.ndarray, z0: float, v0: np.ndarray, x1: np.ndarray, v1: np.ndarray, zmp0: float,
             dur: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """Horizontal CoM of the start stance: it enters at speed v0 where its ZMP, x0 − z0 φ(0), is the sole centre
    ``zmp0``, and leaves at (x1, v1). Unknowns x0, φ₀, φ₁ (a linear 3 × 3 system per gait)."""
    i1p, i1q = _integ(p), _integ(_mul(p, zeta))
    i2p, i2q = _integ(i1p), _integ(i1q)
    a11, a12 = poly_value(i1p, 1.0), poly_value(i1q, 1.0)
    a21, a22 = poly_value(i2p, 1.0), poly_value(i2q, 1.0)
    n = p.shape[0]
    mat = np.zeros((n, 3, 3))
    rhs = np.zeros((n, 3))
    # rows: velocity, position, ZMP at entry; columns: x0, φ₀, φ₁
    mat[:, 0, 1], mat[:, 0, 2], rhs[:, 0] = a11, a12, (v1 - v0) / dur
    mat[:, 1, 0], mat[:, 1, 1], mat[:, 1, 2] = 1.0 / dur**2, a21, a22
    rhs[:, 1] = (x1 - v0 * dur) / dur**2
    mat[:, 2, 0], mat[:, 2, 1], mat[:, 2, 2], rhs[:, 2] = 1.0, -z0, z0, zmp0
    sol = np.linalg.solve(mat, rhs[..., None])[..., 0]
    x0, phi0, phi1 = sol[:, 0], sol[:, 1], sol[:, 2]
    return _poly(x0, v0 * dur, shape=(n,)) + dur[:, None] ** 2 * (phi0[:, None] * i2p + phi1[:, None] * i2q)


def plan_com(params: np.ndarray, robot: Robot, options: GaitOptions, tl: Timeline) -> ComPlan:
    """The CoM of (N, 6) gaits on their timeline (vectorised over N; loops over the phases)."""
    d_xs, d_xe, d_s, h_f, s_f = params[:, 0], params[:, 1], params[:, 2], params[:, 4], params[:, 5]
    n = params.shape[0]
    g = robot.gravity
    t_st = options.step_time
    t_f, t_s = tl.flight_time, tl.stance_time
    v_up = np.sqrt(2.0 * g * np.maximum(h_f, 0.0))  # take-off vertical speed [m/s]
    z_st = standing_com_height(robot, options.hip_height_ratio)
    zeros, ones = np.zeros(n), np.ones(n)
    zeta = _poly(-1.0, 2.0, shape=(n,))

    mismatch = d_s - d_xs - d_xe - s_f * t_f
    land_off, to_off = d_xs + 0.5 * mismatch, d_xe + 0.5 * mismatch

    # periodic stance: P = F (1 − ζ^(2n)), mean 2n/(2n+1)
    k = options.stance_force_shape
    zeta2n = _poly(1.0, shape=(n,))
    for _ in range(2 * k):
        zeta2n = _mul(zeta2n, zeta)
    shape_p = _poly(1.0, shape=(n,)) - zeta2n
    force = (2.0 * v_up + g * t_s) / (t_s * (2 * k) / (2 * k + 1))
    p_run = force[:, None] * shape_p
    z_run = _poly(z_st, -v_up * t_s, shape=(n,)) + t_s[:, None] ** 2 * _integ(_integ(p_run - _poly(g, shape=(n,))))
    dip = z_st - poly_value(z_run, 0.5)

    # lateral sway amplitude: the mid-stance ZMP y − z ψ under the stance ankle
    p_lat = options.sway_gain * 0.5 * robot.hip_width
    i2p_half = poly_value(_integ(_integ(p_run)), 0.5)
    bracket = 0.5 * t_f + 0.5 * t_s - 2.0 / (g * t_st) * (t_s**2 * i2p_half - (z_st - dip))
    v_y = p_lat / bracket
    y_td = 0.5 * v_y * t_f

    n_ph = tl.n_phases
    coef = np.zeros((n, n_ph, 3, DEGREE))
    sole_mid = 0.5 * (robot.sole_rectangle[0] + robot.sole_rectangle[1])  # sole centre ahead of the ankle [m]
    # states carried from phase to phase: position, velocity per axis
    state: dict[str, np.ndarray] = {}
    n_run = options.n_running_steps
    stance_index = 0
    stop_phase = n_ph - 2
    for ph in range(n_ph):
        dur = tl.bounds[:, ph + 1] - tl.bounds[:, ph]
        kind = tl.kind[ph]
        if kind == PHASE_FLIGHT:
            for a in range(3):
                x0, v0 = state[f"p{a}"], state[f"v{a}"]
                acc = -g if a == 2 else 0.0
                coef[:, ph, a] = _poly(x0, v0 * dur, 0.5 * acc * dur**2, shape=(n,))
                state[f"p{a}"] = poly_value(coef[:, ph, a], 1.0)
                state[f"v{a}"] = poly_value(_deriv(coef[:, ph, a]), 1.0) / dur
            continue
        if kind == PHASE_DOUBLE:
            continue  # filled once the neighbouring stances are known
        side = 1.0 if tl.stance_foot[ph] == 0 else -1.0
        k_step = stance_index
        stance_index += 1
        x_foot = k_step * d_s
        if ph == 1:  # start stance: from rest to the take-off state
            pz = _from_rest(z_st, v_up, dur, g, k)
            # it enters the first stance halfway to the stance foot at half the running sway speed, so that the
            # start's double support need not throw the body sideways
            y0, vy0 = 0.5 * p_lat * side * ones, 0.5 * v_y * side
        else:
            x0, vx0 = state["p0"], state["v0"]
            y0, vy0 = state["p1"], state["v1"]
            if ph == stop_phase:
                pz = _reverse(_from_rest(z_st, v_up, dur, g, k))  # the start's take-off, reversed in time
            else:
                pz = z_run.copy()
        if ph == 1:
            z_acc = _deriv(_deriv(pz)) / dur[:, None] ** 2
            p_force = z_acc + _poly(g, shape=(n,))
            cx = _start_x(p_force, z_st, 0.5 * s_f, x_foot + to_off, s_f, sole_mid, dur, zeta)
            cy = _solve_ratio(p_force, y0, vy0, y_td * side, -v_y * side, dur, zeta, free_end=False)
        elif ph == stop_phase:
            z_acc = _deriv(_deriv(pz)) / dur[:, None] ** 2
            p_force = z_acc + _poly(g, shape=(n,))
            cx = _solve_ratio(p_force, x0, vx0, None, zeros, dur, zeta, free_end=True)
            cy = _solve_ratio(p_force, y0, vy0, None, zeros, dur, zeta, free_end=True)
        else:
            p_force = p_run
            cx = _solve_ratio(p_force, x0, vx0, x_foot + to_off, s_f, dur, zeta, free_end=False)
            cy = _solve_ratio(p_force, y0, vy0, y_td * side, -v_y * side, dur, zeta, free_end=False)
        coef[:, ph, 0], coef[:, ph, 1], coef[:, ph, 2] = cx, cy, pz
        for a in range(3):
            c = coef[:, ph, a]
            state[f"p{a}"] = poly_value(c, 1.0)
            state[f"v{a}"] = poly_value(_deriv(c), 1.0) / dur
        if ph == 1:
            first = coef[:, ph]
    # double support: start from rest to the first stance, stop from the stop stance to rest over the feet
    dur0 = tl.bounds[:, 1] - tl.bounds[:, 0]
    dur1 = tl.bounds[:, 2] - tl.bounds[:, 1]
    a_first = poly_value(_deriv(_deriv(first)), 0.0) / dur1[:, None] ** 2  # (N, 3)
    v_first = poly_value(_deriv(first), 0.0) / dur1[:, None]
    p_first = poly_value(first, 0.0)
    # at rest before the start, as far behind the first stance's entry as a uniform acceleration covers
    x_rest = p_first[:, 0] - 0.5 * v_first[:, 0] * dur0
    start = np.stack([x_rest, zeros, z_st * ones], axis=1)
    for a in range(3):
        coef[:, 0, a] = quintic_hermite(start[:, a], zeros, zeros, p_first[:, a], v_first[:, a], a_first[:, a], dur0)
    last = coef[:, stop_phase]
    dur_s = tl.bounds[:, stop_phase + 1] - tl.bounds[:, stop_phase]
    dur_e = tl.bounds[:, -1] - tl.bounds[:, -2]
    p_last = poly_value(last, 1.0)
    v_last = poly_value(_deriv(last), 1.0) / dur_s[:, None]
    a_last = poly_value(_deriv(_deriv(last)), 1.0) / dur_s[:, None] ** 2
    rest = np.stack([n_run * d_s, zeros, z_st * ones], axis=1)
    for a in range(3):
        coef[:, -1, a] = quintic_hermite(p_last[:, a], v_last[:, a], a_last[:, a], rest[:, a], zeros, zeros, dur_e)
    return ComPlan(bounds=tl.bounds, coef=coef, landing_offset=land_off, takeoff_offset=to_off,
                   step_mismatch=mismatch, stance_dip=dip)
