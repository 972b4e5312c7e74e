"""A user's own components: a linear Nomoto ship and a PD heading autopilot.

Registered with :func:`seapilot.register` when imported, so that a scenario names them
(``[vessel] model = "nomoto_ship"``, ``[controllers.nomoto_pd]``); load it with
``--plugin nomoto_plugin`` (docs/architecture.md, examples/nomoto_pd.toml):

    seapilot run examples/nomoto_pd.toml --plugin nomoto_plugin

Each declares its compiled form (``kernel_spec``, docs/architecture.md): plain Python
functions of scalars and a ``NamedTuple`` of parameters, which the engine compiles the
first time a run needs them, so both run on the compiled engine like the built-ins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

import seapilot
from seapilot.angles import heading_error
from seapilot.kernels import no_projection, no_state_rate, no_update
from seapilot.models.vessel import YawCoefficients


class NomotoParameters(NamedTuple):
    """The ship's ``r' = a1 r + a3 delta + a4 N`` as its kernel reads it."""

    a1: float
    a3: float
    a4: float


def nomoto_derivative(x, delta, loads, p, out):
    """``[r', psi']`` into ``out``; ``loads[3]`` is the yaw moment N (the ship's kernel)."""
    out[0] = p.a1 * x[0] + p.a3 * delta + p.a4 * loads[3]
    out[1] = x[0]


class PDParameters(NamedTuple):
    """The PD gains and the design model's coefficients as its kernel reads them."""

    kp: float
    kd: float
    a1: float
    a3: float


def pd_command(q, r, psi, delta, c, psi_d, r_d, a_d):
    """The rudder command (and no internal signal: NaN) (the autopilot's kernel)."""
    e = heading_error(psi, psi_d)
    return (-q.kp * e - q.kd * (r - r_d) - q.a1 * r) / q.a3, math.nan, math.nan, math.nan


@dataclass(frozen=True)
class NomotoShip:
    """First-order Nomoto ship, ``T r' + r = K delta + T N / I``; state ``(r, psi)``.

    Parameters
    ----------
    gain_k_per_s : float
        Nomoto gain K, (rad/s) per rad of rudder (negative: a positive rudder turns to
        port, as on the naval vessel).
    time_constant_s : float
        Nomoto time constant T, s.
    yaw_inertia_kg_m2 : float
        Yaw inertia with added inertia I: a wave moment N gives ``N / I`` of yaw acceleration.
    speed_m_s : float
        Forward speed, m/s (for the track; the model itself does not depend on it).
    """

    gain_k_per_s: float = -0.08
    time_constant_s: float = 12.0
    yaw_inertia_kg_m2: float = 8.0e7
    speed_m_s: float = 7.7

    name = "nomoto"
    state_names = ("yaw_rate_rad_s", "yaw_rad")
    signals = ()
    n_excitation = 1

    @property
    def coefficients(self) -> YawCoefficients:
        """eq. (6) of the paper for this ship: ``r' = a1 r + a3 delta + a4 N``."""
        t = self.time_constant_s
        return YawCoefficients(a1=-1.0 / t, a2=0.0, a3=self.gain_k_per_s / t,
                               a4=1.0 / self.yaw_inertia_kg_m2)

    def parameters(self) -> dict[str, float]:
        return {"gain_k_per_s": self.gain_k_per_s, "time_constant_s": self.time_constant_s,
                "yaw_inertia_kg_m2": self.yaw_inertia_kg_m2, "speed_m_s": self.speed_m_s}

    def initial_state(self, n_runs: int) -> np.ndarray:
        return np.zeros((2, n_runs))

    def derivative(self, x, delta, d) -> np.ndarray:
        c = self.coefficients
        r = x[0]
        return np.stack([c.a1 * r + c.a3 * np.asarray(delta) + c.a4 * np.asarray(d), r])

    def yaw_rate(self, x):
        return x[0]

    def heading(self, x):
        return x[1]

    def velocity(self, x):
        return np.full_like(x[0], self.speed_m_s), np.zeros_like(x[0])

    def record(self, x) -> dict:
        return {}

    def kernel_spec(self) -> seapilot.PlantKernel:
        c = self.coefficients
        return seapilot.PlantKernel(nomoto_derivative, NomotoParameters(c.a1, c.a3, c.a4),
                                    seapilot.StateLayout(n_states=2, yaw_rate=0, yaw=1),
                                    (0.0, 0.0), self.speed_m_s)


@dataclass(frozen=True)
class NomotoPD:
    """PD autopilot on the design model: yaw acceleration ``-kp e - kd (r - r_d)``.

    ``delta_c = (-kp e - kd (r - r_d) - a1 r) / a3``: with the Nomoto ship's own
    coefficients the closed loop is ``s^2 + kd s + kp`` (``kp`` in 1/s^2, ``kd`` in 1/s).
    """

    design: YawCoefficients
    kp: float = 0.0064
    kd: float = 0.144

    name = "nomoto_pd"
    label = "NomotoPD"
    state_names = ()
    signals = ()

    def __post_init__(self) -> None:
        if not (self.kp > 0 and self.kd > 0):
            raise seapilot.ConfigError("controllers.nomoto_pd", f"kp and kd must be > 0, got "
                                                                f"{self.kp}, {self.kd}")

    def parameters(self) -> dict[str, float]:
        return {"kp": self.kp, "kd": self.kd}

    def check_step(self, dt_s: float) -> None:
        """Nothing to check: no state."""

    def initial_state(self, n_runs: int) -> np.ndarray:
        return np.zeros((0, n_runs))

    def update(self, state, r, psi, psi_d):
        return state

    def command(self, r, psi, delta, state, psi_d, r_d, a_d):
        c = self.design
        e = heading_error(psi, psi_d)
        return (-self.kp * e - self.kd * (r - r_d) - c.a1 * r) / c.a3, {}

    def state_derivative(self, r, psi, delta, state, psi_d, r_d):
        return np.zeros_like(state)

    def project(self, state):
        return state

    def kernel_spec(self) -> seapilot.ControllerKernel:
        c = self.design
        return seapilot.ControllerKernel(pd_command, no_state_rate, no_projection, no_update,
                                         PDParameters(self.kp, self.kd, c.a1, c.a3), ())


def _pd_for_bandwidth(bandwidth_rad_s: float, design: YawCoefficients) -> dict[str, float]:
    # The design rule on a ship with a heading bandwidth: poles at -0.9 w_b +- 0.44j w_b.
    return {"kp": bandwidth_rad_s**2, "kd": 1.8 * bandwidth_rad_s}


seapilot.register(seapilot.ShipEntry(
    name="nomoto_ship", title="linear first-order Nomoto ship (a user's own)",
    model="1-DOF linear Nomoto", factory=lambda speed_m_s, depth_m: NomotoShip(
        speed_m_s=speed_m_s),
    length_m=60.0, nominal_speed_m_s=7.7, max_rudder_deg=35.0, max_rudder_rate_deg_s=5.0,
    heading_bandwidth_rad_s=0.08, source="examples/nomoto_plugin.py"), replace=True)

seapilot.register(seapilot.ControllerEntry(
    name="nomoto_pd", factory=NomotoPD, ship_gains=_pd_for_bandwidth,
    tune_bounds={"kp": (1e-4, 0.1, "log"), "kd": (0.01, 1.0, "log")}), replace=True)


if __name__ == "__main__":
    # As a script: run examples/nomoto_pd.toml with these components (in Python, as
    # `seapilot run examples/nomoto_pd.toml --plugin nomoto_plugin` does on the command line).
    import argparse
    from pathlib import Path

    from seapilot.studies.runfiles import run_scenario_files

    parser = argparse.ArgumentParser(description="Run nomoto_pd.toml with this module's "
                                                 "ship and controller.")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--duration", type=float, default=300.0)
    args = parser.parse_args()
    scenario = seapilot.load_scenario(Path(__file__).with_name("nomoto_pd.toml")).with_overrides(
        simulation={"seeds": args.seeds, "duration_s": args.duration})
    summary, files = run_scenario_files(scenario, Path("results/nomoto_pd"), figures=False,
                                        report=False)
    print(summary)
    print(f"wrote {len(files)} files to results/nomoto_pd")
