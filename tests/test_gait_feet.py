"""The compiled sole trajectories (rungait.gait.feet.sole_motion): velocity and acceleration are the time derivatives
of the position (central finite differences), swings are C² at lift-off and touch-down, stance soles are still."""

from __future__ import annotations

import numpy as np

from rungait.gait import nominal_params, param_bounds
from rungait.gait.feet import sole_motion
from rungait.gait.params import as_param_batch
from rungait.gait.timeline import GaitOptions, plan_timeline
from rungait.robot import default_robot


def _timeline():
    robot = default_robot()
    lo, hi = param_bounds(robot)
    x = np.vstack([nominal_params(robot), lo + (hi - lo) * np.random.default_rng(3).random((5, 6))])
    opts = GaitOptions()
    x = as_param_batch(x, opts.step_time, robot)
    return plan_timeline(x, robot, opts), robot, opts


def test_rates_are_the_derivatives_of_the_position() -> None:
    tl, robot, opts = _timeline()
    h = 1e-6
    t = np.linspace(0.0, opts.duration, 2001)[1:-1]
    pos, vel, acc, _ = sole_motion(t, tl, robot.hip_width, opts.swing_height)
    pp, vp, _, _ = sole_motion(t + h, tl, robot.hip_width, opts.swing_height)
    pm, vm, _, _ = sole_motion(t - h, tl, robot.hip_width, opts.swing_height)
    # away from the few samples within h of a phase boundary (where a one-sided formula changes), the central
    # differences agree to their truncation and rounding error
    np.testing.assert_allclose(np.median(np.abs((pp - pm) / (2 * h) - vel)), 0.0, atol=1e-9)
    np.testing.assert_allclose((pp - pm) / (2 * h), vel, atol=1e-4)
    np.testing.assert_allclose((vp - vm) / (2 * h), acc, atol=2e-3 * np.abs(acc).max())
    assert np.abs(vel[..., 0]).max() > 0.3 and np.abs(pos[..., 2]).max() > 0.5 * opts.swing_height


def test_swings_are_c2_and_stance_soles_still() -> None:
    tl, robot, opts = _timeline()
    t = np.linspace(0.0, opts.duration, 6401)
    pos, vel, acc, on = sole_motion(t, tl, robot.hip_width, opts.swing_height)
    assert on.any(axis=1).all() and (~on).any()
    assert np.abs(vel[on]).max() == 0.0 and np.abs(acc[on]).max() == 0.0 and np.abs(pos[..., 2][on]).max() == 0.0
    # C²: no jump in position, velocity or acceleration between neighbouring samples 0.5 ms apart anywhere
    # (lift-off and touch-down included); the accelerations reach 37 m/s², so a jump would show far above the bound
    for x, bound in ((pos, 1e-3), (vel, 2.5e-2), (acc, 4.5)):  # largest: 0.72 mm, 18.5 mm/s, 3.4 m/s²
        step = np.abs(np.diff(x, axis=1)).max()
        assert step < bound, (step, bound)
    np.testing.assert_allclose(pos[..., 1], np.where(np.arange(2) == 0, 0.5, -0.5) * robot.hip_width * np.ones_like(
        pos[..., 1]), atol=0.0)
