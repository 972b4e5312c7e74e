"""The HTML report: self-contained, correct values, rendered in a real headless Chromium."""

import csv
import os
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from seapilot.cli import main
from seapilot.io.report import build_report, format_cell, write_report


@pytest.fixture(scope="module")
def rep_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "liu"
    assert main(["reproduce", "--out", str(out), "--seeds", "2", "--duration", "20"]) == 0
    return out


class Dom(HTMLParser):
    """Tables (by class) as lists of rows of cell texts, images' src, links."""

    def __init__(self):
        super().__init__()
        self.tables, self.images, self.refs = {}, [], []
        self._table = self._row = self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("src", "href"):
            if key in a:
                self.refs.append(a[key])
        if tag == "table":
            self._table = self.tables.setdefault(a.get("class", ""), [])
        elif tag == "tr" and self._table is not None:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []
        elif tag == "img":
            self.images.append(a.get("src", ""))

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self._table.append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def parse(text):
    dom = Dom()
    dom.feed(text)
    return dom


def expected_comparison(folder):
    with open(folder / "table2_vs_paper.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [[r["metric"], r["controller"], format_cell(r["seapilot"]), format_cell(r["paper"]),
             f"{100 * float(r['rel_diff']):+.1f} %"] for r in rows]


def test_reproduce_writes_a_self_contained_report(rep_dir):
    page = (rep_dir / "report.html").read_text()
    dom = parse(page)
    # offline: every reference is inline (figures as data URIs), nothing to fetch
    assert dom.refs and all(ref.startswith("data:image/png;base64,") for ref in dom.refs)
    assert "http://" not in page and "https://" not in page and "@import" not in page
    assert len(dom.images) == 6
    assert dom.tables["comparison"][1:] == expected_comparison(rep_dir)
    meta = dict(r for r in dom.tables["meta"] if len(r) == 2)
    assert meta["seeds"] == "2 (0 to 1)" and meta["scenario"] == "liu2019"
    assert meta["folder"] == str(rep_dir)  # the final folder, not the staging one
    assert "[controllers.smc_ndo]" in page  # the scenario as run


def test_report_of_any_folder_and_long_tables(tmp_path):
    (tmp_path / "sub").mkdir()
    rows = "\n".join(f"{i},{i * 0.5}" for i in range(100))
    (tmp_path / "sub" / "long.csv").write_text("i,x\n" + rows + "\n")
    (tmp_path / "odd.csv").write_bytes(b'a,b\n"unterminated,\xff\xfe\n')
    (tmp_path / ".hidden.csv").write_text("secret,1\n")
    page = build_report(tmp_path)
    dom = parse(page)
    assert "sub/long.csv" in page and "first 12 of 100 rows" in page
    assert "secret" not in page and "no scenario.toml" in page
    assert dom.tables["data"][-1] == ["11", "5.5"]


def test_report_command_and_errors(tmp_path, capsys):
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert main(["report", str(tmp_path)]) == 2  # nothing to report
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("seapilot: error: DIR") for line in err)
    assert not (tmp_path / "report.html").exists()
    (tmp_path / "t.csv").write_text("a\n1\n")
    assert main(["report", str(tmp_path)]) == 0
    assert (tmp_path / "report.html").stat().st_mode & 0o044 == 0o044


def test_interrupted_report_leaves_old_report(tmp_path, monkeypatch):
    (tmp_path / "t.csv").write_text("a\n1\n")
    (tmp_path / "report.html").write_text("old")
    import seapilot.io.outputs as outputs

    def boom(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs.os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        write_report(tmp_path)
    assert (tmp_path / "report.html").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html", "t.csv"]


def test_no_report_option(tmp_path):
    out = tmp_path / "o"
    assert main(["reproduce", "--out", str(out), "--seeds", "1", "--duration", "5",
                 "--no-figures", "--no-report"]) == 0
    assert (out / "table2.csv").exists() and not (out / "report.html").exists()


def chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("CI") == "true":
            pytest.fail("chromium is not installed (.ci/run installs it)")
        pytest.skip("chromium is not installed")
    return exe


def run_chromium(exe, tmp_path, *args):
    profile = tmp_path / "profile"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", "--disable-dev-shm-usage", f"--user-data-dir={profile}",
           # no name resolves: the page must not need the network
           "--host-resolver-rules=MAP * ~NOTFOUND", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc


def test_report_renders_in_headless_chromium(rep_dir, tmp_path):
    exe = chromium()
    url = (rep_dir / "report.html").resolve().as_uri()
    dom = parse(run_chromium(exe, tmp_path, "--dump-dom", url).stdout)
    assert dom.tables["comparison"][0] == ["metric", "controller", "seapilot", "paper",
                                           "relative difference"]
    assert dom.tables["comparison"][1:] == expected_comparison(rep_dir)
    assert len(dom.tables["comparison"]) == 15  # header + the 14 Table 2 entries
    with open(rep_dir / "table2.csv", newline="") as fh:
        table2 = [[format_cell(c) for c in row] for row in csv.reader(fh)]
    assert table2 in [dom.tables["data"][i:i + len(table2)]
                      for i in range(len(dom.tables["data"]))]
    assert len(dom.images) == 6

    shot = tmp_path / "report.png"
    run_chromium(exe, tmp_path, f"--screenshot={shot}", "--window-size=1200,2400",
                 "--hide-scrollbars", url)
    keep = os.environ.get("SEAPILOT_SCREENSHOT_DIR")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        shutil.copy(shot, Path(keep) / "report.png")
    from matplotlib.image import imread

    pixels = imread(shot)[..., :3]
    assert pixels.shape[:2] == (2400, 1200)
    # a rendered page, not a blank one: dark text on white and the coloured difference cells
    assert (pixels.mean(axis=2) < 0.3).mean() > 0.002
    shades = [[0xE6, 0xF4, 0xEA], [0xFF, 0xF8, 0xE1], [0xFD, 0xEC, 0xEA]]
    graded = sum(np.all(np.abs(pixels - np.array(c) / 255) < 0.02, axis=2).sum() for c in shades)
    assert graded > 14 * 500
