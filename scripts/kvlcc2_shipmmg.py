"""KVLCC2 reference values from the open-source ``shipmmg`` package (PyPI, MIT licence).

Runs ``shipmmg.mmg_3dof`` (0.0.11) with the KVLCC2 coefficients of Yasukawa & Yoshimura
(2015) Tables 1-3 at full scale (L = 320 m, the same numbers as seapilot's
``seapilot.ships.kvlcc2``), on the manoeuvres of docs/ships.md:

* a 35 deg turning circle to starboard from 15.5 kn, the rudder at 2.34 deg/s;
* a 10/10 zig-zag, first rudder to starboard, the same rudder rate.

and writes the advance and transfer at 90 deg, the tactical diameter, the overshoots and
the reversal times to ``tests/data/kvlcc2/shipmmg_reference.json`` (the test reads that
file, so CI does not need shipmmg).  The propeller revolutions are the ones that hold 15.5
kn straight ahead (``kvlcc2_propeller_speed_for``: at zero drift both wake models give
``w_P0``).

Two details of shipmmg 0.0.11 differ from the paper, and seapilot's kernel can reproduce
both (``wake_model = 1``, ``drift_point_m = x_G``) so that the two codes are compared on
the same equations (docs/ships.md "KVLCC2"): its wake is ``w_P0 exp(-4 beta_P^2)``, not the
standard's ``C_1, C_2`` form, and it takes ``U`` and ``beta`` from ``v - x_G r`` while its
motion equations and ``v'`` use the midship ``v``.  (Its docstring example also gives the
mass in tonnes, ``m = 3.27 * 1.025``, beside added masses in kg; here every mass is in kg.)

Usage::

    pip install shipmmg==0.0.11
    python scripts/kvlcc2_shipmmg.py          # about 20 s
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from seapilot.ships.kvlcc2 import KVLCC2_SERVICE_SPEED_M_S, kvlcc2_parameters
from seapilot.ships.plant import kvlcc2_propeller_speed_for

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "kvlcc2" / "shipmmg_reference.json"
RATE_RAD_S = math.radians(2.34)
DT_S = 0.1


def shipmmg_params():
    """shipmmg's two parameter sets, filled from seapilot's KVLCC2 parameter array."""
    from shipmmg.mmg_3dof import Mmg3DofBasicParams, Mmg3DofManeuveringParams

    from seapilot.ships.kvlcc2 import KVLCC2_PARAMETER_NAMES

    k = dict(zip(KVLCC2_PARAMETER_NAMES, kvlcc2_parameters(1.0).tolist(), strict=True))
    L, d, rho, m = k["L_m"], k["d_m"], k["rho_kg_m3"], k["mass_kg"]
    q = 0.5 * rho * L * L * d
    basic = Mmg3DofBasicParams(
        L_pp=L, B=58.0, d=d, x_G=k["xG_L"] * L, D_p=k["DP_m"], m=m,
        I_zG=m * (k["kzz_L"] * L) ** 2, A_R=k["AR_m2"], η=k["DP_m"] / k["HR_m"],
        m_x=k["mx"] * q, m_y=k["my"] * q, J_z=k["Jz"] * q * L * L, f_α=k["f_alpha"],
        ϵ=k["epsilon"], t_R=k["tR"], x_R=k["xR_L"] * L, a_H=k["aH"], x_H=k["xH_L"] * L,
        γ_R_minus=k["gammaR_minus"], γ_R_plus=k["gammaR_plus"], l_R=k["lR_L"],
        κ=k["kappa"], t_P=k["tP"], w_P0=k["wP0"], x_P=k["xP_L"])
    names = ("X_vv", "X_vr", "X_rr", "X_vvvv", "Y_v", "Y_r", "Y_vvv", "Y_vvr", "Y_vrr",
             "Y_rrr", "N_v", "N_r", "N_vvv", "N_vvr", "N_vrr", "N_rrr")
    manoeuvring = Mmg3DofManeuveringParams(
        k_0=k["k0"], k_1=k["k1"], k_2=k["k2"], R_0_dash=k["R0"],
        **{f"{n}_dash": k[n.replace("_", "")] for n in names})
    return basic, manoeuvring


def turning_figures(t, x, y, psi) -> dict:
    """Advance, transfer at 90 deg and tactical diameter (m) of a starboard turn from t=0."""
    def at(level, values):
        i = int(np.flatnonzero(psi >= level)[0])
        f = (level - psi[i - 1]) / (psi[i] - psi[i - 1])
        return float(values[i - 1] + f * (values[i] - values[i - 1]))
    return {"advance_90_m": at(math.pi / 2, x), "transfer_90_m": at(math.pi / 2, y),
            "tactical_diameter_m": at(math.pi, y)}


def zigzag_figures(t, delta, psi, heading_rad) -> dict:
    """First and second overshoot (deg) and reversal times (s) of a zig-zag from t=0."""
    # A reversal: the rudder starts moving the other way than it last moved.
    moves = np.sign(np.round(np.diff(delta), 12))
    flips, last = [], 0.0
    for i, s in enumerate(moves):
        if s != 0.0:
            if last != 0.0 and s != last:
                flips.append(i)
            last = s
    flips = flips[:3]
    over1 = float(np.max(psi[flips[0]:flips[1]]) - heading_rad)
    over2 = float(-np.min(psi[flips[1]:flips[2]]) - heading_rad)
    return {"first_overshoot_deg": math.degrees(over1),
            "second_overshoot_deg": math.degrees(over2),
            "reversal_times_s": [float(t[i]) for i in flips]}


def zigzag(basic, manoeuvring, u0, n, rudder_rad, heading_rad, stages=3) -> dict:
    """A zig-zag on shipmmg's ``simulate_mmg_3dof`` at rtol 1e-8, first rudder to starboard.

    Each stage ramps the rudder at 2.34 deg/s to the next side and ends (a terminal
    event) where the heading crosses the order on that side; the next stage starts from
    that state.
    """
    from shipmmg.mmg_3dof import simulate_mmg_3dof

    state = [u0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # u, v, r, x, y, psi, delta
    t0, side, times, psis = 0.0, 1.0, [], []
    for _ in range(stages + 1):
        t = np.arange(t0, t0 + 600.0, DT_S / 10)
        target = side * rudder_rad
        delta = np.clip(state[6] + side * RATE_RAD_S * (t - t0), -rudder_rad, rudder_rad)
        delta = np.minimum(delta, target) if side > 0 else np.maximum(delta, target)

        def reached(_, X, order=side * heading_rad, s=side):
            return s * (X[5] - order)
        reached.terminal, reached.direction = True, 1.0
        sol = simulate_mmg_3dof(basic, manoeuvring, t, delta, np.full(t.size, n),
                                u0=state[0], v0=state[1], r0=state[2], x0=state[3],
                                y0=state[4], ψ0=state[5], events=reached, rtol=1e-8,
                                atol=1e-10)
        ts = np.arange(t0, sol.t[-1], DT_S / 10)
        psis.append((side, sol.sol(ts)[5]))
        if not sol.t_events[0].size:
            break
        t0 = float(sol.t_events[0][0])
        times.append(t0)
        state = list(sol.y_events[0][0][:7])
        side = -side
    over1 = float(np.max(psis[1][1]) - heading_rad)
    over2 = float(-np.min(psis[2][1]) - heading_rad)
    return {"first_overshoot_deg": math.degrees(over1),
            "second_overshoot_deg": math.degrees(over2), "reversal_times_s": times[:3]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    from importlib.metadata import version

    from shipmmg.mmg_3dof import simulate_mmg_3dof, zigzag_test_mmg_3dof

    basic, manoeuvring = shipmmg_params()
    u0 = KVLCC2_SERVICE_SPEED_M_S
    n = kvlcc2_propeller_speed_for(u0)

    t = np.arange(0.0, 1500.0 + DT_S / 2, DT_S)
    delta = np.minimum(RATE_RAD_S * t, math.radians(35.0))
    sol = simulate_mmg_3dof(basic, manoeuvring, t, delta, np.full(t.size, n), u0=u0,
                            rtol=1e-8, atol=1e-8)
    u, v, r, x, y, psi, _, _ = sol.sol(t)
    turning = turning_figures(t, x, y, psi)

    zz = zigzag(basic, manoeuvring, u0, n, math.radians(10.0), math.radians(10.0))
    # shipmmg's own zigzag_test_mmg_3dof, for the record: it integrates each stage at
    # solve_ivp's default tolerance (rtol 1e-3; it passes no options on), which moves the
    # first reversal by 2 s.
    tz = np.arange(0.0, 1200.0 + DT_S / 2, DT_S)
    dz, _, _, _, _, _, psiz = zigzag_test_mmg_3dof(
        basic, manoeuvring, math.radians(10.0), math.radians(10.0), tz, np.full(tz.size, n),
        δ_rad_rate=RATE_RAD_S, u0=u0)
    own = zigzag_figures(tz, np.asarray(dz), np.asarray(psiz), math.radians(10.0))

    result = {"source": "shipmmg " + version("shipmmg")
              + " mmg_3dof, KVLCC2 of Yasukawa & Yoshimura (2015) Tables 1-3, full scale",
              "script": "scripts/kvlcc2_shipmmg.py", "speed_m_s": u0, "propeller_rps": n,
              "rudder_rate_deg_s": 2.34, "dt_s": DT_S,
              "turning_35": turning, "zigzag_10_10": zz,
              "zigzag_10_10_zigzag_test_mmg_3dof_default_tolerance": own}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
