"""Open a rungait report in headless Chromium, take a screenshot, and fail if it does not render cleanly.

    python tools/check_report.py results/report.html --screenshot results/report_screenshot.png

Checks (exit code 1 when one fails, 2 when the check itself cannot run):
- every ``<img>`` has loaded (``complete`` and a non-zero natural size);
- the page logged no console error and raised no error event (a broken image or resource raises one);
- the page fetched nothing but ``data:`` URIs (the report must open offline).

How: a copy of the report with a small probe script at the top of ``<head>`` is loaded with ``--dump-dom``; the
probe writes what it found into the DOM, which Chromium prints. Chromium's own console log (``--enable-logging``)
is scanned for errors too. The screenshot is taken of the report itself, not of the copy, at the page's full
height (capped). Needs Debian's ``chromium`` package (or ``CHROMIUM=/path/to/chrome``); stdlib only.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--allow-file-access-from-files"]

PROBE = """<script>
(function () {
  var errors = [];
  var origError = console.error;
  console.error = function () {
    errors.push("console.error: " + Array.prototype.join.call(arguments, " "));
    return origError.apply(console, arguments);
  };
  window.addEventListener("error", function (e) {
    var t = e.target || {};
    errors.push("error event: " + (e.message || ((t.tagName || "?") + " failed to load: " + (t.alt || t.src || ""))));
  }, true);
  window.addEventListener("load", function () {
    setTimeout(function () {
      var imgs = Array.prototype.slice.call(document.images);
      var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0 && i.naturalHeight > 0); });
      var fetched = performance.getEntriesByType("resource").map(function (r) { return r.name; })
        .filter(function (n) { return n.indexOf("data:") !== 0; });
      var out = {images: imgs.length, broken: bad.map(function (i) { return i.alt || i.src.slice(0, 60); }),
                 errors: errors, external: fetched, height: document.documentElement.scrollHeight,
                 title: document.title};
      var pre = document.createElement("pre");
      pre.id = "rungait-report-check";
      pre.textContent = JSON.stringify(out);
      document.body.appendChild(pre);
    }, 0);
  });
})();
</script>"""

_RESULT = re.compile(r'<pre id="rungait-report-check">(.*?)</pre>', re.S)
_CONSOLE_ERROR = re.compile(r"(?:ERROR|FATAL)[^\n]*CONSOLE|CONSOLE[^\n]*(?:error|Uncaught)", re.I)


def chromium() -> str | None:
    """The Chromium executable: ``$CHROMIUM``, else the first of chromium, chromium-browser, google-chrome."""
    if os.environ.get("CHROMIUM"):
        return os.environ["CHROMIUM"]
    return next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)


def _run(browser: str, args: list[str], profile: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    cmd = [browser, *FLAGS, f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


def check(report: Path, screenshot: Path, width: int = 1280, max_height: int = 16000,
          timeout: float = 120.0) -> tuple[list[str], dict[str, object]]:
    """Problems found (empty when the report is fine) and the probe's findings."""
    browser = chromium()
    if browser is None:
        raise FileNotFoundError("no Chromium found: apt-get install chromium (or set CHROMIUM=/path/to/chrome)")
    html = report.read_text(encoding="utf-8")
    head = re.search(r"<head[^>]*>", html, re.I)
    probed = html[: head.end()] + PROBE + html[head.end():] if head else PROBE + html
    problems: list[str] = []
    with tempfile.TemporaryDirectory(prefix="rungait-check-report-") as tmp:
        tmpdir = Path(tmp)
        copy = tmpdir / "probed.html"
        copy.write_text(probed, encoding="utf-8")
        dom = _run(browser, ["--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000", "--dump-dom",
                             copy.as_uri()], tmpdir / "profile-dom", timeout)
        match = _RESULT.search(dom.stdout)
        if match is None:
            raise RuntimeError(f"Chromium printed no probe result (exit code {dom.returncode}): "
                               f"{dom.stderr.strip()[-800:]}")
        found: dict[str, object] = json.loads(_unescape(match.group(1)))
        if not found["images"]:
            problems.append("the page has no images")
        problems += [f"image did not load: {b}" for b in found["broken"]]  # type: ignore[attr-defined]
        problems += [str(e) for e in found["errors"]]  # type: ignore[attr-defined]
        problems += [f"fetched a non-embedded resource: {u}" for u in found["external"]]  # type: ignore[attr-defined]
        problems += [f"Chromium console: {ln.strip()}" for ln in dom.stderr.splitlines()
                     if _CONSOLE_ERROR.search(ln)]
        height = min(max_height, max(800, int(found["height"])))  # type: ignore[call-overload]
        screenshot.parent.mkdir(parents=True, exist_ok=True)
        partial = screenshot.with_name(f".{screenshot.name}.tmp.png")
        shot = _run(browser, [f"--screenshot={partial}", f"--window-size={width},{height}",
                              "--virtual-time-budget=10000", report.resolve().as_uri()], tmpdir / "profile-shot",
                    timeout)
        if not partial.exists() or partial.stat().st_size == 0:
            raise RuntimeError(f"Chromium wrote no screenshot (exit code {shot.returncode}): "
                               f"{shot.stderr.strip()[-800:]}")
        os.replace(partial, screenshot)
        found["screenshot_height"] = height
    return problems, found


def _unescape(text: str) -> str:
    import html

    return html.unescape(text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("report", type=Path, nargs="?", default=Path("results/report.html"))
    ap.add_argument("--screenshot", type=Path, default=None,
                    help="PNG to write (default: report_screenshot.png next to the report)")
    ap.add_argument("--width", type=int, default=1280, help="window width [px]")
    args = ap.parse_args(argv)
    if not args.report.is_file():
        print(f"error: {args.report}: no such report; write it first (make run)", file=sys.stderr)
        return 2
    shot = args.screenshot or args.report.with_name("report_screenshot.png")
    try:
        problems, found = check(args.report, shot, width=args.width)
    except (OSError, RuntimeError, subprocess.TimeoutExpired, ValueError) as exc:
        print(f"error: cannot check {args.report}: {exc}", file=sys.stderr)
        return 2
    print(f"{args.report}: {found['images']} images, page height {found['height']} px; screenshot {shot} "
          f"({found['screenshot_height']} px high)")
    for p in problems:
        print(f"FAIL: {p}", file=sys.stderr)
    if problems:
        return 1
    print("report renders in Chromium: every image loaded, no console error, nothing fetched from outside")
    return 0


if __name__ == "__main__":
    sys.exit(main())
