"""A self-contained HTML report: figures embedded as base64 ``data:`` URIs, tables, settings, versions and seeds.

The file has no external resources (no scripts, style sheets, fonts or images by URL), so it opens offline and can
be mailed as one attachment. All text is escaped with :func:`html.escape`.
"""

from __future__ import annotations

import base64
import html
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .io import to_jsonable, write_text

__all__ = ["ReportFigure", "ReportSection", "ReportTable", "markdown_table_to_html", "render_report", "write_report"]

_MIME = {
    b"\x89PNG\r\n\x1a\n": "image/png",
    b"GIF87a": "image/gif",
    b"GIF89a": "image/gif",
    b"\xff\xd8\xff": "image/jpeg",
}

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{border-bottom:2px solid #444;padding-bottom:.2em}
h2{border-bottom:1px solid #bbb;padding-bottom:.15em;margin-top:2em}
nav ol{columns:2}
figure{margin:1.2em 0;text-align:center}
figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.9em;color:#555;margin-top:.3em}
table{border-collapse:collapse;margin:1em 0;font-size:.9em}
div.wide{overflow-x:auto;max-width:100%}
caption{caption-side:top;text-align:left;font-weight:600;padding-bottom:.3em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f0f0f0}
tbody tr:nth-child(even){background:#fafafa}
summary{cursor:pointer;color:#555}
td.num{text-align:right;font-variant-numeric:tabular-nums}
pre{background:#f6f6f6;border:1px solid #ddd;padding:.6em;overflow-x:auto;font-size:.85em}
footer{margin-top:3em;font-size:.8em;color:#777}
""".strip()


@dataclass(frozen=True)
class ReportFigure:
    """An image file to embed (PNG, GIF, JPEG or SVG) and its caption."""

    path: str | Path
    caption: str = ""


@dataclass(frozen=True)
class ReportTable:
    """A table as rows of cells (any values; rendered with ``str``) and optional headers and caption."""

    rows: Sequence[Sequence[Any]]
    headers: Sequence[str] | None = None
    caption: str = ""


@dataclass(frozen=True)
class ReportSection:
    """One ``<section>``: a title, paragraphs of plain text (blank-line separated), figures and tables.

    ``figures`` items are :class:`ReportFigure` or bare paths. ``tables`` items are :class:`ReportTable`, a markdown
    pipe table as a string (e.g. the contents of ``table2.md``), or a dict rendered as a key/value table.
    """

    title: str
    text: str = ""
    figures: Sequence[ReportFigure | str | Path] = field(default_factory=tuple)
    tables: Sequence[ReportTable | str | Mapping[str, Any]] = field(default_factory=tuple)


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


_CODE = re.compile(r"`([^`\n]+)`")


def _md(x: Any) -> str:
    """Escaped text with markdown inline code (a name in backticks) as ``<code>``: tables and notes are markdown."""
    return _CODE.sub(r"<code>\1</code>", _e(x))


def _data_uri(path: str | Path) -> str:
    p = Path(path)
    raw = p.read_bytes()
    mime = next((m for sig, m in _MIME.items() if raw.startswith(sig)), None)
    if mime is None and p.suffix.lower() == ".svg":
        mime = "image/svg+xml"
    if mime is None:
        raise ValueError(f"{p}: not a PNG, GIF, JPEG or SVG image; only these can be embedded in the report")
    return f"data:{mime};base64,{base64.b64encode(raw).decode('ascii')}"


def _is_number(s: str) -> bool:
    try:
        float(s.replace(",", "").replace("%", ""))
    except ValueError:
        return False
    return True


def _cell(tag: str, value: Any) -> str:
    text = str(value)
    cls = ' class="num"' if tag == "td" and _is_number(text.strip()) else ""
    return f"<{tag}{cls}>{_md(text)}</{tag}>"


def _table_html(rows: Sequence[Sequence[Any]], headers: Sequence[Any] | None = None, caption: str = "") -> str:
    out = ['<div class="wide"><table>']  # a table wider than the page scrolls inside its box
    if caption:
        out.append(f"<caption>{_e(caption)}</caption>")
    if headers:
        out.append("<thead><tr>" + "".join(_cell("th", h) for h in headers) + "</tr></thead>")
    out.append("<tbody>")
    for row in rows:
        out.append("<tr>" + "".join(_cell("td", c) for c in row) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def _split_pipe_row(line: str) -> list[str]:
    s = line.strip()
    s = s[1:] if s.startswith("|") else s
    s = s[:-1] if s.endswith("|") and not s.endswith("\\|") else s
    cells, cur, i = [], [], 0
    while i < len(s):
        if s[i] == "\\" and i + 1 < len(s) and s[i + 1] == "|":  # escaped pipe inside a cell
            cur.append("|")
            i += 2
            continue
        if s[i] == "|":
            cells.append("".join(cur).strip())
            cur = []
        else:
            cur.append(s[i])
        i += 1
    cells.append("".join(cur).strip())
    return cells


def _is_separator(cells: list[str]) -> bool:
    return bool(cells) and all(c and set(c) <= set(":- ") and "-" in c for c in cells)


def markdown_table_to_html(md: str, caption: str = "") -> str:
    """Render a markdown pipe table (header row, ``|---|`` separator, body rows) as an HTML ``<table>``.

    Text that is not a pipe table is shown verbatim in a ``<pre>`` block rather than guessed at. Lines before and
    after the table (e.g. a title or a footnote) become paragraphs.
    """
    lines = md.strip("\n").splitlines()
    idx = [i for i, ln in enumerate(lines) if ln.strip().startswith("|") or ln.count("|") >= 2]
    if len(idx) >= 2 and idx == list(range(idx[0], idx[-1] + 1)):
        header = _split_pipe_row(lines[idx[0]])
        sep = _split_pipe_row(lines[idx[0] + 1])
        if _is_separator(sep):
            body = [_split_pipe_row(lines[i]) for i in idx[2:]]
            width = len(header)
            body = [(r + [""] * width)[:width] for r in body]
            before = [ln for ln in lines[: idx[0]] if ln.strip()]
            after = [ln for ln in lines[idx[-1] + 1 :] if ln.strip()]
            parts = [f"<p>{_md(ln)}</p>" for ln in before]
            parts.append(_table_html(body, header, caption))
            parts += [f"<p>{_md(ln)}</p>" for ln in after]
            return "\n".join(parts)
    cap = f"<p><strong>{_e(caption)}</strong></p>\n" if caption else ""
    return f"{cap}<pre>{_e(md)}</pre>"


def _value_text(v: Any) -> str:
    v = to_jsonable(v)
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=False, ensure_ascii=False)
    return "" if v is None else str(v)


def _mapping_table(m: Mapping[str, Any], caption: str = "") -> str:
    return _table_html([(k, _value_text(v)) for k, v in m.items()], ("key", "value"), caption)


def _seeds_html(seeds: Mapping[str, Any] | Sequence[Any]) -> str:
    if isinstance(seeds, Mapping):
        return _mapping_table(seeds)
    items = list(seeds)
    # Long seed lists (one per run) are more readable as compact JSON than as a tall table.
    if len(items) > 20 or any(isinstance(s, (dict, list, tuple)) for s in items):
        return f"<pre>{_e(json.dumps(to_jsonable(items), ensure_ascii=False))}</pre>"
    return _table_html([(i, _value_text(s)) for i, s in enumerate(items)], ("run", "seed"))


def _text_html(text: str) -> str:
    paras = [p.strip() for p in text.strip().split("\n\n") if p.strip()]
    return "\n".join("<p>" + _md(p).replace("\n", "<br>\n") + "</p>" for p in paras)


def _anchor(i: int) -> str:
    return f"sec-{i + 1}"


def _section_html(i: int, sec: ReportSection) -> str:
    out = [f'<section id="{_anchor(i)}">', f"<h2>{_e(sec.title)}</h2>"]
    if sec.text:
        out.append(_text_html(sec.text))
    for tab in sec.tables:
        if isinstance(tab, ReportTable):
            out.append(_table_html(tab.rows, tab.headers, tab.caption))
        elif isinstance(tab, str):
            out.append(markdown_table_to_html(tab))
        elif isinstance(tab, Mapping):
            out.append(_mapping_table(tab))
        else:
            raise TypeError(f"section {sec.title!r}: unsupported table type {type(tab).__name__}")
    for fig in sec.figures:
        f = fig if isinstance(fig, ReportFigure) else ReportFigure(fig)
        cap = f.caption or Path(f.path).name
        out.append(f'<figure><img src="{_data_uri(f.path)}" alt="{_e(cap)}">'
                   f"<figcaption>{_e(cap)}</figcaption></figure>")
    out.append("</section>")
    return "\n".join(out)


def render_report(
    *,
    title: str,
    sections: Sequence[ReportSection],
    settings: Mapping[str, Any],
    versions: Mapping[str, Any],
    seeds: Mapping[str, Any] | Sequence[Any],
    created: str | None = None,
) -> str:
    """The report as an HTML string; see :func:`write_report`."""
    tail = [
        ReportSection("Settings"),
        ReportSection("Versions"),
        ReportSection("Seeds"),
    ]
    all_secs = list(sections) + tail
    nav = "\n".join(f'<li><a href="#{_anchor(i)}">{_e(s.title)}</a></li>' for i, s in enumerate(all_secs))
    body = [_section_html(i, s) for i, s in enumerate(sections)]
    n = len(sections)
    settings_json = _e(json.dumps(to_jsonable(settings), indent=2, ensure_ascii=False))
    body.append(f'<section id="{_anchor(n)}">\n<h2>Settings</h2>\n{_mapping_table(settings)}\n'
                f"<details><summary>as JSON</summary><pre>{settings_json}</pre></details>\n</section>")
    body.append(f'<section id="{_anchor(n + 1)}">\n<h2>Versions</h2>\n{_mapping_table(versions)}\n</section>')
    body.append(f'<section id="{_anchor(n + 2)}">\n<h2>Seeds</h2>\n{_seeds_html(seeds)}\n</section>')
    footer = f"<footer>Generated {_e(created) + ' ' if created else ''}by rungait.</footer>"
    return "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(title)}</title>",
        f"<style>\n{_CSS}\n</style>",
        "</head>",
        "<body>",
        "<main>",
        f"<h1>{_e(title)}</h1>",
        f"<nav><ol>\n{nav}\n</ol></nav>",
        *body,
        "</main>",
        footer,
        "</body>",
        "</html>",
        "",
    ])


def write_report(
    path: str | Path,
    *,
    title: str,
    sections: Sequence[ReportSection],
    settings: Mapping[str, Any],
    versions: Mapping[str, Any],
    seeds: Mapping[str, Any] | Sequence[Any],
    created: str | None = None,
) -> Path:
    """Write a self-contained ``report.html``.

    Args:
        path: output file.
        title: page title and heading.
        sections: content sections, in order; a table of contents links to each.
        settings: campaign configuration (key/value table, plus the same as JSON in a collapsed block for copying).
        versions: package / tool versions and git revision (key/value table).
        seeds: root seed and per-run seeds: a mapping (key/value table) or a list (table, or JSON when long).
        created: optional timestamp for the footer; omitted by default so the same inputs give the same bytes.

    Returns:
        ``path`` as a :class:`~pathlib.Path`. Every figure is embedded exactly once as a ``data:image/…`` URI.
    """
    text = render_report(title=title, sections=sections, settings=settings, versions=versions, seeds=seeds,
                         created=created)
    return write_text(path, text)
