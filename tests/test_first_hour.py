"""Rough edges a new user meets in the first hour (issue 24, item 5): each holds here."""

import argparse
import re
import sys

import pytest

from seapilot.cli import main
from seapilot.cli.commands import build_parser
from seapilot.cli.verdict import THRESHOLD_NUMBERS, parse_thresholds
from seapilot.errors import ConfigError


def _one_error(status, err, *words):
    lines = err.strip().splitlines()
    assert status == 2 and len(lines) == 1 and lines[0].startswith("seapilot: error: "), err
    for word in words:
        assert word in lines[0], err


def _subparsers(parser):
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return {name: p for a in actions for name, p in a.choices.items()}


def test_no_parser_accepts_an_abbreviated_option():
    parser = build_parser()
    parsers = {"seapilot": parser, **_subparsers(parser)}
    assert len(parsers) > 10
    assert not [name for name, p in parsers.items() if p.allow_abbrev], "prefix matching on"


@pytest.mark.parametrize("command", [["run", "liu2019"], ["reproduce"]])
def test_seed_is_refused_not_read_as_seeds(command, tmp_path, capsys):
    status = main([*command, "--seed", "3", "--out", str(tmp_path / "o")])
    _one_error(status, capsys.readouterr().err, "--seed 3")
    assert not (tmp_path / "o").exists()


def test_scenariodoc_parser_refuses_abbreviations(capsys):
    from seapilot.cli.scenariodoc import build_parser as doc_parser

    with pytest.raises(SystemExit):
        doc_parser().parse_args(["--overw"])
    assert "unrecognized arguments: --overw" in capsys.readouterr().err


def _help(command):
    parser = _subparsers(build_parser())[command]
    return " ".join(parser.format_help().split())


def test_verdict_help_says_what_policy_does_once():
    text = _help("verdict")
    policy = text[text.index("--policy MODULE:NAME "):]
    policy = policy[:policy.index("--strict")]
    assert "instead of a controller's" in policy
    assert "also" not in policy.split()


def test_every_threshold_the_verdict_accepts_is_in_its_help():
    text = _help("verdict")
    for name in (*THRESHOLD_NUMBERS, "method"):
        assert re.search(rf"\b{name}\b", text), name
        assert parse_thresholds([f"{name}=0.9" if name != "method" else "method=wilson"])
    assert parse_thresholds(["confidence=0.9"]).confidence == 0.9
    with pytest.raises(ConfigError, match="confidence"):
        parse_thresholds(["nonsense=1"])


def test_install_hints_name_the_clone_not_an_index(monkeypatch):
    """seapilot is not on a package index: the hints say ``pip install ".[extra]"``."""
    import importlib.util

    from seapilot.sea import hydro

    assert 'pip install ".[bem]"' in hydro.BEM_HINT
    # seapilot.envs' first lines run afresh (not registered) without gymnasium
    spec = importlib.util.find_spec("seapilot.envs")
    fresh = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # import gymnasium -> ImportError
    with pytest.raises(ImportError, match=re.escape('pip install ".[gym]"')):
        spec.loader.exec_module(fresh)


def test_ships_design_prints_what_is_known_and_names_the_rest():
    from seapilot.cli.ships import ships_table

    text = ships_table(design=True)
    assert "nan" not in text and " - m" not in text
    blocks = {b.split(":")[0]: b for b in re.split(r"\n(?=\S)", text)}
    assert "kvlcc2" in blocks
    assert "(B, T not given by the source)" in blocks["mariner"]
    assert "L 160.93 m" in blocks["mariner"]
    assert "first order: no T1, T2, T3" in blocks["naval_vessel"]
    assert "T1 11.71, T2 2.553, T3 3.741 s" in blocks["naval_vessel_4dof"]


def test_table2_prints_the_papers_values_in_fixed_formats(tmp_path, capsys):
    assert main(["reproduce", "--seeds", "1", "--duration", "5", "--no-figures",
                 "--no-report", "--out", str(tmp_path / "o")]) == 0
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()
            if line.split() and line.split()[0].endswith(("_deg", "_deg_s", "_Nm"))}
    assert rows["yaw_deg"][2::3] == ["0.44", "0.60", "0.64"]  # the paper's, as it prints them
    assert re.fullmatch(r"\d+\.\d{3}", rows["yaw_deg"][1])
    assert rows["wave_moment_Nm"][2] == "7.1331e+05" and rows["ndo_estimate_Nm"][2] == "6.9997e+05"


def test_sources_cite_nothing_outside_the_repository():
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "src" / "seapilot"
    cited = [f"{p.relative_to(src)}" for p in src.rglob("*.py")
             if re.search(r"/work/|/home/|/shared/", p.read_text())]
    assert not cited


def test_a_course_change_run_can_be_shortened(tmp_path, capsys):
    """--duration before a later change drops that change with one note; the file's own
    changes must still lie within its own duration."""
    from seapilot.errors import SeapilotWarning
    from seapilot.io.scenario import load_scenario

    base = load_scenario("course_change")
    assert base.reference.change_times_s == (10.0, 130.0, 250.0)
    with pytest.warns(SeapilotWarning, match=r"ordered at 130, 250 s .* dropped"):
        short = base.with_overrides(simulation={"duration_s": 130.0})
    assert short.reference.change_times_s == (10.0,)
    assert short.reference.heading_changes_deg == base.reference.heading_changes_deg[:1]
    with pytest.raises(ConfigError, match=r"reference.change_times_s: must lie in \[0, "):
        base.with_overrides(simulation={"duration_s": 130.0},
                            reference={"change_times_s": [10.0, 130.0, 250.0]})
    status = main(["run", "course_change", "--duration", "40", "--seeds", "1", "--no-figures",
                   "--no-report", "--out", str(tmp_path / "o")])
    out, err = capsys.readouterr()
    assert status == 0, err
    # Besides what the kernel cache's state says (compiling, or the numpy path while cold):
    lines = [line for line in err.splitlines()
             if "compil" not in line and "not cached yet" not in line]
    assert lines == ["seapilot: note: simulation.duration_s = 40 s: the heading changes "
                     "ordered at 130, 250 s lie at or after the end and are dropped"]
    assert load_scenario(tmp_path / "o" / "scenario.toml").reference.change_times_s == (10.0,)


def test_campaigns_page_gives_the_real_unknown_axis_message_and_every_axis(tmp_path, capsys):
    from pathlib import Path

    from seapilot.studies.campaign import SEA_AXES

    page = (Path(__file__).resolve().parents[1] / "docs" / "campaigns.md").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text('[sweep]\nbase = "liu2019"\n[axes]\nwind_kn = [1.0]\n')
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    message = capsys.readouterr().err.strip()
    assert message.startswith("seapilot: error: axes.wind_kn: unknown axis")
    assert message in page
    table = page[page.index("| axis | what it sets |"):]
    table = table[:table.index("\n\n")]
    for axis in (*SEA_AXES, "controller", "seeds"):
        assert f"`{axis}`" in table, axis
    row = next(line for line in table.splitlines() if line.startswith("| `controller` |"))
    from seapilot.control.controllers import CONTROLLERS
    for name in CONTROLLERS:
        assert f"`{name}`" in row, name


def test_own_hull_page_shows_the_table_header_seapilot_writes():
    """docs/own-hull.md pastes `seapilot hydro`'s output: its header lines are the code's."""
    from pathlib import Path

    import numpy as np

    from seapilot.sea import hydro

    page = (Path(__file__).resolve().parents[1] / "docs" / "own-hull.md").read_text()
    total = np.ones((len(hydro.TABLE_DOFS), 2, 2), complex)
    raos = hydro.ExcitationRaos(np.array([0.5, 1.0]), np.array([0.0, 180.0]),
                                hydro.TABLE_DOFS, total, 0.5 * total, {"solver": "synthetic"})
    header = [line for line in hydro.rao_table_text(raos, "x").splitlines()
              if line.startswith("# ") and "x" != line[2:]]
    assert len(header) >= 4
    for line in header[1:]:
        if not line.startswith(("# solver:", "# panels:")):
            assert line in page, line
    assert "total excitation RAOs at 0 kn, per metre of wave amplitude:" in page
