import numpy as np
import pytest
from PIL import Image, ImageSequence

from rungait.gait import generate_gaits, nominal_params
from rungait.plots.animation import gif_frame_indices, write_gait_gif


def _stance_zmp(tr):
    """A stand-in ZMP: the mean of the planned soles in contact, NaN in flight (the dynamics layer supplies the
    real one)."""
    c = tr.contact[0].astype(float)
    num = (tr.sole_pos[0, :, :, :2] * c[:, :, None]).sum(axis=1)
    den = c.sum(axis=1)
    zmp = np.full((tr.t.shape[0], 2), np.nan)
    zmp[den > 0] = num[den > 0] / den[den > 0, None]
    return zmp


def test_frame_index_rule():
    # 4.8 s at 100 Hz: real time at 20 fps is 97 frames; a cap of 40 wins; never more frames than samples.
    assert len(gif_frame_indices(481, 0.01, fps=20, max_frames=100)) == 97
    idx = gif_frame_indices(481, 0.01, fps=20, max_frames=40)
    assert len(idx) == 40 and idx[0] == 0 and idx[-1] == 480 and np.all(np.diff(idx) > 0)
    assert len(gif_frame_indices(5, 0.01, fps=1000, max_frames=100)) == 5
    assert list(gif_frame_indices(1, 0.01)) == [0]
    with pytest.raises(ValueError):
        gif_frame_indices(10, 0.01, fps=0)


def test_gif_has_expected_frames_and_they_are_drawn(tmp_path):
    tr = generate_gaits(nominal_params())
    zmp = _stance_zmp(tr)
    assert np.isnan(zmp).any() and np.isfinite(zmp).any()  # the test covers both marker states
    max_frames = 30
    path = write_gait_gif(tr, tmp_path / "gait.gif", zmp=zmp, fps=20, width_px=240, max_frames=max_frames)
    expected = len(gif_frame_indices(tr.t.shape[0], tr.dt, 20, max_frames))
    assert expected == max_frames
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write left no temp file

    with Image.open(path) as im:
        assert im.format == "GIF" and im.size[0] == 240
        assert im.info.get("duration") == 50
        frames = [np.asarray(f.convert("L"), dtype=float) for f in ImageSequence.Iterator(im)]
    assert len(frames) == expected
    for f in frames:
        assert f.std() > 10  # drawn content, not a blank canvas
        assert (f < 128).mean() > 0.005  # a stick figure and ground, not a few stray pixels
    diffs = [np.abs(a - b).mean() for a, b in zip(frames, frames[1:], strict=False)]
    assert min(diffs) > 0  # every frame differs from the previous one
    assert np.abs(frames[0] - frames[-1]).mean() > 1  # the robot moved


def test_gif_rejects_bad_zmp_shape(tmp_path):
    tr = generate_gaits(nominal_params())
    with pytest.raises(ValueError, match="zmp"):
        write_gait_gif(tr, tmp_path / "x.gif", zmp=np.zeros((3, 2)))
    assert not (tmp_path / "x.gif").exists()
