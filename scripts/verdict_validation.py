"""The MSS comparison and the stopping figures of docs/verdicts.md.

For each ship ported from MSS: the turning-circle and zig-zag figures MSS's own
``turncircle.m`` and ``zigzag.m`` computed (tests/data/mss/, Euler h = 0.1 s), the same
figures from the verdict's ``manoeuvres.turning_circle`` / ``zigzag`` on MSS's case with
MSS's definitions (RK4 0.1 s), their difference, and the verdict's own figure (the
standard's definitions: from the rudder order, no approach) for the same ship, rudder,
side and speed where the verdict runs that case.  Then the shaft-stopped coasting of the
container ship and the tanker (why their stopping rows are n/a).

Usage::

    python scripts/verdict_validation.py            # about 15 s
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from seapilot.ships.library import ship
from seapilot.ships.plant import container_plant
from seapilot.studies.manoeuvres import simulate_open_loop, turning_circle, zigzag

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "mss"
SHIPS = ("mariner", "container", "tanker")


def case(name):
    entry = ship(name)
    if name == "container":  # exTurnCircle.m / exZigZag.m: 8 m/s, 70 rpm, 80 rpm commanded
        return entry, container_plant(80.0), np.array([8.0, 0, 0, 0, 0, 0, 70 / 60])
    return entry, entry.plant(), None


def comparison() -> None:
    circles = json.loads((DATA / "mss_turncircle.json").read_text())["ships"]
    zigzags = json.loads((DATA / "mss_zigzag.json").read_text())["ships"]
    print("| ship | figure | MSS | seapilot, MSS's case and definitions | difference | "
          "the verdict's (IMO definitions) |\n|---|---|---|---|---|---|")
    for name in SHIPS:
        entry, plant, x0 = case(name)
        ref = circles[name]
        rudder = -35.0 if name == "tanker" else 35.0
        tc = turning_circle(plant, rudder, duration_s=ref["t_final_s"], dt_s=0.1,
                            steering=entry.steering_machine(), approach_s=99.5,
                            initial_state=x0, definition="mss")
        # The verdict's case: nominal speed from the plant's initial state, rudder at 0 s.
        own = None
        if name != "container":
            sm = entry.steering_machine()
            own = turning_circle(entry.plant(), math.copysign(min(35.0, entry.max_rudder_deg),
                                                              rudder),
                                 duration_s=ref["t_final_s"], dt_s=0.1, steering=sm,
                                 length_m=entry.length_m)
        for label, key, value, mine in (
                ("advance at 90 deg, m", "advance_90_m", tc.advance_m,
                 own and own.advance_m),
                ("transfer at 90 deg, m", "transfer_90_m", tc.transfer_m,
                 own and own.transfer_m),
                ("tactical diameter, m", "tactical_diameter_m", tc.tactical_diameter_m,
                 own and own.tactical_diameter_m),
                ("steady turning radius, m", "steady_radius_m", tc.steady_radius_m,
                 own and own.steady_radius_m)):
            verdict = "-" if mine is None else f"{mine:.1f} ({mine / entry.length_m:.3f} L)"
            print(f"| {name} | {label} | {ref[key]:.0f} | {value:.1f} | "
                  f"{100 * (value / ref[key] - 1):+.2f} % | {verdict} |")
        ref = zigzags[name]
        m_rudder, m_heading = abs(ref["manoeuvre_deg"][0]), ref["manoeuvre_deg"][1]
        rudder_deg = min(m_rudder, entry.max_rudder_deg)
        z = zigzag(plant, rudder_deg, m_heading, duration_s=ref["t_final_s"] - 9.5, dt_s=0.1,
                   steering=entry.steering_machine(), approach_s=9.5, first_side=-1.0,
                   initial_state=x0)
        own = None
        if name != "container":  # the verdict runs 20/20 (Mariner) and 10/10 (tanker)
            own = zigzag(entry.plant(), rudder_deg, m_heading,
                         duration_s=ref["t_final_s"], dt_s=0.1,
                         steering=entry.steering_machine(), first_side=-1.0)
        label = f"{m_rudder:g}/{m_heading:g} zig-zag" + (
            f" (rudder {rudder_deg:g})" if rudder_deg < m_rudder else "") + ", starboard first"
        for which, key, value, mine in (
                ("first", "first_overshoot_deg", z.first_overshoot_rad,
                 own and own.first_overshoot_rad),
                ("second", "second_overshoot_deg", z.second_overshoot_rad,
                 own and own.second_overshoot_rad)):
            value = math.degrees(value)
            verdict = "-" if mine is None else f"{math.degrees(mine):.2f}"
            print(f"| {name} | {label}: {which} overshoot, deg | {ref[key]:.2f} | {value:.2f} | "
                  f"{100 * (value / ref[key] - 1):+.2f} % | {verdict} |")


def coasting() -> None:
    print("\nShaft stopped (commanded 0 rpm) from the nominal straight course, calm water, "
          "RK4 1 s:\n\n| ship | after | surge speed, m/s | shaft, rpm | path run, L |\n"
          "|---|---|---|---|---|")
    for name in ("container", "tanker"):
        entry = ship(name)
        plant = entry.plant()
        k = np.array(plant.kernel_parameters, dtype=float)
        k[0] = 0.0
        run = simulate_open_loop(dataclasses.replace(plant, kernel_parameters=k), 0.0, 7200.0,
                                 steering=entry.steering_machine(), dt_s=1.0)
        path = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(run.north_m),
                                                         np.diff(run.east_m)))])
        shaft = run.states[plant.row("shaft_speed_rps")] * 60.0
        for t in (600, 3600, 7200):
            i = int(t)
            print(f"| {name} | {t / 60:g} min | {run.states[0, i]:.2f} | {shaft[i]:.2f} | "
                  f"{path[i] / entry.length_m:.1f} |")
    entry = ship("tanker")
    plant = entry.plant()
    k = np.array(plant.kernel_parameters, dtype=float)
    k[0] = -80.0 / 60.0
    try:
        simulate_open_loop(dataclasses.replace(plant, kernel_parameters=k), 0.0, 600.0,
                           steering=entry.steering_machine(), dt_s=1.0)
    except Exception as exc:  # noqa: BLE001 - the point is that it fails
        print(f"\ntanker, -80 rpm commanded: {exc}")


if __name__ == "__main__":
    import warnings

    from seapilot.sim.engine import PurePythonWarning

    warnings.simplefilter("ignore", PurePythonWarning)
    comparison()
    coasting()
