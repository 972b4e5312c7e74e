"""Self-contained HTML reports of an output folder (``seapilot report DIR``).

The report is generic: it renders whatever tables (``*.csv``) and figures (``*.png``) a
folder holds, so it works for ``reproduce``, ``run`` and any later command that writes an
output folder.  Two files get special treatment:

- ``table2_vs_paper.csv`` (a reproduction) is shown first, as the paper's Table 2 beside
  seapilot's values with relative differences and their mean absolute value (MARE);
- ``scenario.toml`` (``tuned.toml`` of ``tune``, ``base.toml`` of a sweep, when there is no
  ``scenario.toml``) is shown verbatim, and its seeds are quoted in the header; other TOML
  files (``sweep.toml``) are shown verbatim with the text output.

A folder holds results when a seapilot command wrote it: a table, figure, dataset or
scenario file at its top level (:func:`has_results`); ``seapilot report`` refuses any other
folder.

Everything is inlined (CSS in a ``<style>`` element, figures as base64 ``data:`` URIs), so
the file opens offline and can be mailed or archived alone.  Large tables (the time
series) are cut to their first rows: the report is for reading, the CSV for analysis.
Building it reads each file once and does no plotting, so it costs milliseconds.
"""

from __future__ import annotations

import base64
import csv
import datetime as _dt
import html
import io
import math
import tomllib
from pathlib import Path

from ..errors import ConfigError
from .outputs import write_text_atomic

__all__ = ["REPORT_NAME", "MAX_TABLE_ROWS", "PREVIEW_ROWS", "COMPARISON", "VERDICT",
           "format_cell", "build_report", "write_report"]

REPORT_NAME = "report.html"
"""File name of the report inside the output folder."""

MAX_TABLE_ROWS = 40
"""Tables longer than this are shown by their first :data:`PREVIEW_ROWS` rows."""

PREVIEW_ROWS = 12
"""Rows shown of a long table."""

COMPARISON = "table2_vs_paper.csv"

VERDICT = "verdict.csv"
"""The table of ``seapilot verdict``: shown first, each criterion green (pass), red (fail)
or grey (not applicable), with the notes of ``verdict.json`` when it is there."""

_CSS = """
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:2em auto;
max-width:1100px;padding:0 1em;color:#1d2329;line-height:1.45}
h1{font-size:1.6em;margin-bottom:.2em}h2{font-size:1.25em;margin-top:1.8em;
border-bottom:1px solid #d0d7de;padding-bottom:.2em}h3{font-size:1.05em;margin-top:1.4em}
table{border-collapse:collapse;margin:.6em 0;font-size:.9em}
th,td{border:1px solid #d0d7de;padding:.25em .6em}th{background:#f3f5f7;text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums}
td.good{background:#e6f4ea}td.fair{background:#fff8e1}td.poor{background:#fdecea}
td.na{background:#eef0f2;color:#57606a}
.meta td:first-child{font-weight:600;background:#f8f9fa}
pre{background:#f6f8fa;border:1px solid #d0d7de;padding:.8em;overflow:auto;font-size:.85em}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.85em;color:#57606a}.note{color:#57606a;font-size:.9em}
.mare{font-size:1.1em;font-weight:600}.scroll{overflow-x:auto}
"""


def _esc(value: object) -> str:
    return html.escape(str(value), quote=True)


def _number(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value


def format_cell(text: str) -> str:
    """How a CSV cell is shown: numbers to 4 significant digits, text unchanged.

    Parameters
    ----------
    text : str
        The cell as written in the CSV file.

    Returns
    -------
    str

    Examples
    --------
    >>> format_cell("0.42325717"), format_cell("713313.61"), format_cell("SMC")
    ('0.4233', '713,314', 'SMC')
    >>> format_cell("40"), format_cell("")
    ('40', '')
    """
    value = _number(text)
    if value is None or text.strip() == "":
        return text
    if value.is_integer() and "." not in text and "e" not in text.lower():
        return text
    if math.isfinite(value) and 1e4 <= abs(value) < 1e9:
        # Moments in N m: whole numbers with separators read better than 7.133e+05.
        return f"{value:,.0f}"
    return f"{value:.4g}"


def _read_csv(path: Path) -> tuple[list[str], list[list[str]], int]:
    """Header, the rows to show, and the total number of data rows."""
    text = path.read_bytes().decode("utf-8", errors="replace")
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except (StopIteration, csv.Error):
        return [], [], 0
    rows: list[list[str]] = []
    total = 0
    try:
        for row in reader:
            total += 1
            if len(rows) < MAX_TABLE_ROWS + 1:
                rows.append(row)
    except csv.Error:
        pass
    if total > MAX_TABLE_ROWS:
        rows = rows[:PREVIEW_ROWS]
    return header, rows, total


def _table(header: list[str], rows: list[list[str]], css_class: str = "") -> str:
    cls = f' class="{css_class}"' if css_class else ""
    out = [f'<div class="scroll"><table{cls}>', "<thead><tr>"]
    out += [f"<th>{_esc(h)}</th>" for h in header]
    out.append("</tr></thead><tbody>")
    for row in rows:
        cells = []
        for cell in row:
            if _number(cell) is not None:
                cells.append(f'<td class="num" title="{_esc(cell)}">{_esc(format_cell(cell))}'
                             "</td>")
            else:
                cells.append(f"<td>{_esc(cell)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def _csv_section(path: Path, name: str) -> str:
    header, rows, total = _read_csv(path)
    parts = [f'<h3 id="{_esc(name)}">{_esc(name)}</h3>']
    if not header:
        parts.append('<p class="note">empty table</p>')
        return "\n".join(parts)
    parts.append(_table(header, rows, "data"))
    if total > len(rows):
        parts.append(f'<p class="note">first {len(rows)} of {total} rows; the full table is '
                     f"in {_esc(name)}</p>")
    return "\n".join(parts)


def _grade(rel_diff: float) -> str:
    size = abs(rel_diff)
    return "good" if size <= 0.1 else "fair" if size <= 0.3 else "poor"


def _comparison_section(path: Path) -> str:
    header, rows, _ = _read_csv(path)
    want = ["metric", "controller", "seapilot", "paper", "rel_diff"]
    if header[:5] != want:
        return _csv_section(path, path.name)
    body = []
    diffs = []
    for row in rows:
        if len(row) < 5:
            continue
        metric, controller, ours, paper, rel = row[:5]
        value = _number(rel)
        grade = ""
        text = rel
        if value is not None and math.isfinite(value):
            diffs.append(abs(value))
            grade = f" {_grade(value)}"
            text = f"{100 * value:+.1f} %"
        body.append(
            f"<tr><td>{_esc(metric)}</td><td>{_esc(controller)}</td>"
            f'<td class="num" title="{_esc(ours)}">{_esc(format_cell(ours))}</td>'
            f'<td class="num" title="{_esc(paper)}">{_esc(format_cell(paper))}</td>'
            f'<td class="num{grade}" title="{_esc(rel)}">{_esc(text)}</td></tr>')
    mare = (f'<p class="mare" id="mare">MARE over the {len(diffs)} Table 2 entries: '
            f"{100 * sum(diffs) / len(diffs):.1f} %</p>" if diffs else "")
    return "\n".join([
        '<h2 id="reproduction">Table 2 beside Liu (2019)</h2>',
        '<p class="note">RMSE, mean over the seeds; relative difference = seapilot / paper '
        "&minus; 1 (green within 10 %, yellow within 30 %). The readings behind these "
        "numbers are explained in docs/reproduction.md.</p>",
        mare,
        '<table class="comparison"><thead><tr><th>metric</th><th>controller</th>'
        "<th>seapilot</th><th>paper</th><th>relative difference</th></tr></thead><tbody>",
        *body,
        "</tbody></table>",
    ])


def _verdict_section(path: Path) -> str:
    header, rows, _ = _read_csv(path)
    want = ["criterion", "value", "limit", "unit", "pass", "margin"]
    if header[:6] != want:
        return _csv_section(path, path.name)
    notes: dict[str, str] = {}
    try:
        import json

        data = json.loads((path.parent / "verdict.json").read_text(encoding="utf-8"))
        notes = {r["criterion"]: str(r.get("note", "")) for r in data.get("rows", [])}
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        pass
    body, failed, judged = [], 0, 0
    for row in rows:
        if len(row) < 6:
            continue
        criterion, value, limit, unit, passed, margin = row[:6]
        grade = {"true": "good", "false": "poor"}.get(passed, "na")
        failed += passed == "false"
        judged += passed in ("true", "false")
        label = {"true": "pass", "false": "fail"}.get(passed, passed)
        body.append(
            f"<tr><td>{_esc(criterion)}</td>"
            f'<td class="num" title="{_esc(value)}">{_esc(format_cell(value) or "-")}</td>'
            f'<td class="num">{_esc(format_cell(limit))}</td><td>{_esc(unit)}</td>'
            f'<td class="{grade}">{_esc(label)}</td>'
            f'<td class="num {grade}" title="{_esc(margin)}">{_esc(format_cell(margin) or "-")}'
            f'</td><td class="note">{_esc(notes.get(criterion, ""))}</td></tr>')
    return "\n".join([
        '<h2 id="verdict">Verdict</h2>',
        f'<p class="mare">{failed} of {judged} criteria fail'
        + (f" ({len(body) - judged} not applicable)" if len(body) > judged else "") + "</p>",
        '<p class="note">IMO MSC.137(76), SOLAS II-1/29.3.2 and course keeping over seeds '
        "(docs/verdicts.md); margin = limit &minus; value for an upper limit, value &minus; "
        "limit for a probability, positive passes (green pass, red fail, grey not "
        "applicable).</p>",
        '<table class="verdict"><thead><tr><th>criterion</th><th>value</th><th>limit</th>'
        "<th>unit</th><th>pass</th><th>margin</th><th>note</th></tr></thead><tbody>",
        *body,
        "</tbody></table>",
    ])


def _figure(path: Path, name: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure id="{_esc(name)}"><img alt="{_esc(name)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{_esc(name)}</figcaption>'
            "</figure>")


def _scenario_meta(text: str) -> dict[str, str]:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return {"scenario": "scenario.toml could not be parsed"}
    meta = {}
    if isinstance(data.get("name"), str):
        meta["scenario"] = data["name"]
    if isinstance(data.get("description"), str) and data["description"]:
        meta["description"] = data["description"]
    sim = data.get("simulation")
    if isinstance(sim, dict):
        seeds, first = sim.get("seeds"), sim.get("first_seed", 0)
        if isinstance(seeds, int) and isinstance(first, int):
            meta["seeds"] = (f"{seeds} ({first})" if seeds == 1
                             else f"{seeds} ({first} to {first + seeds - 1})")
        for key, label in (("duration_s", "duration per run"), ("dt_s", "step")):
            if isinstance(sim.get(key), int | float):
                meta[label] = f"{sim[key]:g} s"
    controllers = data.get("controllers")
    if isinstance(controllers, dict):
        meta["controllers"] = ", ".join(map(str, controllers))
    return meta


RESULT_SUFFIXES = (".csv", ".png", ".nc")
"""Suffixes of the files seapilot commands write as results."""

RESULT_NAMES = ("scenario.toml", "tuned.toml", "sweep.toml")
"""Other files that only a seapilot output folder holds."""

SCENARIO_FILES = ("scenario.toml", "tuned.toml", "base.toml")
"""The scenario a folder was run with, in order of preference."""


def has_results(folder: str | Path) -> bool:
    """True when ``folder`` holds, at its top level, a file a seapilot command writes.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> has_results(d)
    False
    >>> _ = (d / "metrics.csv").write_text("controller,seed\\n")
    >>> has_results(d)
    True
    """
    folder = Path(folder)
    try:
        return any(p.is_file() and not p.name.startswith(".")
                   and (p.suffix in RESULT_SUFFIXES or p.name in RESULT_NAMES)
                   for p in folder.iterdir())
    except OSError:
        return False


def _files(folder: Path, suffix: str) -> list[Path]:
    found = [p for p in folder.rglob(f"*{suffix}")
             if p.is_file() and not any(part.startswith(".")
                                        for part in p.relative_to(folder).parts)]
    return sorted(found, key=lambda p: p.relative_to(folder).as_posix())


def build_report(folder: str | Path, title: str | None = None,
                 generated: _dt.datetime | None = None, label: str | None = None) -> str:
    """The HTML report of an output folder, as text.

    Parameters
    ----------
    folder : str or Path
        Output folder of ``seapilot reproduce``, ``run`` or any command that writes
        tables (CSV) and figures (PNG).
    title : str, optional
        Heading (default: from the folder's ``scenario.toml``, else the folder name).
    generated : datetime, optional
        Date shown in the report (default: now, UTC).
    label : str, optional
        Folder name shown in the report (default: the folder's name; commands that
        build the report in a staging folder pass the final one).

    Returns
    -------
    str
        A complete, self-contained HTML document.

    Raises
    ------
    ConfigError
        If ``folder`` is not a folder, or holds no results (:func:`has_results`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "summary.csv").write_text("metric,SMC\\nyaw_deg,0.4307\\n")
    >>> page = build_report(d, title="demo")
    >>> page.startswith("<!DOCTYPE html>"), "0.4307" in page, "http" in page
    (True, True, False)
    """
    from .. import __version__

    folder = Path(folder)
    if not folder.is_dir():
        raise ConfigError("DIR", f"must be an output folder, got {str(folder)!r}")
    if not has_results(folder):
        raise ConfigError("DIR", f"{str(folder)!r} holds no seapilot results (no .csv, .png, "
                                 f".nc or scenario.toml at its top level)")
    tables = [p for p in _files(folder, ".csv")]
    figures = _files(folder, ".png")
    when = (generated or _dt.datetime.now(_dt.UTC)).strftime("%Y-%m-%d %H:%M UTC")
    scenario_path = next((folder / name for name in SCENARIO_FILES
                          if (folder / name).is_file()), folder / "scenario.toml")
    scenario_text = (scenario_path.read_bytes().decode("utf-8", errors="replace")
                     if scenario_path.is_file() else None)
    meta = _scenario_meta(scenario_text) if scenario_text is not None else {}
    heading = title or meta.get("scenario") or folder.resolve().name
    rows = {"seapilot version": __version__, "date": when,
            "folder": label or folder.resolve().name,
            **meta}
    if scenario_text is None:
        rows["scenario"] = "no scenario.toml in this folder"

    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>seapilot report: {_esc(heading)}</title>", f"<style>{_CSS}</style>",
             "</head><body>", f"<h1>seapilot report: {_esc(heading)}</h1>",
             '<table class="meta" id="meta"><tbody>']
    parts += [f"<tr><td>{_esc(k)}</td><td>{_esc(v)}</td></tr>" for k, v in rows.items()]
    parts.append("</tbody></table>")

    comparison = folder / COMPARISON
    if comparison.is_file():
        parts.append(_comparison_section(comparison))
    verdict = folder / VERDICT
    if verdict.is_file():
        parts.append(_verdict_section(verdict))
    others = [p for p in tables if p not in (comparison, verdict)]
    if others:
        parts.append('<h2 id="tables">Tables</h2>')
        parts += [_csv_section(p, p.relative_to(folder).as_posix()) for p in others]
    if figures:
        parts.append('<h2 id="figures">Figures</h2>')
        parts += [_figure(p, p.relative_to(folder).as_posix()) for p in figures]
    texts = [*_files(folder, ".txt"),
             *(p for p in _files(folder, ".toml") if p != scenario_path)]
    if texts:
        parts.append('<h2 id="notes">Text output</h2>')
        for p in texts:
            name = p.relative_to(folder).as_posix()
            body = p.read_bytes().decode("utf-8", errors="replace")
            parts.append(f"<h3>{_esc(name)}</h3><pre>{_esc(body)}</pre>")
    if scenario_text is not None:
        parts.append(f'<h2 id="scenario">Scenario ({_esc(scenario_path.name)})</h2>')
        parts.append(f"<pre>{_esc(scenario_text)}</pre>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_report(folder: str | Path, title: str | None = None,
                 label: str | None = None) -> Path:
    """Write ``report.html`` into an output folder atomically; returns its path.

    Parameters
    ----------
    folder : str or Path
        Output folder (see :func:`build_report`).
    title : str, optional
        Heading of the report.
    label : str, optional
        Folder name shown in the report (default: the folder's name).

    Returns
    -------
    Path
        ``folder / "report.html"``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "t.csv").write_text("a,b\\n1,2\\n")
    >>> write_report(d).name
    'report.html'
    """
    page = build_report(folder, title, label=label)
    path = Path(folder) / REPORT_NAME
    try:
        write_text_atomic(path, page)
    except OSError as exc:
        raise ConfigError("DIR", f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    return path
