"""SHA-256 of everything the lane loops produce for a fixed set of cases (the golden bits).

The 1-DOF and 4-DOF lane loops, each sliding-mode controller, the command held over the
step and recomputed at every stage, 8 runs of 30 s, recording every signal.  The
excitation is a saw tooth of exact binary fractions (integer arithmetic, no library
function), so the digest depends on the engine's arithmetic alone, not on a platform's
sin or FFT.  ``tests/test_lane_bits.py`` compares it with the digest of release 0.2.0
(commit d17a5d0), printed by this script run against that tree::

    git worktree add /tmp/v020 d17a5d0
    PYTHONPATH=/tmp/v020/src python scripts/lane_digest.py
"""

from __future__ import annotations

import hashlib

import numpy as np


def excitation(n_rows: int, n_samples: int, n_dof: int) -> np.ndarray:
    """Saw-tooth moments (and sway force and roll moment for ``n_dof = 3``), N and N m."""
    k = np.arange(n_samples, dtype=np.int64)
    rows = []
    for i in range(n_rows):
        saw = ((k * 7919 + i * 104729) % 2000 - 1000).astype(float) / 1000.0
        if n_dof == 3:
            rows.append(np.stack([3e4 * saw, 2e5 * saw[::-1].copy(), 4e5 * saw]))
        else:
            rows.append(4e5 * saw)
    return np.array(rows)


def digest() -> str:
    """The digest of the cases in the module docstring (hex)."""
    from seapilot.io.scenario import load_scenario
    from seapilot.sim import engine

    h = hashlib.sha256()
    n_steps = 300
    for plant in ("yaw1dof", "fourdof"):
        s = load_scenario("liu2019").with_overrides(vessel={"plant": plant})
        exc = excitation(8, 2 * n_steps + 1, 3 if plant == "fourdof" else 1)
        for controller in ("smc", "asmc", "smc_ndo"):
            for sampling in ("step", "stage"):
                b = engine.simulate_batch(s.plant(), s.steering_machine(),
                                          s.controller(controller), exc, 0.1, n_steps,
                                          controller_sampling=sampling)
                for key in sorted(b.signals):
                    h.update(key.encode())
                    h.update(np.ascontiguousarray(b.signals[key]).tobytes())
                for key in sorted(b.metrics):
                    h.update(key.encode())
                    h.update(np.ascontiguousarray(b.metrics[key]).tobytes())
    return h.hexdigest()


if __name__ == "__main__":
    print(digest())
