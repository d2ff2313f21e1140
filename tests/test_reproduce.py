import json
from html.parser import HTMLParser

from typer.testing import CliRunner

from rungait.cli import app

runner = CliRunner()

CONFIG = """
algorithms = ["oblpso", "ga"]
trials = 2
max_nfc = 40
workers = 1
problem = "gait"
problem_options = { sample_rate = 25.0 }
[vtr]
value = 0.95
[optimizer.oblmopso]
swarm_size = 12
archive_size = 12
[optimizer.ga]
pop_size = 12
"""


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images = 0
        self.tables = 0

    def handle_starttag(self, tag, attrs):
        self.images += tag == "img" and dict(attrs).get("src", "").startswith("data:image/")
        self.tables += tag == "table"


def test_reproduce_end_to_end(tmp_path):
    cfg = tmp_path / "campaign.toml"
    cfg.write_text(CONFIG)
    out = tmp_path / "repro"
    res = runner.invoke(app, ["reproduce", "--out", str(out), "--config", str(cfg), "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "| OBL-PSO (`oblpso`) |" in res.output and "| GA (`ga`) |" in res.output
    for name in ("campaign/table2.csv", "campaign/table2.md", "campaign/runs.jsonl", "campaign/manifest.json",
                 "pareto/result.json", "gait.gif", "trajectory.npz", "report.html",
                 "figures/convergence.png", "figures/final_fitness.png", "figures/fig10_with_without_random.png"):
        assert (out / name).exists(), name
    assert len((out / "campaign" / "runs.jsonl").read_text().splitlines()) == 4
    tags = _Tags()
    tags.feed((out / "report.html").read_text())
    # convergence, box plot, 2 x Fig. 10 with/without, 7 gait/stability figures, GIF, front, front convergence,
    # and Fig. 10 on a slippery floor when the optimised gait tolerates less friction than the nominal one;
    # then the MuJoCo section: foot yaw and trunk path of both gaits on each floor
    # and MuJoCo's own rendering of both gaits on the last floor wherever an offscreen backend works
    slippery = (out / "figures" / "fig10_slippery_floor.png").exists()
    physics = json.loads((out / "simulation" / "compare.json").read_text())
    last = physics["floors"][-1]
    rendered = [(out / "simulation" / f"{g}_mu{last:g}" / "sim_render.gif").exists() for g in ("nominal", "optimised")]
    assert rendered[0] == rendered[1]
    assert tags.images == 14 + slippery + 4 * (1 + slippery) + 2 * rendered[0]
    html = (out / "report.html").read_text()
    assert html.index("What this means") < html.index("Table 2")
    assert ("MuJoCo&#x27;s rendering of the optimised gait" in html) == rendered[0]
    assert rendered[0] or "No MuJoCo rendering" in html
    controllers = sorted({r["controller"] for r in physics["rows"]})
    assert "pd" in controllers  # and wbc next to it when its stack is installed
    assert len(physics["rows"]) == 2 * len(controllers) * (1 + slippery) and physics["floors"][0] == 0.6
    assert "Physics check in MuJoCo" in (out / "report.html").read_text()
    assert "Each flight of the plan" in (out / "report.html").read_text()
    assert tags.tables >= 3
    # the MuJoCo verdict reaches "What this means" (its keys are the comparison's), once per controller
    meaning = html[html.index("What this means</h2>"):html.index("Table 2</h2>")]
    assert "In MuJoCo, open loop (planned torques + PD servos): on a floor of μ = 0.6" in meaning
    assert ("In MuJoCo, under the whole-body controller" in meaning) == ("wbc" in controllers)
    # every gait table carries units
    assert "<td>D_s</td><td>m</td>" in html and "<th>quantity</th><th>unit</th><th>optimised</th>" in html
