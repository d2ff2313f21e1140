import numpy as np
import pytest
from PIL import Image

from rungait.plots.results import (
    convergence_band,
    plot_convergence,
    plot_final_boxplots,
    plot_pareto_front,
    step_on_grid,
)


def _not_blank(path, min_w=400):
    img = np.asarray(Image.open(path).convert("L"), dtype=float)
    assert img.shape[1] >= min_w and img.shape[0] >= 300
    assert img.std() > 10


def _runs(rng, n, pop, rate):
    out = []
    for _ in range(n):
        nfc = np.arange(pop, 2000 + 1, pop)
        f = np.minimum.accumulate(5 * np.exp(-rate * nfc / 1000) * np.exp(rng.normal(0, 0.2, nfc.size)) + 0.05)
        stop = int(rng.integers(nfc.size // 2, nfc.size + 1))  # runs stop early, as on reaching the VTR
        out.append((nfc[:stop], f[:stop]))
    return out


def test_step_on_grid_is_a_right_continuous_best_so_far():
    nfc = np.array([10, 20, 30])
    fit = np.array([5.0, 6.0, 2.0])  # raw, not monotone: the running minimum is used
    got = step_on_grid(nfc, fit, np.array([0, 9, 10, 15, 20, 29, 30, 100]))
    np.testing.assert_array_equal(got, [np.nan, np.nan, 5, 5, 5, 5, 2, 2])
    with pytest.raises(ValueError):
        step_on_grid(np.array([2, 1]), np.array([1.0, 1.0]), np.array([1.0]))


def test_convergence_band_median_and_iqr():
    runs = [(np.array([1, 2]), np.array([k + 2.0, float(k)])) for k in range(5)]  # at nfc>=2 values 0..4
    med, q25, q75 = convergence_band(runs, np.array([0.0, 1.0, 2.0]))
    assert np.isnan(med[0])
    np.testing.assert_allclose([med[1], q25[1], q75[1]], [4, 3, 5])
    np.testing.assert_allclose([med[2], q25[2], q75[2]], [2, 1, 3])


def test_result_figures_are_written_and_not_blank(tmp_path):
    rng = np.random.default_rng(0)
    hist = {"OBL-PSO": _runs(rng, 12, 20, 2.0), "GA": _runs(rng, 12, 50, 0.7), "empty": []}
    p = plot_convergence(hist, tmp_path / "conv.png", vtr=0.1)
    _not_blank(p)
    # Non-positive fitness falls back to a linear axis rather than failing.
    _not_blank(plot_convergence({"a": [(np.array([1, 5]), np.array([0.0, -1.0]))]}, tmp_path / "conv_lin.png"))

    finals = {k: np.array([f[-1] for _, f in v]) for k, v in hist.items() if v}
    finals["GA"][0] = np.inf
    _not_blank(plot_final_boxplots(finals, tmp_path / "box.png", vtr=0.1))

    u = rng.dirichlet([1, 1, 1], 40)
    F = np.c_[2 + 10 * u[:, 0], 0.005 + 0.02 * u[:, 1], 1e-3 + 5e-2 * u[:, 2]]
    _not_blank(plot_pareto_front(F, tmp_path / "pareto.png", highlight=3), min_w=1000)
    # any number of objectives: one panel for two, six (two rows of three) for four
    from PIL import Image

    two = plot_pareto_front(F[:, :2], tmp_path / "pareto2.png", names=["a [W]", "b [m]"], highlight=0)
    four = plot_pareto_front(np.c_[F, F[:, 0] * F[:, 1]], tmp_path / "pareto4.png",
                             names=["a [W]", "b [m]", "c [-]", "d [-]"])
    _not_blank(two)
    _not_blank(four, min_w=1000)
    w3, h3 = Image.open(tmp_path / "pareto.png").size
    w4, h4 = Image.open(four).size
    assert Image.open(two).size[0] < 0.5 * w3 and abs(w4 - w3) <= 5 and h4 > 1.8 * h3
    assert not list(tmp_path.glob(".*.tmp"))


def test_result_plots_reject_bad_input(tmp_path):
    with pytest.raises(ValueError):
        plot_convergence({}, tmp_path / "c.png")
    with pytest.raises(ValueError):
        plot_final_boxplots({}, tmp_path / "b.png")
    with pytest.raises(ValueError, match="m >= 2 objectives"):
        plot_pareto_front(np.zeros((4, 1)), tmp_path / "p.png", names=["a"])
    with pytest.raises(ValueError, match="names needs 2 labels"):
        plot_pareto_front(np.zeros((4, 2)), tmp_path / "p.png")
    with pytest.raises(IndexError):
        plot_pareto_front(np.ones((4, 3)), tmp_path / "p.png", highlight=4)
    assert not list(tmp_path.iterdir())
