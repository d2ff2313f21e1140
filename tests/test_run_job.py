import json
from html.parser import HTMLParser

import numpy as np
from PIL import Image
from typer.testing import CliRunner

from rungait.cli import app
from rungait.workflow import friction_exceedances

runner = CliRunner()


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images = 0

    def handle_starttag(self, tag, attrs):
        if tag == "img" and dict(attrs).get("src", "").startswith("data:image/"):
            self.images += 1


def test_main_job_writes_everything(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[problem]\nsample_rate = 100.0\nzmp_safety = 0.0\n[settings]\nswarm_size = 12\narchive_size = 12\n")
    out = tmp_path / "results"
    res = runner.invoke(app, ["run", "--out", str(out), "--config", str(cfg), "--max-nfc", "36", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "gaits of the front at 1000 Hz before choosing one" in res.output  # no silent pause
    assert "optimised gait feasible: True" in res.output
    for name in ("report.html", "gait.gif", "trajectory.npz", "trajectory.csv", "robot.urdf",
                 "optimization/result.json", "optimization/front.npz"):
        assert (out / name).exists(), name
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(figs) == 8
    parser = _Images()
    html = (out / "report.html").read_text()
    parser.feed(html)
    assert parser.images == 8 + 1 + 2  # figures, the GIF, front and convergence
    # the change of L_G over each flight, for both gaits (the default procedure has five flights)
    assert "Each flight of the plan" in html and html.count("<td>nominal</td>") >= 5
    gif = Image.open(out / "gait.gif")
    assert gif.n_frames > 50
    d = np.load(out / "trajectory.npz", allow_pickle=False)
    assert d["q"].shape == (801, 12)  # figures and exports at 250 Hz whatever the optimisation rate
    doc = json.loads((out / "optimization" / "result.json").read_text())
    assert doc["nfc"] == 36


def test_friction_exceedances_finds_interval_starts():
    from rungait.gait import nominal_params
    from rungait.objectives import evaluate_gaits

    ev = evaluate_gaits(nominal_params(), mu=0.05)  # a slippery floor: the yaw moment beats friction
    times = friction_exceedances(ev)
    assert len(times) >= 3
    fr = ev.dynamics.friction
    t = ev.trajectory.t
    for tk in times:
        k = int(np.argmin(np.abs(t - tk)))
        assert ev.yaw_moment[0, k] > fr.upper[0, k] or ev.yaw_moment[0, k] < fr.lower[0, k]
    assert friction_exceedances(evaluate_gaits(nominal_params(), mu=0.9)) == []  # it needs μ ≥ 0.84
