"""Reference values of MSS's ship models, computed by MSS itself in GNU Octave.

Draws 20 random states and inputs per ship (fixed seed, ranges below: they cover the
rudder, rate, shaft and shallow-water branches of each model), runs the unchanged MSS
functions ``mariner.m``, ``container.m`` and ``tanker.m`` in Octave and writes the inputs
and outputs to ``mss_ships.json`` beside this file.  It also runs MSS's unchanged
``LIBRARY/maneuvering/turncircle.m`` on each ship (the cases of ``mssExamples/
exTurnCircle.m``, and the tanker from its 80 rpm equilibrium) and writes the figures it
prints to ``mss_turncircle.json`` (turncircle.m then fails to plot without a graphics
toolkit; the figures are printed before), and ``zigzag.m`` (the cases of
``mssExamples/exZigZag.m``, and a 10/10 of the tanker) with its plotting calls replaced by
no-ops on the path (the simulation itself unchanged), writing the overshoots, computed
here from the heading series it returns with its own reversal logic, to
``mss_zigzag.json``.  CI does not run Octave: the tests read the committed JSON.

Usage (from the repository root, with Octave installed and an MSS checkout)::

    git clone https://github.com/cybergalactic/MSS /tmp/MSS   # or any checkout
    python tests/data/mss/make_reference.py --mss /tmp/MSS
"""

from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
N_CASES = 20
PI = np.pi

# Ranges of each state and input entry (low, high), MSS's order and units.
RANGES = {
    "mariner": {
        "x": [(-2.0, 1.0), (-1.0, 1.0), (-0.02, 0.02), (-1e3, 1e3), (-1e3, 1e3), (-PI, PI),
              (-0.7, 0.7)],
        "ui": [(-1.0, 1.0)],
        "U0": (5.0, 9.0),
    },
    "container": {
        "x": [(4.0, 9.0), (-1.0, 1.0), (-0.02, 0.02), (-1e3, 1e3), (-1e3, 1e3), (-PI, PI),
              (-0.05, 0.05), (-0.2, 0.2), (-0.25, 0.25), (10.0, 170.0)],
        "ui": [(-0.3, 0.3), (20.0, 200.0)],
    },
    "tanker": {
        "x": [(3.0, 9.0), (-1.0, 1.0), (-0.01, 0.01), (-1e3, 1e3), (-1e3, 1e3), (-PI, PI),
              (-0.25, 0.25), (20.0, 90.0)],
        "ui": [(-0.3, 0.3), (20.0, 100.0), (19.0, 200.0)],
    },
}


def draw(rng: np.random.Generator, ranges) -> list[float]:
    return [float(rng.uniform(lo, hi)) for lo, hi in ranges]


def cases() -> dict:
    rng = np.random.default_rng(20261215)
    out = {}
    for ship, spec in RANGES.items():
        rows = []
        for i in range(N_CASES):
            row = {"x": draw(rng, spec["x"]), "ui": draw(rng, spec["ui"])}
            if ship == "mariner":
                # Half at MSS's default U0 (called with two arguments), half at another.
                row["U0"] = None if i % 2 == 0 else float(rng.uniform(*spec["U0"]))
            rows.append(row)
        out[ship] = rows
    return out


def octave_script(data: dict, models: Path, result: Path) -> str:
    def vec(v):
        return "[" + " ".join(f"{a:.17g}" for a in v) + "]'"

    lines = [f"addpath('{models}');", f"fid = fopen('{result}', 'w');"]
    for ship, rows in data.items():
        for row in rows:
            args = f"{vec(row['x'])}, {vec(row['ui'])}"
            if row.get("U0") is not None:
                args += f", {row['U0']:.17g}"
            lines.append(f"[xd, U] = {ship}({args});")
            lines.append("fprintf(fid, '%.17g ', [xd; U]); fprintf(fid, '\\n');")
    lines.append("fclose(fid);")
    return "\n".join(lines) + "\n"


TURNCIRCLE_CASES = {
    # ship: (x0, ui, t_final, t_rudderexecute, h); the MSS command -35 deg is limited to
    # 10 deg inside container.m and tanker.m.
    "mariner": ([0.0] * 7, [-35.0 * PI / 180], 700.0, 100.0, 0.1),
    "container": ([8.0, 0, 0, 0, 0, 0, 0, 0, 0, 70.0], [-35.0 * PI / 180, 80.0], 700.0, 100.0,
                  0.1),
    "tanker": ([8.22574901352701, 0, 0, 0, 0, 0, 0, 80.0], [-35.0 * PI / 180, 80.0, 1e6],
               1500.0, 100.0, 0.1),
}
TURNCIRCLE_LABELS = {
    "Rudder execute (x-coordinate)": "rudder_execute_x_m",
    "Steady turning radius": "steady_radius_m",
    "Maximum transfer": "max_transfer_m",
    "Maximum advance": "max_advance_m",
    "Transfer at 90 (deg) heading": "transfer_90_m",
    "Advance at 90 (deg) heading": "advance_90_m",
    "Tactical diameter at 180 (deg) heading": "tactical_diameter_m",
}


def turncircle_reference(mss: Path) -> dict:
    def vec(v):
        return "[" + " ".join(f"{a:.17g}" for a in v) + "]'"

    lines = ["set(0, 'defaultfigurevisible', 'off');",
             f"addpath(genpath('{(mss / 'CRAFT').resolve()}'));",
             f"addpath(genpath('{(mss / 'LIBRARY').resolve()}'));"]
    for ship, (x0, ui, t_final, t_exec, h) in TURNCIRCLE_CASES.items():
        lines.append(f"disp('SHIP {ship}');")
        lines.append(f"try, turncircle('{ship}', {vec(x0)}, {vec(ui)}, {t_final}, {t_exec}, "
                     f"{h}); catch, end")
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "turncircle_reference.m"
        script.write_text("\n".join(lines) + "\n")
        out = subprocess.run(["octave", "--no-gui", "--quiet", "--norc", str(script)],
                             capture_output=True, text=True, check=True).stdout
    result, ship = {}, None
    for line in out.splitlines():
        if line.startswith("SHIP "):
            ship = line.split()[1]
            x0, ui, t_final, t_exec, h = TURNCIRCLE_CASES[ship]
            result[ship] = {"x0": x0, "ui": ui, "t_final_s": t_final,
                            "t_rudderexecute_s": t_exec, "h_s": h}
        elif ":" in line and ship is not None:
            label, value = (part.strip() for part in line.rsplit(":", 1))
            if label in TURNCIRCLE_LABELS:
                result[ship][TURNCIRCLE_LABELS[label]] = float(value.split()[0])
    return result


ZIGZAG_CASES = {
    # ship: (x0, ui, t_final, t_rudderexecute, h, [rudder_deg, heading_deg])
    "mariner": ([0.0] * 7, [0.0], 600.0, 10.0, 0.1, [20.0, 20.0]),
    "container": ([8.0, 0, 0, 0, 0, 0, 0, 0, 0, 70.0], [0.0, 80.0], 600.0, 10.0, 0.1,
                  [20.0, 10.0]),
    # zigzag.m puts the rudder to +rudder first and expects the heading to grow; tanker.m's
    # rudder turns the other way, so its 10/10 is run as rudder -10 (else it never reverses).
    "tanker": ([8.22574901352701, 0, 0, 0, 0, 0, 0, 80.0], [0.0, 80.0, 1e6], 1500.0, 10.0, 0.1,
               [-10.0, 10.0]),
}
NO_GRAPHICS = ("figure", "plot", "grid", "axis", "xlabel", "ylabel", "title", "set", "findall",
               "subplot", "legend", "hold")


def zigzag_overshoots(time_s, psi_deg, r_deg_s, t_exec: float, manoeuvre) -> dict:
    """Reversals by zigzag.m's own rule on its samples, then the two overshoots (deg)."""
    m1, m2 = manoeuvre
    command, flips = 0.0, []
    for i, t in enumerate(time_s):
        before = command
        if round(t) == t_exec:
            command = m1
        if round(t) > t_exec:
            if psi_deg[i] >= m2 and r_deg_s[i] > 0:
                command = -m1
            elif psi_deg[i] <= -m2 and r_deg_s[i] < 0:
                command = m1
        if before != 0 and command != before:
            flips.append(i)
    psi = np.asarray(psi_deg)
    side = np.sign(psi[flips[0]])
    return {"first_overshoot_deg": float(np.max(side * psi[flips[0]:flips[1]]) - m2),
            "second_overshoot_deg": float(np.max(-side * psi[flips[1]:flips[2]]) - m2),
            "reversal_times_s": [float(time_s[i]) for i in flips[:3]]}


def zigzag_reference(mss: Path) -> dict:
    def vec(v):
        return "[" + " ".join(f"{a:.17g}" for a in v) + "]'"

    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        stubs = Path(tmp) / "nographics"
        stubs.mkdir()
        for name in NO_GRAPHICS:
            (stubs / f"{name}.m").write_text(f"function varargout = {name}(varargin)\n"
                                             "varargout = cell(1, nargout);\nend\n")
        lines = [f"addpath(genpath('{(mss / 'CRAFT').resolve()}'));",
                 f"addpath(genpath('{(mss / 'LIBRARY').resolve()}'));",
                 f"addpath('{stubs}');"]
        for ship, (x0, ui, t_final, t_exec, h, man) in ZIGZAG_CASES.items():
            out = Path(tmp) / f"{ship}.txt"
            lines.append(f"[t,u,v,r,x,y,psi,U] = zigzag('{ship}', {vec(x0)}, {vec(ui)}, "
                         f"{t_final}, {t_exec}, {h}, {vec(man)});")
            lines.append(f"dlmwrite('{out}', [t psi r], 'precision', '%.17g');")
        script = Path(tmp) / "zigzag_reference.m"
        script.write_text("\n".join(lines) + "\n")
        subprocess.run(["octave", "--no-gui", "--quiet", "--norc", str(script)],
                       capture_output=True, text=True, check=True)
        for ship, (x0, ui, t_final, t_exec, h, man) in ZIGZAG_CASES.items():
            data = np.loadtxt(Path(tmp) / f"{ship}.txt", delimiter=",")
            result[ship] = {"x0": x0, "ui": ui, "t_final_s": t_final,
                            "t_rudderexecute_s": t_exec, "h_s": h, "manoeuvre_deg": man,
                            **zigzag_overshoots(data[:, 0], data[:, 1], data[:, 2], t_exec,
                                                man)}
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mss", type=Path, required=True, help="MSS checkout (work tree)")
    parser.add_argument("--mss-commit", default=None,
                        help="MSS commit of the checkout (default: git rev-parse HEAD)")
    args = parser.parse_args()
    models = (args.mss / "CRAFT" / "SHIP" / "models").resolve()
    data = cases()
    with tempfile.TemporaryDirectory() as tmp:
        script, result = Path(tmp) / "reference.m", Path(tmp) / "result.txt"
        script.write_text(octave_script(data, models, result))
        subprocess.run(["octave", "--no-gui", "--quiet", "--norc", str(script)], check=True)
        values = [list(map(float, line.split())) for line in result.read_text().splitlines()]
    version = subprocess.run(["octave", "--version"], capture_output=True, text=True,
                             check=True).stdout.splitlines()[0]
    commit = args.mss_commit or subprocess.run(
        ["git", "-C", str(args.mss), "rev-parse", "HEAD"], capture_output=True,
        text=True).stdout.strip() or "unknown"
    k = 0
    for rows in data.values():
        for row in rows:
            row["xdot"], row["U"] = values[k][:-1], values[k][-1]
            k += 1
    payload = {"source": "MSS (github.com/cybergalactic/MSS) CRAFT/SHIP/models, run unchanged",
               "mss_commit": commit, "octave": version,
               "command": "python tests/data/mss/make_reference.py --mss <MSS checkout>",
               "cases": data}
    (HERE / "mss_ships.json").write_text(json.dumps(payload, indent=1) + "\n")
    print(f"wrote {k} cases to {HERE / 'mss_ships.json'}")
    circles = turncircle_reference(args.mss)
    (HERE / "mss_turncircle.json").write_text(json.dumps(
        {"source": "MSS LIBRARY/maneuvering/turncircle.m, run unchanged (Euler, h = 0.1 s); "
                   "the figures it prints, rounded to 1 m",
         "mss_commit": commit, "octave": version, "command": payload["command"],
         "ships": circles}, indent=1) + "\n")
    print(f"wrote {len(circles)} turning circles to {HERE / 'mss_turncircle.json'}")
    zigzags = zigzag_reference(args.mss)
    (HERE / "mss_zigzag.json").write_text(json.dumps(
        {"source": "MSS LIBRARY/maneuvering/zigzag.m, simulation unchanged (Euler, h = 0.1 s; "
                   "its plotting calls replaced by no-ops); overshoots computed from its "
                   "heading series with its own reversal rule",
         "mss_commit": commit, "octave": version, "command": payload["command"],
         "ships": zigzags}, indent=1) + "\n")
    print(f"wrote {len(zigzags)} zig-zags to {HERE / 'mss_zigzag.json'}")


if __name__ == "__main__":
    main()
