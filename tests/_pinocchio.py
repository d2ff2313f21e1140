"""Shared test helper: a rungait motion sample as Pinocchio's (q, v, a)."""

import numpy as np
from scipy.spatial.transform import Rotation


def pin_state(mot, n, t):
    """q = [x y z, qx qy qz qw, joints]; v = base twist in the base frame; a = d/dt of those local coordinates
    (a_lin = Rᵀ p̈ − ω_l × v_l, a_ang = Rᵀ ω̇)."""
    rb = mot.base_rot[n, t]
    q = np.concatenate([mot.base_pos[n, t], Rotation.from_matrix(rb).as_quat(), mot.q[n, t]])
    vl = rb.T @ mot.base_lin_vel[n, t]
    wl = rb.T @ mot.base_ang_vel[n, t]
    v = np.concatenate([vl, wl, mot.qd[n, t]])
    a = np.concatenate([rb.T @ mot.base_lin_acc[n, t] - np.cross(wl, vl), rb.T @ mot.base_ang_acc[n, t],
                        mot.qdd[n, t]])
    return q, v, a
