"""The stability figures (Fig. 8-10 and the top view) are written and not blank."""

from __future__ import annotations

import numpy as np

from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.plots.stability import plot_stability


def test_plot_stability_writes_four_non_blank_pngs(tmp_path):
    import matplotlib.image as mpimg

    ev = evaluate_gaits(nominal_params())
    paths = plot_stability(ev, tmp_path / "figs")
    assert [p.name for p in paths] == ["fig8_zmp_x.png", "fig9_zmp_y.png", "fig10_yaw_moment.png",
                                       "zmp_top_view.png"]
    for p in paths:
        img = mpimg.imread(p)
        assert img.shape[0] > 200 and img.shape[1] > 500
        assert float(np.std(img[..., :3])) > 0.05, p  # lines drawn, not an empty canvas
