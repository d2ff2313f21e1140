"""The compiled ZYX Euler kinematics (rungait.gait._kernels.euler_kinematics) against scipy's rotations and finite
differences in time."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from rungait.gait._kernels import euler_kinematics


def _angles(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth trajectory of (roll, pitch, yaw) [rad] with its first and second derivatives, (T, 3)."""
    amp, freq, phase = np.array([0.4, 0.9, 1.3]), np.array([1.7, 2.3, 0.9]), np.array([0.2, -0.5, 1.1])
    arg = freq * t[:, None] + phase
    return amp * np.sin(arg), amp * freq * np.cos(arg), -amp * freq**2 * np.sin(arg)


def test_rotation_and_quaternion_match_scipy() -> None:
    rng = np.random.default_rng(7)
    e = rng.uniform([-1.5, -1.4, -3.1], [1.5, 1.4, 3.1], size=(4, 50, 3))  # (N, T, 3)
    rot, quat, _, _ = euler_kinematics(e, np.zeros_like(e), np.zeros_like(e))
    assert rot.shape == (4, 50, 3, 3) and quat.shape == (4, 50, 4)
    ref = Rotation.from_euler("ZYX", e.reshape(-1, 3)[:, ::-1])  # intrinsic z-y-x: R = Rz(ψ) Ry(θ) Rx(φ)
    np.testing.assert_allclose(rot.reshape(-1, 3, 3), ref.as_matrix(), atol=1e-14)
    q_ref = ref.as_quat()  # x y z w
    sign = np.sign(np.sum(q_ref * quat.reshape(-1, 4), axis=-1))[:, None]
    np.testing.assert_allclose(quat.reshape(-1, 4), sign * q_ref, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=-1), 1.0, atol=1e-15)
    # without rates, only the rotation, bit for bit the same
    (rot_only,) = euler_kinematics(e)
    assert np.array_equal(rot_only, rot)


def test_angular_velocity_and_acceleration_match_finite_differences() -> None:
    h = 1e-5
    t = np.linspace(0.0, 2.0, 41)
    e, ed, edd = _angles(t)
    rot, _, w, wd = euler_kinematics(e, ed, edd)
    # ω from the rotation's central difference: R(t + h) R(t − h)ᵀ = exp([ω]× 2h) to O(h²)
    rp = euler_kinematics(_angles(t + h)[0])[0]
    rm = euler_kinematics(_angles(t - h)[0])[0]
    w_fd = Rotation.from_matrix(rp @ np.swapaxes(rm, -1, -2)).as_rotvec() / (2 * h)
    np.testing.assert_allclose(w, w_fd, atol=1e-8)
    # ω̇ from the central difference of ω
    wp = euler_kinematics(*_angles(t + h))[2]
    wm = euler_kinematics(*_angles(t - h))[2]
    np.testing.assert_allclose(wd, (wp - wm) / (2 * h), atol=1e-6)
    assert np.abs(wd).max() > 1.0  # a real motion, not a trivially small one
