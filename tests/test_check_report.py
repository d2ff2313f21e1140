"""tools/check_report.py (``make check-report``) passes a clean report and catches a broken image and a console
error. Needs Chromium (Debian's package); skipped without it."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
from PIL import Image

from rungait.report import ReportFigure, ReportSection, write_report

_TOOL = Path(__file__).resolve().parents[1] / "tools" / "check_report.py"
_spec = importlib.util.spec_from_file_location("check_report", _TOOL)
assert _spec is not None and _spec.loader is not None
check_report = importlib.util.module_from_spec(_spec)
sys.modules["check_report"] = check_report
_spec.loader.exec_module(check_report)

pytestmark = pytest.mark.skipif(check_report.chromium() is None, reason="no Chromium (apt-get install chromium)")


def _report(tmp_path: Path) -> Path:
    png = tmp_path / "a.png"
    Image.new("RGB", (40, 30), (200, 30, 30)).save(png)
    return write_report(tmp_path / "report.html", title="t", sections=[ReportSection("S", figures=[
        ReportFigure(png, "red")])], settings={}, versions={}, seeds={})


def test_clean_report_passes(tmp_path):
    shot = tmp_path / "shot.png"
    assert check_report.main([str(_report(tmp_path)), "--screenshot", str(shot), "--width", "600"]) == 0
    im = Image.open(shot)
    assert im.size[0] == 600 and im.size[1] >= 800


def test_broken_image_and_console_error_fail(tmp_path):
    page = _report(tmp_path)
    text = page.read_text()
    start = text.index("base64,") + len("base64,")
    text = text[:start] + "AAAA" + text[start + 40:]  # a corrupt PNG
    page.write_text(text.replace("</body>", "<script>console.error('boom')</script></body>"))
    problems, found = check_report.check(page, tmp_path / "shot.png", width=600)
    assert found["images"] == 1 and found["broken"] == ["red"]
    assert "image did not load: red" in problems and "console.error: boom" in problems


def test_missing_report_exits_2(tmp_path):
    assert check_report.main([str(tmp_path / "nope.html")]) == 2
