"""Every figure of docs/ships.md: the ship library against MSS, its design models and gains.

Prints Markdown tables: the MSS-compatible functions against MSS's own values, the design
models, the steady-turn fit, the turning circles and zig-zags of the seapilot plants beside
MSS's turncircle.m and zigzag.m (tests/data/mss/, written by make_reference.py in Octave),
and a 10 deg heading change under each controller with the default gains.

Usage::

    python scripts/ship_validation.py            # about a minute on one core
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from seapilot.control.controllers import CONTROLLERS
from seapilot.control.reference import ReferenceModel
from seapilot.models.vessel import YawModel
from seapilot.ships import mss
from seapilot.ships.kvlcc2 import kvlcc2_derivative, kvlcc2_parameters
from seapilot.ships.library import SHIPS, ship
from seapilot.ships.plant import ShipPlant, container_plant
from seapilot.sim.engine import PurePythonWarning, simulate_batch
from seapilot.studies.manoeuvres import turning_circle, zigzag
from seapilot.studies.shiptrials import zigzag_trial

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "mss"
SHIPS_3 = ("mariner", "container", "tanker")
LIBRARY = (*SHIPS_3, "kvlcc2")
KVLCC2_REF = DATA.parent / "kvlcc2" / "shipmmg_reference.json"


def mss_functions() -> None:
    cases = json.loads((DATA / "mss_ships.json").read_text())["cases"]
    print("| ship | cases | worst relative difference from MSS |\n|---|---|---|")
    for name, rows in cases.items():
        worst = 0.0
        for row in rows:
            args = [row["x"], row["ui"][0] if name == "mariner" else row["ui"]]
            if row.get("U0") is not None:
                args.append(row["U0"])
            xdot, speed = getattr(mss, name)(*args)
            ref = np.asarray(row["xdot"])
            nonzero = ref != 0
            assert np.all(xdot[~nonzero] == 0)
            worst = max(worst, float(np.max(np.abs(xdot[nonzero] / ref[nonzero] - 1))),
                        abs(speed / row["U"] - 1))
        print(f"| {name} | {len(rows)} | {worst:.1e} |")


def design_models() -> None:
    print("\n| ship | K (1/s) | T (s) | T1, T2, T3 (s) | a1 (1/s) | a2 (1/rad) | a3 (1/s^2) "
          "| a4 (1/(kg m^2)) | steady-turn fit: worst error of r_ss |\n"
          "|---|---|---|---|---|---|---|---|---|")
    for name, entry in SHIPS.items():
        d = entry.design()
        c = d.coefficients
        worst = 0.0
        for delta, r_ship in zip(d.turn_rudder_rad, d.turn_rate_rad_s, strict=True):
            side = math.copysign(1.0, r_ship)
            roots = np.roots([c.a2 * side, c.a1, c.a3 * delta])
            r_model = roots[np.isreal(roots) & (np.sign(roots.real) == side)].real[0]
            worst = max(worst, abs(r_model / r_ship - 1))
        times = ", ".join("-" if math.isnan(t) else f"{t:.4g}" for t in (d.T1_s, d.T2_s, d.T3_s))
        print(f"| {name} | {d.K_per_s:.4g} | {d.T_s:.4g} | {times} | {c.a1:.4g} | {c.a2:.4g} "
              f"| {c.a3:.4g} | {c.a4:.4g} | {100 * worst:.1f} % |")
    c = YawModel().coefficients
    print(f"\nThe paper's eq. (6) coefficients of the naval vessel (what its plants design on): "
          f"a1 {c.a1:.4g}, a2 {c.a2:.4g}, a3 {c.a3:.4g}, a4 {c.a4:.4g}; Nomoto T "
          f"{-1 / c.a1:.4g} s, K {-c.a3 / c.a1:.4g} 1/s.")
    print("\n| ship | SMC | ASMC | SMC+NDO | PID |\n|---|---|---|---|---|")
    for name in LIBRARY:
        g = ship(name).default_gains()

        def fmt(d):
            return ", ".join(f"{k} {v:.4g}" for k, v in d.items())

        print(f"| {name} | {fmt(g['smc'])} | {fmt(g['asmc'])} | {fmt(g['smc_ndo'])} "
              f"| {fmt(g['pid'])} |")


def trials() -> None:
    circles = json.loads((DATA / "mss_turncircle.json").read_text())["ships"]
    zigzags = json.loads((DATA / "mss_zigzag.json").read_text())["ships"]
    keys = ("advance_90_m", "transfer_90_m", "tactical_diameter_m", "max_advance_m",
            "max_transfer_m", "steady_radius_m")
    print("\nTurning circles (MSS command -35 deg: the Mariner's rudder 35 deg, the container "
          "ship's and the tanker's limited to 10 deg), seapilot RK4 dt 0.1 s with MSS's "
          "definitions / MSS Euler h 0.1 s, m:")
    print("\n| ship | " + " | ".join(keys) + " |\n|---|" + "---|" * len(keys))
    for name in SHIPS_3:
        entry, ref = ship(name), circles[name]
        plant, x0 = entry.plant(), None
        if name == "container":
            plant, x0 = container_plant(80.0), np.array([8.0, 0, 0, 0, 0, 0, 70 / 60])
        rudder = {"mariner": 35.0, "container": 35.0, "tanker": -35.0}[name]
        # MSS's rudder is on from t = 99.5 s (round(t) >= 100); MSS's definitions.
        tc = turning_circle(plant, rudder, duration_s=ref["t_final_s"], dt_s=0.1,
                            steering=entry.steering_machine(), approach_s=99.5,
                            initial_state=x0, definition="mss")
        values = {"advance_90_m": tc.advance_m, "transfer_90_m": tc.transfer_m,
                  "tactical_diameter_m": tc.tactical_diameter_m,
                  "max_advance_m": tc.max_advance_m, "max_transfer_m": tc.max_transfer_m,
                  "steady_radius_m": tc.steady_radius_m}
        cells = [f"{values[k]:.1f} / {ref[k]:.0f}" for k in keys]
        print(f"| {name} | " + " | ".join(cells) + " |")
        lpp = entry.length_m
        print("|  (in L) | " + " | ".join(f"{values[k] / lpp:.2f}" for k in keys) + " |")
    print("\nZig-zags (MSS's exZigZag.m cases; tanker 10/10), seapilot RK4 dt 0.1 s / MSS:")
    print("\n| ship | manoeuvre | first overshoot (deg) | second overshoot (deg) | "
          "reversals (s) |\n|---|---|---|---|---|")
    for name in SHIPS_3:
        entry, ref = ship(name), zigzags[name]
        plant, x0 = entry.plant(), None
        if name == "container":
            plant, x0 = container_plant(80.0), np.array([8.0, 0, 0, 0, 0, 0, 70 / 60])
        rudder = min(abs(ref["manoeuvre_deg"][0]), entry.max_rudder_deg)
        heading = ref["manoeuvre_deg"][1]
        z = zigzag(plant, rudder, heading, duration_s=ref["t_final_s"] - 9.5, dt_s=0.1,
                   steering=entry.steering_machine(), approach_s=9.5, first_side=-1.0,
                   initial_state=x0)
        rev = ", ".join(f"{9.5 + a:.1f}/{b:.1f}" for a, b in zip(z.reversal_times_s[:3],
                                                           ref["reversal_times_s"], strict=True))
        label = f"{abs(ref['manoeuvre_deg'][0]):g}/{heading:g}"
        if rudder < abs(ref["manoeuvre_deg"][0]):
            label += f" (rudder limited to {rudder:g})"
        print(f"| {name} | {label} | {math.degrees(z.first_overshoot_rad):.2f} / "
              f"{ref['first_overshoot_deg']:.2f} | {math.degrees(z.second_overshoot_rad):.2f} / "
              f"{ref['second_overshoot_deg']:.2f} | {rev} |")


def kvlcc2() -> None:
    """KVLCC2 beside shipmmg (scripts/kvlcc2_shipmmg.py wrote the reference)."""
    ref = json.loads(KVLCC2_REF.read_text())
    entry = ship("kvlcc2")
    std = entry.plant()
    p = kvlcc2_parameters(ref["propeller_rps"], wake_model=1, drift_point_m=11.2)
    variant = ShipPlant("kvlcc2", kvlcc2_derivative, p, std.state_names, std.equilibrium,
                        std.signals)
    print(f"\nKVLCC2, 15.5 kn ({ref['speed_m_s']:.3f} m/s), n_P {ref['propeller_rps']:.4f} "
          f"rev/s, rudder 2.34 deg/s; seapilot RK4 dt 0.1 s, servo 1 s:")
    print("\n| model | advance 90 deg (m) | transfer 90 deg (m) | tactical diameter (m) "
          "| 10/10 first overshoot (deg) | second overshoot (deg) | reversals (s) |\n"
          "|---|---|---|---|---|---|---|")
    steering = entry.steering_machine()
    for label, plant in (("seapilot, the paper's equations", std),
                         ("seapilot, shipmmg's equations", variant)):
        # shipmmg's figures: from rudder execute, crossings interpolated (the IMO definition)
        tc = turning_circle(plant, -35.0, duration_s=1510.0, dt_s=0.1, steering=steering,
                            approach_s=10.0, definition="imo")
        z = zigzag_trial(plant, steering, math.radians(10.0), math.radians(10.0), 600.0,
                         dt_s=0.1, first_side=-1.0)
        rev = ", ".join(f"{t:.1f}" for t in z.reversal_times_s[:3])
        print(f"| {label} | {tc.advance_m:.1f} ({tc.advance_m / 320:.2f} L) "
              f"| {tc.transfer_m:.1f} | {tc.tactical_diameter_m:.1f} "
              f"({tc.tactical_diameter_m / 320:.2f} L) | {math.degrees(z.first_overshoot_rad):.2f} "
              f"| {math.degrees(z.second_overshoot_rad):.2f} | {rev} |")
    t, z = ref["turning_35"], ref["zigzag_10_10"]
    own = ref["zigzag_10_10_zigzag_test_mmg_3dof_default_tolerance"]
    for label, zz in (("shipmmg 0.0.11, rtol 1e-8", z),
                      ("shipmmg's zigzag_test_mmg_3dof (rtol 1e-3)", own)):
        rev = ", ".join(f"{v:.1f}" for v in zz["reversal_times_s"])
        print(f"| {label} | {t['advance_90_m']:.1f} | {t['transfer_90_m']:.1f} "
              f"| {t['tactical_diameter_m']:.1f} | {zz['first_overshoot_deg']:.2f} "
              f"| {zz['second_overshoot_deg']:.2f} | {rev} |")


def closed_loops() -> None:
    print("\n10 deg heading change (reference model: w_b, damping 1, 0.5 deg/s, 0.05 deg/s^2), "
          "calm water, default gains, RK4 dt 0.5 s: heading error at the end (deg) and "
          "largest rudder (deg):")
    print("\n| ship | run (s) | " + " | ".join(CONTROLLERS) + " |\n|---|---|"
          + "---|" * len(CONTROLLERS))
    for name in LIBRARY:
        entry = ship(name)
        plant, steering = entry.plant(), entry.steering_machine()
        design, gains = entry.coefficients(), entry.default_gains()
        dt, n = 0.5, {"tanker": 1800, "kvlcc2": 2400}.get(name, 1200)
        ref = ReferenceModel(entry.heading_bandwidth_rad_s, 1.0, math.radians(0.5),
                             math.radians(0.05)).generate([math.radians(10.0)], [10.0], dt, n)
        cells = []
        for cname, cls in CONTROLLERS.items():
            kw = {"design": design, **gains[cname]}
            if "rudder_limit_rad" in cls.__dataclass_fields__:
                kw["rudder_limit_rad"] = math.radians(entry.max_rudder_deg)
            b = simulate_batch(plant, steering, cls(**kw), np.zeros((1, 2 * n + 1)), dt, n,
                               reference=ref)
            cells.append(f"{math.degrees(b.yaw_rad[0, -1]) - 10.0:+.3f}, "
                         f"{np.max(np.abs(np.degrees(b.rudder_rad))):.1f}")
        print(f"| {name} | {n * dt:.0f} | " + " | ".join(cells) + " |")


def main() -> None:
    warnings.simplefilter("ignore", PurePythonWarning)
    mss_functions()
    design_models()
    trials()
    kvlcc2()
    closed_loops()


if __name__ == "__main__":
    main()
