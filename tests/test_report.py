from html.parser import HTMLParser

import numpy as np
import pytest
from PIL import Image

from rungait.report import ReportFigure, ReportSection, ReportTable, markdown_table_to_html, write_report

# Every non-void tag must be closed in order, so the checker is stricter than a list of structural tags.
_VOID = {"meta", "img", "br", "hr", "link", "input"}


class _Checker(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.tags: list[tuple[str, dict]] = []
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag not in _VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in _VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1] if self.stack else 'nothing'}")
        else:
            self.stack.pop()

    def handle_data(self, data):
        self.text.append(data)


def _png(path, colour):
    a = np.zeros((20, 30, 3), dtype=np.uint8)
    a[:, :15] = colour
    Image.fromarray(a).save(path)
    return path


def _gif(path):
    frames = [Image.fromarray(np.full((10, 10, 3), v, dtype=np.uint8)) for v in (0, 128, 255)]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=50, loop=0)
    return path


def _parse(text):
    p = _Checker()
    p.feed(text)
    p.close()
    return p


def test_report_embeds_every_figure_and_parses(tmp_path):
    figs = [_png(tmp_path / "a.png", (255, 0, 0)), _png(tmp_path / "b.png", (0, 255, 0)), _gif(tmp_path / "g.gif")]
    md = "Table 2\n\n| algorithm | stuck | AAR |\n|:--|--:|--:|\n| OBL-PSO | 0 | 3.1 |\n| GA <x> | 4 | 1.0 |\n"
    sections = [
        ReportSection("Campaign", text="Sixty runs.\n\nSecond paragraph with <script>alert(1)</script> & more.",
                      tables=(md, ReportTable([[1, 2.5], ["a", "b"]], headers=("x", "y"), caption="rows"))),
        ReportSection("Figures", figures=(ReportFigure(figs[0], "Fig. 5 <3D>"), figs[1])),
        ReportSection("Animation", figures=(str(figs[2]),), tables=({"gait": "best", "index": 0},)),
    ]
    out = write_report(tmp_path / "out" / "report.html", title="rungait & report", sections=sections,
                       settings={"trials": 60, "algorithms": ["oblpso", "ga"], "nested": {"a": np.float64(1.5)}},
                       versions={"python": "3.11", "numpy": np.__version__}, seeds={"root": 12345})
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert text.count("data:image/") == 3
    assert text.count("data:image/png;base64,") == 2 and text.count("data:image/gif;base64,") == 1

    p = _parse(text)
    assert p.errors == [] and p.stack == []
    names = [t for t, _ in p.tags]
    for tag in ("html", "head", "body", "title", "style", "table", "figure"):
        assert tag in names
    assert names.count("section") == 3 + 3  # ours plus settings, versions, seeds
    assert names.count("img") == 3
    # Self-contained: no resource is fetched by URL.
    for _, attrs in p.tags:
        for key in ("src", "href"):
            v = attrs.get(key) or ""
            assert not v.startswith(("http:", "https:", "//")), v
    assert "<script" not in text  # user text is escaped, not injected
    body_text = "".join(p.text)
    assert "<script>alert(1)</script>" in body_text and "GA <x>" in body_text and "Fig. 5 <3D>" in body_text
    assert "12345" in body_text and "oblpso" in body_text
    assert names.count("table") >= 5  # markdown, rows, dict, settings, versions, seeds


def test_markdown_fallback_and_bad_figure(tmp_path):
    assert "<pre>" in markdown_table_to_html("not | a table")
    html = markdown_table_to_html("| a | b |\n|---|---|\n| 1 \\| 2 | 3 |")
    assert "<td>1 | 2</td>" in html and '<td class="num">3</td>' in html
    bad = tmp_path / "fig.pdf"
    bad.write_bytes(b"%PDF-1.4")
    with pytest.raises(ValueError, match="PNG"):
        write_report(tmp_path / "r.html", title="t", sections=[ReportSection("s", figures=(bad,))], settings={},
                     versions={}, seeds=[1, 2])
    assert not (tmp_path / "r.html").exists()
    seeds = list(range(60))
    out = write_report(tmp_path / "r.html", title="t", sections=[], settings={}, versions={}, seeds=seeds)
    assert _parse(out.read_text()).errors == []


def test_markdown_inline_code_becomes_code_and_html_stays_escaped():
    out = markdown_table_to_html("runs of `oblpso` <b>\n| algorithm | NFC |\n|---|---:|\n| OBL-PSO (`oblpso`) | 105 |")
    assert "<p>runs of <code>oblpso</code> &lt;b&gt;</p>" in out
    assert "<td>OBL-PSO (<code>oblpso</code>)</td>" in out and "`" not in out


def test_a_wide_table_scrolls_inside_its_box_instead_of_running_off_the_page():
    """The MuJoCo comparison has 18 columns: every table sits in a box that scrolls sideways."""
    html = markdown_table_to_html("|" + "|".join(f"column {i}" for i in range(18)) + "|\n|" + "---|" * 18 + "\n|"
                                  + "|".join("1.234567" for _ in range(18)) + "|")
    assert html.startswith('<div class="wide"><table>') and html.endswith("</table></div>")
    from rungait.report import _CSS

    assert "div.wide{overflow-x:auto" in _CSS
