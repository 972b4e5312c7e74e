"""Wind and current together: what a batch of runs meets besides the waves.

Unlike the wave excitation, the wind loads depend on the ship's state (its velocity and
heading set the relative wind), so they cannot be precomputed rows of the excitation
table.  :class:`Environment` is the description (a :class:`~seapilot.protocols.Environment`);
its :meth:`~Environment.realise` draws what is random once per run (the gusts, from
``seeding.generator(seed, "wind")``) and returns a :class:`RealisedEnvironment` (an
:class:`~seapilot.protocols.EnvironmentLoad`), which the engine asks at every
Runge-Kutta stage for the loads ``(X, Y, K, N)`` at the state of each run and adds the
current's drift to the track.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..seeding import generator
from .current import UniformCurrent, current_body
from .wind import WindField, wind_loads_batch

__all__ = ["Environment", "RealisedEnvironment"]


@dataclass(frozen=True)
class RealisedEnvironment:
    """The wind and current of a batch of runs, sampled on ``t = k step`` (an
    :class:`~seapilot.protocols.EnvironmentLoad`).

    Attributes
    ----------
    wind : WindField or None
        The wind (None: no wind loads).
    current : UniformCurrent or None
        The current (None: still water).
    wind_speed_m_s : ndarray, shape (n_runs, n_samples)
        True wind speed of each run at each sample (mean plus gusts).
    step_s : float
        Sample spacing (the engine's ``dt / 2``).
    """

    wind: WindField | None
    current: UniformCurrent | None
    wind_speed_m_s: np.ndarray
    step_s: float

    def __post_init__(self) -> None:
        # Derived once: loads() runs four times a step.
        p = self.wind.parameter_vector() if self.wind is not None else np.zeros(15)
        object.__setattr__(self, "_p", p)
        object.__setattr__(self, "_model", self.wind.model_code if self.wind else 0)

    @property
    def n_runs(self) -> int:
        """Runs (rows) realised."""
        return self.wind_speed_m_s.shape[0]

    @property
    def current_north_m_s(self) -> float:
        """North component of the current (the track's drift), m/s."""
        return self.current.north_m_s if self.current is not None else 0.0

    @property
    def current_east_m_s(self) -> float:
        """East component of the current, m/s."""
        return self.current.east_m_s if self.current is not None else 0.0

    def take(self, rows) -> RealisedEnvironment:
        """The realisation of the runs ``rows`` (indices into this batch)."""
        rows = np.asarray(rows, dtype=np.int64).reshape(-1)
        return RealisedEnvironment(self.wind, self.current, self.wind_speed_m_s[rows],
                                   self.step_s)

    def over_ground(self, u, v, psi):
        """Velocity over ground ``(u + u_c, v + v_c)`` from the velocity through the water."""
        if self.current is None:
            return u, v
        u_c, v_c = current_body(psi, self.current.speed_m_s, self.current.towards_rad)
        return u + u_c, v + v_c

    def loads(self, u, v, r, psi, k: int):
        """Wind loads ``(X, Y, K, N)`` of every run at sample ``k`` (N, N, N m, N m).

        Parameters
        ----------
        u, v : ndarray, shape (n_runs,)
            The plant's velocities through the water (body axes), m/s.
        r, psi : ndarray, shape (n_runs,)
            Yaw rate (unused by uniform wind and current) and heading, rad/s and rad.
        k : int
            Sample index (``t = k step_s``).
        """
        u = np.asarray(u, dtype=float)
        if self.wind is None or self._model == 0:
            zero = np.zeros(u.shape)
            return zero, zero, zero, zero
        psi = np.broadcast_to(np.asarray(psi, dtype=float), u.shape)
        u_g, v_g = self.over_ground(u, np.broadcast_to(np.asarray(v, dtype=float), u.shape), psi)
        out = wind_loads_batch(np.broadcast_to(u_g, u.shape), np.broadcast_to(v_g, u.shape),
                               psi, self.wind_speed_m_s[:, k], self.wind.from_rad,
                               self._model, self._p)
        return out[0], out[1], out[2], out[3]

    def parameters(self) -> dict:
        """The wind and current descriptions."""
        return {"wind": self.wind, "current": self.current, "step_s": self.step_s}


@dataclass(frozen=True)
class Environment:
    """Wind and current of a scenario (an :class:`~seapilot.protocols.Environment`).

    Parameters
    ----------
    wind : WindField, optional
        The wind.
    current : UniformCurrent, optional
        The current.

    Examples
    --------
    >>> import math
    >>> env = Environment(WindField(15.0, math.radians(90.0)), UniformCurrent(0.5, 0.0))
    >>> real = env.realise(0.05, 11, [0, 1])
    >>> real.n_runs, real.current_north_m_s
    (2, 0.5)
    >>> x, y, k, n = real.loads(np.full(2, 7.7), np.zeros(2), np.zeros(2), np.zeros(2), 0)
    >>> bool(y[0] < 0)   # a wind from starboard pushes the ship to port
    True
    """

    wind: WindField | None = None
    current: UniformCurrent | None = None

    def realise(self, step_s: float, n_samples: int, seeds: Sequence[int]) -> RealisedEnvironment:
        """Draw each seed's gusts from its ``"wind"`` stream; sample on ``t = k step_s``."""
        seeds = [int(s) for s in seeds]
        if self.wind is None:
            speed = np.zeros((len(seeds), n_samples))
        else:
            speed = np.stack([self.wind.speed_series(step_s, n_samples, generator(s, "wind"))
                              for s in seeds]) if seeds else np.zeros((0, n_samples))
        return RealisedEnvironment(self.wind, self.current, speed, float(step_s))

    def parameters(self) -> dict:
        """The wind and current descriptions."""
        return {"wind": self.wind, "current": self.current}
