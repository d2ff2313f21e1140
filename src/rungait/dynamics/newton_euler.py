"""Batched Newton–Euler inverse dynamics of the floating-base tree, with the contact wrench applied to the feet.

One numba kernel does, for each sample (in blocks of samples, each step over a whole block: :func:`_ne_range`) and
with no allocation in its loop (scratch arrays are allocated once per thread chunk):

1. the forward recursion, world frame: body rotation R_b = R_p·Rot_k(q), origin p_b = p_p + R_p·o_b, angular
   velocity ω_b = ω_p + q̇ z_b, angular acceleration ω̇_b = ω̇_p + q̈ z_b + q̇ ω_p × z_b and origin acceleration
   a_b = a_p + ω̇_p × r + ω_p × (ω_p × r) (z_b the joint axis in the world, r = p_b − p_p);
2. each body's inertial-minus-gravity wrench about the world origin, f_b = m_b(c̈_b − g),
   n_b = c_b × f_b + R_b(I_b ω̇'_b + ω'_b × I_b ω'_b) (primes: body-frame vectors);
3. the backward pass: subtree wrenches F_b accumulate into their parents; the root's is the *ground wrench*
   (f, n_O) the motion needs, world frame, about the world origin. Its ZMP on z = 0 gives the double-support split;
4. the contact wrenches (see :mod:`rungait.dynamics.contact`) and the joint torques
   τ_j = z_b · ((N_b − W_b) − p_b × (F_b − W_b^f)), where W_b is the contact wrench applied below joint j.

In flight no contact wrench is applied, so τ is the torque that produces the joint accelerations given the base
motion, and the unbalanced root wrench is the flight residual.

Gravity is ``robot.gravity`` along −z.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numba
import numpy as np
from numba import njit, prange

from ..config import PARALLEL_MIN_SAMPLES
from ..errors import ConfigError
from ..robot import Robot
from .contact import double_support_share
from .kinematics import TreeArrays, tree_arrays

__all__ = ["MotionLike", "InverseDynamics", "inverse_dynamics", "FZ_EPS", "PARALLEL_MIN_SAMPLES"]

#: normal force [N] below which the kernel does not divide by f_z (the split falls back to 50/50)
FZ_EPS = 1e-9

#: samples per block of the kernel's structure-of-arrays scratch (:func:`_ne_range`)
NE_BLOCK = 16


class MotionLike(Protocol):
    """The fields of :class:`~rungait.gait.GaitTrajectory` the dynamics read (any object with them works)."""

    @property
    def base_pos(self) -> np.ndarray: ...

    @property
    def base_rot(self) -> np.ndarray: ...

    @property
    def base_ang_vel(self) -> np.ndarray: ...

    @property
    def base_lin_acc(self) -> np.ndarray: ...

    @property
    def base_ang_acc(self) -> np.ndarray: ...

    @property
    def q(self) -> np.ndarray | None: ...  # None only with inverse_dynamics' cos_sin

    @property
    def qd(self) -> np.ndarray: ...

    @property
    def qdd(self) -> np.ndarray: ...

    @property
    def contact(self) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class InverseDynamics:
    """Inverse-dynamics results for samples of shape ``(N, T)``.

    Attributes:
        tau: (N, T, 12) joint torques in URDF order, contact wrenches applied [N·m].
        ground_wrench: (N, T, 6) total wrench [f, n_O] the ground must supply, world frame about the world origin
            [N, N·m] (in flight: the residual the motion would need).
        contact_wrench: (N, T, 2, 6) the part applied to the left / right foot, same frame; zero in flight.
        rotational_moment: (N, T, 3) Σ_b d(I_b ω_b)/dt, the links' rotational-inertia moment [N·m]; the point-mass
            (paper) model is the ground wrench with this removed from n_O.
        com, com_acc: (N, T, 3) whole-body CoM [m] and its acceleration [m/s²].
        sole_pos: (N, T, 2, 3) ``*_sole`` frame origins from forward kinematics [m].
        sole_rot: (N, T, 2, 3, 3) their rotations. sole_center: (N, T, 2, 3) sole centres [m].
        abs_power: (N, T) Σ_j |τ_j q̇_j|, the total absolute joint power [W].
        total_mass: m [kg]. gravity: g [m/s²].
    """

    tau: np.ndarray
    ground_wrench: np.ndarray
    contact_wrench: np.ndarray
    rotational_moment: np.ndarray
    com: np.ndarray
    com_acc: np.ndarray
    sole_pos: np.ndarray
    sole_rot: np.ndarray
    sole_center: np.ndarray
    abs_power: np.ndarray
    total_mass: float
    gravity: float

    @property
    def pointmass_wrench(self) -> np.ndarray:
        """(N, T, 6) ground wrench of the paper's point-mass model (no link rotational inertia) [N, N·m]."""
        w = self.ground_wrench.copy()
        w[..., 3:] -= self.rotational_moment
        return w


@njit(cache=True, nogil=True, fastmath={"contract", "nsz", "arcp"})
def _ne_range(lo, hi, tree, ins, outs):  # pragma: no cover - numba
    """Samples lo..hi-1, in blocks of :data:`NE_BLOCK` samples. One call per chunk: a call per sample cost as much
    as the sample.

    Structure of arrays: the scratch holds a block of samples per body quantity, ``X[body, component, sample]``,
    and every step of the recursion runs over the block's samples in its innermost loop. The compiler runs the body
    wrenches' loop as SIMD instructions; it keeps the forward pass, the backward pass and the torques scalar (it
    declines them for the run-time overlap checks they would need). Even so, the per-sample form of the same
    arithmetic, with its work arrays passed in, took about 2.5× as long (the kernel alone, 12 840 samples). Each
    sample's operations and their order are the same in both forms, and so are the results, bit for bit (but for
    the sign of a NaN).

    ``tree`` is the robot's :class:`~rungait.dynamics.kinematics.TreeArrays`; ``ins`` = (base_pos, base_rot,
    base_w, base_a, base_dw, q, cq, sq, qd, qdd, contact) (M, …), cq and sq the cosines and sines of q if they
    have rows (then q is not read); ``outs`` = (tau, wrench, cwrench, rotm, comp, coma, solep, soler, solec, apow)
    (M, …).
    """
    parent, axis, origin, mass, com, inertia = tree.parent, tree.axis, tree.origin, tree.mass, tree.com, tree.inertia
    chain, foot, sole_off, sole_c, g = tree.chain, tree.foot, tree.sole_offset, tree.sole_center, tree.gravity
    base_pos, base_rot, base_w, base_a, base_dw, q, cq_in, sq_in, qd, qdd, contact = ins
    given = cq_in.shape[0] > 0
    tau, wrench, cwrench, rotm, comp, coma, solep, soler, solec, apow = outs
    nb = parent.shape[0]
    # the scratch, allocated here: the compiler then knows that no two of these arrays overlap and vectorises the
    # loops over a block's samples (passed in from the caller, the same loops took twice as long)
    R = np.empty((nb, 9, NE_BLOCK))
    P = np.empty((nb, 3, NE_BLOCK))
    W = np.empty((nb, 3, NE_BLOCK))
    DW = np.empty((nb, 3, NE_BLOCK))
    A = np.empty((nb, 3, NE_BLOCK))
    Z = np.zeros((nb, 3, NE_BLOCK))
    F = np.empty((nb, 6, NE_BLOCK))
    S = np.empty((9, NE_BLOCK))
    C = np.empty((nb, 2, NE_BLOCK))
    mt = 0.0
    for b in range(nb):
        mt += mass[b]
    for i0 in range(lo, hi, NE_BLOCK):
        n = min(NE_BLOCK, hi - i0)
        # the root: the base's pose and motion
        for j in range(n):
            i = i0 + j
            for r in range(3):
                P[0, r, j] = base_pos[i, r]
                W[0, r, j] = base_w[i, r]
                DW[0, r, j] = base_dw[i, r]
                A[0, r, j] = base_a[i, r]
                for c in range(3):
                    R[0, 3 * r + c, j] = base_rot[i, r, c]
        # the joints' cosines and sines (given, or from q)
        for b in range(1, nb):
            for j in range(n):
                i = i0 + j
                if given:
                    C[b, 0, j] = cq_in[i, b - 1]
                    C[b, 1, j] = sq_in[i, b - 1]
                else:
                    C[b, 0, j] = np.cos(q[i, b - 1])
                    C[b, 1, j] = np.sin(q[i, b - 1])
        # 1. the forward recursion
        for b in range(1, nb):
            pp = parent[b]
            k = axis[b]
            ci = (k + 1) % 3
            cj = (k + 2) % 3
            o0 = origin[b, 0]
            o1 = origin[b, 1]
            o2 = origin[b, 2]
            for j in range(n):
                i = i0 + j
                vb = qd[i, b - 1]
                ab = qdd[i, b - 1]
                cq = C[b, 0, j]
                sq = C[b, 1, j]
                # r = R_p o_b, the joint offset in world axes
                ox = R[pp, 0, j] * o0 + R[pp, 1, j] * o1 + R[pp, 2, j] * o2
                oy = R[pp, 3, j] * o0 + R[pp, 4, j] * o1 + R[pp, 5, j] * o2
                oz = R[pp, 6, j] * o0 + R[pp, 7, j] * o1 + R[pp, 8, j] * o2
                P[b, 0, j] = P[pp, 0, j] + ox
                P[b, 1, j] = P[pp, 1, j] + oy
                P[b, 2, j] = P[pp, 2, j] + oz
                for r in range(3):
                    ri = R[pp, 3 * r + ci, j]
                    rj = R[pp, 3 * r + cj, j]
                    R[b, 3 * r + k, j] = R[pp, 3 * r + k, j]
                    R[b, 3 * r + ci, j] = cq * ri + sq * rj
                    R[b, 3 * r + cj, j] = -sq * ri + cq * rj
                zx = R[pp, k, j]
                zy = R[pp, 3 + k, j]
                zz = R[pp, 6 + k, j]
                Z[b, 0, j] = zx
                Z[b, 1, j] = zy
                Z[b, 2, j] = zz
                wx = W[pp, 0, j]
                wy = W[pp, 1, j]
                wz = W[pp, 2, j]
                dwx = DW[pp, 0, j]
                dwy = DW[pp, 1, j]
                dwz = DW[pp, 2, j]
                W[b, 0, j] = wx + vb * zx
                W[b, 1, j] = wy + vb * zy
                W[b, 2, j] = wz + vb * zz
                DW[b, 0, j] = dwx + ab * zx + vb * (wy * zz - wz * zy)
                DW[b, 1, j] = dwy + ab * zy + vb * (wz * zx - wx * zz)
                DW[b, 2, j] = dwz + ab * zz + vb * (wx * zy - wy * zx)
                # w × r and w × (w × r)
                tx = wy * oz - wz * oy
                ty = wz * ox - wx * oz
                tz = wx * oy - wy * ox
                A[b, 0, j] = A[pp, 0, j] + (dwy * oz - dwz * oy) + (wy * tz - wz * ty)
                A[b, 1, j] = A[pp, 1, j] + (dwz * ox - dwx * oz) + (wz * tx - wx * tz)
                A[b, 2, j] = A[pp, 2, j] + (dwx * oy - dwy * ox) + (wx * ty - wy * tx)
        # 2. each body's wrench; S accumulates Σ n_b (0-2), Σ m_b c_b (3-5) and Σ m_b c̈_b (6-8), in body order
        for r in range(9):
            for j in range(n):
                S[r, j] = 0.0
        for b in range(nb):
            c0 = com[b, 0]
            c1 = com[b, 1]
            c2 = com[b, 2]
            m = mass[b]
            i00, i01, i02 = inertia[b, 0, 0], inertia[b, 0, 1], inertia[b, 0, 2]
            i10, i11, i12 = inertia[b, 1, 0], inertia[b, 1, 1], inertia[b, 1, 2]
            i20, i21, i22 = inertia[b, 2, 0], inertia[b, 2, 1], inertia[b, 2, 2]
            for j in range(n):
                # body CoM and its acceleration
                sx = R[b, 0, j] * c0 + R[b, 1, j] * c1 + R[b, 2, j] * c2
                sy = R[b, 3, j] * c0 + R[b, 4, j] * c1 + R[b, 5, j] * c2
                sz = R[b, 6, j] * c0 + R[b, 7, j] * c1 + R[b, 8, j] * c2
                wx = W[b, 0, j]
                wy = W[b, 1, j]
                wz = W[b, 2, j]
                dwx = DW[b, 0, j]
                dwy = DW[b, 1, j]
                dwz = DW[b, 2, j]
                tx = wy * sz - wz * sy
                ty = wz * sx - wx * sz
                tz = wx * sy - wy * sx
                acx = A[b, 0, j] + (dwy * sz - dwz * sy) + (wy * tz - wz * ty)
                acy = A[b, 1, j] + (dwz * sx - dwx * sz) + (wz * tx - wx * tz)
                acz = A[b, 2, j] + (dwx * sy - dwy * sx) + (wx * ty - wy * tx)
                px = P[b, 0, j] + sx
                py = P[b, 1, j] + sy
                pz = P[b, 2, j] + sz
                fx = m * acx
                fy = m * acy
                fz = m * (acz + g)
                # rotational term in body axes: I ω̇' + ω' × I ω'
                bwx = R[b, 0, j] * wx + R[b, 3, j] * wy + R[b, 6, j] * wz
                bwy = R[b, 1, j] * wx + R[b, 4, j] * wy + R[b, 7, j] * wz
                bwz = R[b, 2, j] * wx + R[b, 5, j] * wy + R[b, 8, j] * wz
                bdx = R[b, 0, j] * dwx + R[b, 3, j] * dwy + R[b, 6, j] * dwz
                bdy = R[b, 1, j] * dwx + R[b, 4, j] * dwy + R[b, 7, j] * dwz
                bdz = R[b, 2, j] * dwx + R[b, 5, j] * dwy + R[b, 8, j] * dwz
                lx = i00 * bwx + i01 * bwy + i02 * bwz
                ly = i10 * bwx + i11 * bwy + i12 * bwz
                lz = i20 * bwx + i21 * bwy + i22 * bwz
                nbx = i00 * bdx + i01 * bdy + i02 * bdz + (bwy * lz - bwz * ly)
                nby = i10 * bdx + i11 * bdy + i12 * bdz + (bwz * lx - bwx * lz)
                nbz = i20 * bdx + i21 * bdy + i22 * bdz + (bwx * ly - bwy * lx)
                nx = R[b, 0, j] * nbx + R[b, 1, j] * nby + R[b, 2, j] * nbz
                ny = R[b, 3, j] * nbx + R[b, 4, j] * nby + R[b, 5, j] * nbz
                nz = R[b, 6, j] * nbx + R[b, 7, j] * nby + R[b, 8, j] * nbz
                S[0, j] += nx
                S[1, j] += ny
                S[2, j] += nz
                S[3, j] += m * px
                S[4, j] += m * py
                S[5, j] += m * pz
                S[6, j] += m * acx
                S[7, j] += m * acy
                S[8, j] += m * acz
                F[b, 0, j] = fx
                F[b, 1, j] = fy
                F[b, 2, j] = fz
                F[b, 3, j] = py * fz - pz * fy + nx
                F[b, 4, j] = pz * fx - px * fz + ny
                F[b, 5, j] = px * fy - py * fx + nz
        # 3. the backward pass: subtree wrenches
        for b in range(nb - 1, 0, -1):
            pp = parent[b]
            for r in range(6):
                for j in range(n):
                    F[pp, r, j] += F[b, r, j]
        for b in range(1, nb):
            for j in range(n):
                tau[i0 + j, b - 1] = (
                    Z[b, 0, j] * (F[b, 3, j] - (P[b, 1, j] * F[b, 2, j] - P[b, 2, j] * F[b, 1, j]))
                    + Z[b, 1, j] * (F[b, 4, j] - (P[b, 2, j] * F[b, 0, j] - P[b, 0, j] * F[b, 2, j]))
                    + Z[b, 2, j] * (F[b, 5, j] - (P[b, 0, j] * F[b, 1, j] - P[b, 1, j] * F[b, 0, j])))
        # 4. per sample: the sums, the sole frames, the contact wrenches and the torques they take, the power
        for j in range(n):
            i = i0 + j
            for r in range(6):
                wrench[i, r] = F[0, r, j]
            for r in range(3):
                rotm[i, r] = S[r, j]
                comp[i, r] = S[3 + r, j] / mt
                coma[i, r] = S[6 + r, j] / mt
            for s in range(2):
                fb = foot[s]
                for r in range(3):
                    solep[i, s, r] = (P[fb, r, j] + R[fb, 3 * r, j] * sole_off[0] + R[fb, 3 * r + 1, j] * sole_off[1]
                                      + R[fb, 3 * r + 2, j] * sole_off[2])
                    for c in range(3):
                        soler[i, s, r, c] = R[fb, 3 * r + c, j]
                for r in range(3):
                    solec[i, s, r] = (solep[i, s, r] + R[fb, 3 * r, j] * sole_c[0] + R[fb, 3 * r + 1, j] * sole_c[1]
                                      + R[fb, 3 * r + 2, j] * sole_c[2])
            for s in range(2):
                for r in range(6):
                    cwrench[i, s, r] = 0.0
            cl = contact[i, 0]
            cr = contact[i, 1]
            if cl and not cr:
                for r in range(6):
                    cwrench[i, 0, r] = F[0, r, j]
            elif cr and not cl:
                for r in range(6):
                    cwrench[i, 1, r] = F[0, r, j]
            elif cl and cr:
                fx = F[0, 0, j]
                fy = F[0, 1, j]
                fz = F[0, 2, j]
                if fz > FZ_EPS:
                    zx = -F[0, 4, j] / fz
                    zy = F[0, 3, j] / fz
                    mz = F[0, 5, j] - zx * fy + zy * fx
                    ar = double_support_share(zx, zy, solec[i, 0, 0], solec[i, 0, 1], solec[i, 1, 0],
                                              solec[i, 1, 1])
                    al = 1.0 - ar
                    dx = zx - (al * solec[i, 0, 0] + ar * solec[i, 1, 0])
                    dy = zy - (al * solec[i, 0, 1] + ar * solec[i, 1, 1])
                    for s in range(2):
                        a = al if s == 0 else ar
                        qx = solec[i, s, 0] + dx
                        qy = solec[i, s, 1] + dy
                        cwrench[i, s, 0] = a * fx
                        cwrench[i, s, 1] = a * fy
                        cwrench[i, s, 2] = a * fz
                        cwrench[i, s, 3] = a * (qy * fz)
                        cwrench[i, s, 4] = a * (-qx * fz)
                        cwrench[i, s, 5] = a * (qx * fy - qy * fx + mz)
                else:
                    for s in range(2):
                        for r in range(6):
                            cwrench[i, s, r] = 0.5 * F[0, r, j]
            for s in range(2):
                if (s == 0 and cl) or (s == 1 and cr):
                    c0, c1, c2 = cwrench[i, s, 0], cwrench[i, s, 1], cwrench[i, s, 2]
                    c3, c4, c5 = cwrench[i, s, 3], cwrench[i, s, 4], cwrench[i, s, 5]
                    for b in range(1, nb):
                        if chain[s, b]:
                            tau[i, b - 1] -= (Z[b, 0, j] * (c3 - (P[b, 1, j] * c2 - P[b, 2, j] * c1))
                                              + Z[b, 1, j] * (c4 - (P[b, 2, j] * c0 - P[b, 0, j] * c2))
                                              + Z[b, 2, j] * (c5 - (P[b, 0, j] * c1 - P[b, 1, j] * c0)))
            # Σ_j |τ_j q̇_j|, the integrand of J_e (eq. 10)
            pw = 0.0
            for jt in range(nb - 1):
                pw += abs(tau[i, jt] * qd[i, jt])
            apow[i] = pw


@njit(cache=True, nogil=True)
def _ne_serial(tree, ins, outs):  # pragma: no cover - numba
    # scratch, once per call (in _ne_range): the per-sample loop allocates nothing
    _ne_range(0, ins[8].shape[0], tree, ins, outs)


@njit(cache=True, nogil=True, parallel=True)
def _ne_parallel(tree, ins, n_chunks, outs):  # pragma: no cover - numba
    m_samples = ins[8].shape[0]
    step = (m_samples + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):
        # scratch, once per chunk; each sample writes only its own rows, so the split cannot change results
        lo = ch * step
        _ne_range(lo, min(m_samples, lo + step), tree, ins, outs)


_NO_ROWS = np.empty((0, 0))


def _flat(x: np.ndarray, m: int, *tail: int) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64).reshape(m, *tail))


def _check_motion_shapes(motion: MotionLike, q: Any, cos_sin: tuple[np.ndarray, np.ndarray] | None,
                         shape: tuple[int, ...], nj: int) -> None:
    """Raise :class:`ConfigError` unless every array has the samples of ``q`` (leading shape ``shape``, e.g.
    (N, T)) and its own trailing shape (the kernels index them sample by sample)."""
    arrays = {"base_pos": (3,), "base_rot": (3, 3), "base_ang_vel": (3,), "base_lin_acc": (3,),
              "base_ang_acc": (3,), "qd": (nj,), "qdd": (nj,), "contact": (2,)}
    have = {name: np.shape(getattr(motion, name)) for name in arrays}
    if cos_sin is not None:
        arrays |= {"cos_sin[1]": (nj,)}
        have["cos_sin[1]"] = np.shape(cos_sin[1])
    q_name = "q" if cos_sin is None else "cos_sin[0]"
    problems = [f"{name}: shape {have[name]}, but {q_name} has {np.shape(q)}; need {(*shape, *tail)} (the same "
                 "samples in every array)" for name, tail in arrays.items() if have[name] != (*shape, *tail)]
    if problems:
        raise ConfigError(problems, source="motion")


def inverse_dynamics(motion: MotionLike, robot: Robot, tree: TreeArrays | None = None,
                     cos_sin: tuple[np.ndarray, np.ndarray] | None = None) -> InverseDynamics:
    """Joint torques and ground wrench for every sample of a batched motion, in one compiled pass.

    Args:
        motion: a :class:`~rungait.gait.GaitTrajectory` or any object with its fields, shapes ``(N, T, …)``:
            ``base_pos``, ``base_rot`` (world from base), ``base_ang_vel``, ``base_lin_acc`` (p̈ of the base
            origin), ``base_ang_acc`` (dω/dt), all world frame; ``q, qd, qdd`` (N, T, 12); ``contact`` (N, T, 2).
        robot: the robot. tree: its :func:`tree_arrays` (pass it to skip repacking).
        cos_sin: (cos q, sin q) (N, T, 12) if the caller has them (the leg IK gives them without trigonometry:
            :func:`rungait.gait._kernels.leg_motion`); then ``motion.q`` is not read.
    """
    tr = tree if tree is not None else tree_arrays(robot)
    q = motion.q if cos_sin is None else cos_sin[0]
    if q is None:
        raise ConfigError(["q is missing (give the motion's joint angles or their cos_sin)"], source="motion")
    shape = tuple(np.shape(q)[:-1])
    m = int(np.prod(shape))
    nj = int(np.shape(q)[-1])
    if nj != tr.parent.size - 1:
        raise ConfigError([f"q has {nj} joints but the robot has {tr.parent.size - 1}"], source="motion")
    _check_motion_shapes(motion, q, cos_sin, shape, nj)
    contact = np.ascontiguousarray(np.asarray(motion.contact, dtype=np.bool_).reshape(m, 2))
    tau = np.empty((m, nj))
    wrench = np.empty((m, 6))
    cwrench = np.empty((m, 2, 6))
    rotm = np.empty((m, 3))
    comp = np.empty((m, 3))
    coma = np.empty((m, 3))
    solep = np.empty((m, 2, 3))
    soler = np.empty((m, 2, 3, 3))
    solec = np.empty((m, 2, 3))
    apow = np.empty(m)
    ins = (_flat(motion.base_pos, m, 3), _flat(motion.base_rot, m, 3, 3), _flat(motion.base_ang_vel, m, 3),
           _flat(motion.base_lin_acc, m, 3), _flat(motion.base_ang_acc, m, 3),
           *((_flat(q, m, nj), _NO_ROWS, _NO_ROWS) if cos_sin is None else
             (_NO_ROWS, _flat(cos_sin[0], m, nj), _flat(cos_sin[1], m, nj))),
           _flat(motion.qd, m, nj), _flat(motion.qdd, m, nj), contact)
    outs = (tau, wrench, cwrench, rotm, comp, coma, solep, soler, solec, apow)
    # one chunk per thread; below PARALLEL_MIN_SAMPLES waking the thread pool costs more than it saves
    n_chunks = min(numba.get_num_threads(), m // PARALLEL_MIN_SAMPLES)
    if n_chunks >= 2:
        _ne_parallel(tr, ins, n_chunks, outs)
    else:
        _ne_serial(tr, ins, outs)
    return InverseDynamics(
        tau=tau.reshape(*shape, nj),
        ground_wrench=wrench.reshape(*shape, 6),
        contact_wrench=cwrench.reshape(*shape, 2, 6),
        rotational_moment=rotm.reshape(*shape, 3),
        com=comp.reshape(*shape, 3),
        com_acc=coma.reshape(*shape, 3),
        sole_pos=solep.reshape(*shape, 2, 3),
        sole_rot=soler.reshape(*shape, 2, 3, 3),
        sole_center=solec.reshape(*shape, 2, 3),
        abs_power=apow.reshape(shape),
        total_mass=tr.total_mass,
        gravity=tr.gravity,
    )
