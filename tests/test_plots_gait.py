import numpy as np
from PIL import Image

from rungait.gait import generate_gaits, nominal_params
from rungait.gait.skeleton import skeleton_points
from rungait.plots.gait import plot_gait


def test_skeleton_matches_planned_soles():
    tr = generate_gaits(nominal_params())
    pts = skeleton_points(tr)
    for k, side in enumerate(("l", "r")):
        sole = pts[f"{side}_ankle"] - np.array([0, 0, tr.robot.ankle_height])
        np.testing.assert_allclose(sole, tr.sole_pos[:, :, k], atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(pts[f"{side}_knee"] - pts[f"{side}_hip"], axis=-1),
                                   tr.robot.thigh_length, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(pts[f"{side}_ankle"] - pts[f"{side}_knee"], axis=-1),
                                   tr.robot.shank_length, atol=1e-12)
        # heel and toe: the sole's ends along its planned (flat, yaw-free) x axis, on the floor in stance
        x0, x1, _, _ = tr.robot.sole_rectangle
        np.testing.assert_allclose(pts[f"{side}_toe"] - pts[f"{side}_heel"], np.broadcast_to([x1 - x0, 0.0, 0.0],
                                   pts[f"{side}_toe"].shape), atol=1e-12)
        np.testing.assert_allclose(pts[f"{side}_heel"] - sole, np.broadcast_to([x0, 0.0, 0.0], sole.shape),
                                   atol=1e-12)


def test_gait_figures_are_written_and_not_blank(tmp_path):
    paths = plot_gait(generate_gaits(nominal_params()), tmp_path)
    assert [p.name for p in paths] == ["fig5_gait_3d.png", "fig6_sagittal.png", "fig7_joint_angles.png"]
    for p in paths:
        img = np.asarray(Image.open(p).convert("L"), dtype=float)
        assert img.shape[0] > 300 and img.shape[1] > 500
        assert img.std() > 10  # drawn content, not a blank canvas
