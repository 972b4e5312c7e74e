"""Mutation testing: seed one deliberate bug at a time, see whether the tests notice.

Each mutant is a textual replacement in one module of ``src/seapilot``, applied to a copy
of the package in a temporary folder (never to the working tree), followed by a fast,
targeted selection of the test suite run on that copy.  A mutant is *killed* when the
selection fails, *survives* when it passes.  Mutants known to be equivalent (no input can
tell them from the original) carry the reason and are left out of the score.

Usage (from the repository root)::

    python scripts/mutate.py                   # every mutant, then the table and score
    python scripts/mutate.py --module steering # the mutants of one module
    python scripts/mutate.py --only C1 K2      # some mutants
    python scripts/mutate.py --list            # the mutants, checking each still applies
    python scripts/mutate.py --json out.json   # also write the results as JSON

Not part of CI (a full run compiles the kernels once per kernel mutant; about 15-30
minutes on two shared cores).  The copy shares one compiled-kernel cache folder across mutants
(``SEAPILOT_CACHE_DIR``, keyed on the kernel sources: see ``seapilot.jitcache``), so only
mutants of kernel modules recompile.  ``docs/testing.md`` has the mutants, the score and
every survivor.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT_S = 300


@dataclass(frozen=True)
class Mutant:
    """One deliberate bug: replace ``old`` (exactly one occurrence) by ``new`` in ``module``.

    ``tests`` is the pytest selection that should kill it; ``equivalent`` gives the reason
    when no test can (the mutant then does not count in the score).
    """

    id: str
    module: str
    old: str
    new: str
    tests: tuple[str, ...]
    what: str
    equivalent: str = ""


# Test selections: fast, and aimed at what each module does.  Files and node ids.
T_VESSEL = ("tests/test_vessel.py", "tests/test_engine.py", "tests/test_controllers.py",
            "tests/test_properties.py")
T_STEERING = ("tests/test_steering.py", "tests/test_properties.py::"
              "test_steering_machine_invariants_under_any_commands", "tests/test_controllers.py")
T_CONTROLLERS = ("tests/test_controllers.py", "tests/test_properties.py", "tests/test_beyond.py"
                 "::test_every_controller_completes_a_course_change")
T_WAVES = ("tests/test_waves.py", "tests/test_wave_synthesis.py", "tests/test_properties.py::"
           "test_wave_moment_is_linear_in_the_wave_amplitude")
T_GRID = ("tests/test_wavegrid.py", "tests/test_waves.py")
# The numpy path runs only where a test asks for it (path="reference") or for a user's
# component: the compiled-against-numpy matrix of test_core.py is what watches it.
T_ENGINE = ("tests/test_core.py", "tests/test_engine.py", "tests/test_steering.py",
            "tests/test_controllers.py", "tests/test_fastengine.py", "tests/test_hardening.py")
T_FAST = ("tests/test_fastengine.py", "tests/test_controllers.py")
T_CORE = ("tests/test_core.py", "tests/test_fourdof.py", "tests/test_beyond.py")
T_CAMPAIGN = ("tests/test_campaign.py::test_multi_chunk_sweep_every_run_equals_simulate",
              "tests/test_campaign.py::test_resume_with_gaps_among_out_of_order_checkpoints",
              "tests/test_campaign.py::test_sweep_point_equals_runner_simulate",
              "tests/test_campaign.py::test_outputs_dataset_csv_summary_and_plots",
              "tests/test_campaign.py::test_bad_sweep_one_line_exit_2_nothing_written",
              "tests/test_campaign.py::test_checkpoints_of_another_sweep_are_not_resumed",
              "tests/test_campaign.py::test_unreadable_or_misshapen_checkpoints_are_recomputed")
T_SCENARIO = ("tests/test_scenario_bounds.py", "tests/test_hardening.py",
              "tests/test_cli.py::test_bad_scenario_one_line_exit_2_no_output",
              "tests/test_beyond.py::test_bad_new_sections_one_line_exit_2")

T_LOADS = ("tests/test_survivors.py", "tests/test_ships.py", "tests/test_ships_mss.py")
T_GUSTS = ("tests/test_survivors.py", "tests/test_wind.py")
T_ENVS = ("tests/test_survivors.py", "tests/test_envs.py")

# The numba-compiled kernel modules (scripts/mutation_run.py kernel_modules) are mutated only
# here: mutmut (scripts/mutation_run.py) wraps functions in Python trampolines that numba
# cannot compile.  The other modules belong to mutmut; their mutants below (engine,
# campaign, scenario) stay until its run has covered those modules (the metrics mutants
# M1-M10 went when it covered sim/metrics.py: docs/testing.md).
MUTANTS = [
    # --- vessel: eq. (6) and its coefficients -------------------------------------------
    Mutant("V1", "models/vessel.py", "a1 * r + a2 * r * np.abs(r) + a3 * delta + a4 * d",
           "a1 * r + a2 * r * r + a3 * delta + a4 * d", T_VESSEL,
           "quadratic damping r|r| loses its sign (r r)"),
    Mutant("V2", "models/vessel.py", "a1 * r + a2 * r * np.abs(r) + a3 * delta + a4 * d",
           "a1 * r + a2 * r * np.abs(r) - a3 * delta + a4 * d", T_VESSEL,
           "rudder acts the wrong way"),
    Mutant("V3", "models/vessel.py", "- vessel.mass_kg * vessel.xg_m * speed_m_s) / inertia",
           "+ vessel.mass_kg * vessel.xg_m * speed_m_s) / inertia", T_VESSEL,
           "sign of the m x_G U term of a1"),
    Mutant("V4", "models/vessel.py", "* speed_m_s**2", "* speed_m_s", T_VESSEL,
           "rudder derivative linear in U instead of U^2"),
    Mutant("V5", "models/vessel.py", "a4 = 1.0 / inertia", "a4 = 1.0 / vessel.izz_kg_m2", T_VESSEL,
           "a4 without the added inertia"),
    Mutant("V6", "models/vessel.py", "return self.lift_slope_per_deg * 180.0 / math.pi",
           "return self.lift_slope_per_deg * math.pi / 180.0", T_VESSEL,
           "lift slope converted the wrong way"),
    Mutant("V7", "models/vessel.py",
           "return vessel.n_ur_kg_m2_s * abs(speed_m_s) * r + vessel.n_rr_kg_m2 * r * np.abs(r)",
           "return vessel.n_ur_kg_m2_s * abs(speed_m_s) * r + vessel.n_rr_kg_m2 * r * r",
           T_VESSEL + ("tests/test_api.py::test_doctests",), "Fig. 8 moment: r|r| becomes r^2"),
    # --- steering machine ---------------------------------------------------------------
    Mutant("S1", "models/steering.py",
           "error = np.minimum(np.maximum(delta_c, -max_angle), max_angle) - delta",
           "error = delta_c - delta", T_STEERING,
           "no command saturation (one of the four survivors of issue 15)"),
    Mutant("S2", "models/steering.py", "error = error * (np.abs(error) >= dead_band)",
           "error = error * (np.abs(error) > dead_band)", T_STEERING,
           "dead band edge: > instead of >="),
    Mutant("S3", "models/steering.py", "error = error * (np.abs(error) >= dead_band)",
           "error = error * 1.0", T_STEERING, "no dead band"),
    Mutant("S4", "models/steering.py",
           "return np.minimum(np.maximum(error / time_constant, -max_rate), max_rate)",
           "return error / time_constant", T_STEERING, "no rate limit"),
    Mutant("S5", "models/steering.py", "return np.minimum(np.maximum(delta, -max_angle), max_angle)",
           "return delta", T_STEERING, "no mechanical stop"),
    Mutant("S8", "models/steering.py", "return np.minimum(np.maximum(delta, -max_angle), max_angle)",
           "return np.maximum(np.minimum(delta, max_angle), -max_angle)", T_STEERING,
           "stop: the two clips in the other order",
           equivalent="for max_angle > 0 (validated) min(max(x, -m), m) = max(min(x, m), -m) "
                      "for every x, NaN included (both propagate it)"),
    Mutant("S6", "models/steering.py", "return self.time_constant_s if self.time_constant_s > 0 else dt_s",
           "return self.time_constant_s if self.time_constant_s > 0 else 2 * dt_s", T_STEERING,
           "ideal servo closes half the error per step"),
    Mutant("S7", "models/steering.py", "return self.time_constant_s == 0", "return False", T_STEERING,
           "ideal servo's rate not held over the step"),
    # --- controllers --------------------------------------------------------------------
    Mutant("C1", "control/controllers.py", "* tanh(s / phi)", "* tanh(s * phi)", T_CONTROLLERS,
           "tanh(s*phi) (one of the four survivors of issue 15)"),
    Mutant("C2", "control/controllers.py", "return (self.k - self.design.a1) * self.h1",
           "return (self.k + self.design.a1) * self.h1", T_CONTROLLERS, "h2 = (k + a1) h1"),
    Mutant("C3", "control/controllers.py", "u = -k * r + a_d", "u = k * r + a_d", T_CONTROLLERS,
           "sign of -k r in eq. (11)"),
    Mutant("C4", "control/controllers.py", "(gain / h1) * tanh", "(gain * h1) * tanh",
           T_CONTROLLERS, "switching gain multiplied by h1"),
    Mutant("C5", "control/controllers.py", "return (u - a2 * r * np.abs(r)) / a3",
           "return (u + a2 * r * np.abs(r)) / a3", T_CONTROLLERS,
           "feedback linearisation adds the quadratic damping"),
    Mutant("C6", "control/controllers.py", "(h2 / h1) * r_d", "(h1 / h2) * r_d", T_CONTROLLERS,
           "reference-rate feed-forward inverted"),
    Mutant("C7", "control/controllers.py", "return np.abs(s) / alpha * (eta_hat < eta_max)",
           "return s / alpha * (eta_hat < eta_max)", T_CONTROLLERS,
           "adaptation by s instead of |s|"),
    Mutant("C8", "control/controllers.py", "return np.abs(s) / alpha * (eta_hat < eta_max)",
           "return np.abs(s) / alpha * (eta_hat <= eta_max)", T_CONTROLLERS,
           "adaptation stopped at eta_max: < becomes <= (no closed-loop result shows it: "
           "the step's growth is clipped back; the law's own value at the bound does)"),
    Mutant("C9", "control/controllers.py", "a * (-(a1 + a) / a4 * r", "a * (-(a1 - a) / a4 * r",
           T_CONTROLLERS, "observer eq. (31): a1 + a becomes a1 - a"),
    Mutant("C10", "control/controllers.py", "return z + a / a4 * r", "return z - a / a4 * r",
           T_CONTROLLERS, "observer estimate p(r) subtracted"),
    Mutant("C11", "angles.py", "return math.pi - (y - 2.0 * math.pi * np.floor(y * (0.5 / math.pi)))",
           "return math.pi - (y - math.pi * np.floor(y * (1.0 / math.pi)))", T_CONTROLLERS,
           "heading wrap by pi"),
    Mutant("C12", "control/controllers.py", "return np.clip(state, self.eta_min, self.eta_max)",
           "return state", T_CONTROLLERS, "ASMC gain not clipped"),
    Mutant("C13", "control/controllers.py", "if self.ndo_gain * dt_s >= RK4_REAL_STABILITY:",
           "if self.ndo_gain * dt_s > RK4_REAL_STABILITY:", T_CONTROLLERS,
           "observer at exactly the RK4 stability limit accepted"),
    Mutant("C14", "control/controllers.py", '"phi": Range(SMALLEST_SCALE, GAIN_LIMIT, unit="rad/s",',
           '"phi": Range(-GAIN_LIMIT, GAIN_LIMIT, unit="rad/s",',
           T_CONTROLLERS + ("tests/test_outputs_and_validation.py::"
                            "test_every_gain_has_a_documented_range",),
           "boundary layer phi not validated"),
    # --- waves --------------------------------------------------------------------------
    Mutant("W1", "sea/waves.py", "return w - w**2 * speed_m_s * math.cos(heading_rad) / GRAVITY_M_S2",
           "return w + w**2 * speed_m_s * math.cos(heading_rad) / GRAVITY_M_S2", T_WAVES,
           "encounter frequency with the wrong sign"),
    Mutant("W2", "sea/waves.py", "a = b * hs_m**2 / 4.0", "a = b * hs_m**2 / 16.0", T_WAVES,
           "ITTC A constant a quarter too small"),
    Mutant("W3", "sea/waves.py", "amplitude = np.sqrt(2.0 * spectrum.density(omega) * width)",
           "amplitude = np.sqrt(spectrum.density(omega) * width)", T_WAVES,
           "component amplitude sqrt(S dw) instead of sqrt(2 S dw)"),
    Mutant("W4", "sea/waves.py", "phase = 2.0 * math.pi * rng.random(n_components)",
           "phase = math.pi * rng.random(n_components)", T_WAVES,
           "phases drawn in [0, pi) instead of [0, 2 pi)"),
    Mutant("W5", "sea/waves.py", "omega = edges[:-1] + width * rng.random(n_components)",
           "omega = edges[:-1] + 0.5 * width + 0.0 * rng.random(n_components)", T_WAVES,
           "bin centres instead of random frequencies in the bins (the sum repeats)"),
    Mutant("W6", "sea/waves.py", "np.subtract(cc, ss, out=blocks[:, half:])",
           "np.add(cc, ss, out=blocks[:, half:])", T_WAVES,
           "synthesis: wrong half-block combination"),
    Mutant("W7", "sea/waves.py", "im[k, filled + j] = a * pi + b * pr",
           "im[k, filled + j] = a * pi - b * pr", T_WAVES,
           "phasor doubling: wrong complex product"),
    Mutant("W8", "sea/waves.py", "sigma = np.where(w <= w0, 0.07, 0.09)",
           "sigma = np.where(w <= w0, 0.09, 0.07)", T_WAVES, "JONSWAP sigmas swapped"),
    Mutant("W9", "sea/waves.py", "        if chi > 180.0:\n            chi, sign = 360.0 - chi, -1.0\n"
           "        u = min(", "        if chi > 180.0:\n            chi, sign = 360.0 - chi, 1.0\n"
           "        u = min(", T_WAVES, "port-starboard symmetry without the sign flip"),
    # --- waves: the fft_grid synthesis ------------------------------------------------
    Mutant("W10", "sea/waves.py", "weight = np.where(edge, float(self.n_fft), 0.5 * self.n_fft)",
           "weight = np.where(edge, float(self.n_fft), float(self.n_fft))", T_GRID,
           "grid: interior bins weighted as the DC bin (amplitudes doubled)"),
    Mutant("W11", "sea/waves.py", "sign = np.where(self.conjugate, -1.0, 1.0)",
           "sign = np.where(self.conjugate, 1.0, 1.0)", T_GRID,
           "grid: folded components not conjugated in the fast path"),
    Mutant("W12", "sea/waves.py", "return 2.0 * e / (1.0 + root) if rising else (1.0 + root) / (2.0 * a)",
           "return 2.0 * e / (1.0 + root) if rising else (1.0 - root) / (2.0 * a)", T_GRID,
           "grid: the falling branch inverted on the rising one"),
    Mutant("W13", "sea/waves.py", "n_fft = fast_fft_length(max(n_samples, math.ceil(",
           "n_fft = fast_fft_length(max(n_samples // 2, math.ceil(", T_GRID,
           "grid: an FFT shorter than the run (the sea repeats)"),
    Mutant("W14", "sea/waves.py", "return scale * z[: self.n_components] + 1j * (scale * z[self.n_components:])",
           "return scale * z[: self.n_components] + 1j * (scale * z[: self.n_components])",
           T_GRID, "grid: real and imaginary parts the same draw (phases only 45 / 225 deg)"),
    Mutant("W15", "sea/waves.py", "energies.append(np.abs(half) * (spectrum.density(nodes) @ _GAUSS_W))",
           "energies.append(np.abs(half) * 2.0 * (spectrum.density(nodes) @ _GAUSS_W) / 2.1)",
           T_GRID, "grid: bin energies 5 % low"),
    # --- reference engine ---------------------------------------------------------------
    Mutant("E1", "sim/engine.py", "(k1 + 2.0 * k2 + 2.0 * k3 + k4)", "(k1 + 2.0 * k2 + k3 + 2.0 * k4)",
           T_ENGINE, "RK4 weights"),
    Mutant("E2", "sim/engine.py", "k3 = rhs(y + half * k2, dm,", "k3 = rhs(y + half * k2, d1,",
           T_ENGINE, "third RK4 stage sees the end-of-step wave moment"),
    Mutant("E3", "sim/engine.py", "y[nx] = steering.stop(y[nx])", "y[nx] = y[nx]",
           T_ENGINE, "no rudder stop after the step"),
    Mutant("E4", "sim/engine.py", "bad = (~finite.all(axis=0) | (r_next > bound)) & (step == 0)",
           "bad = (~finite.all(axis=0) | (r_next > 10 * bound)) & (step == 0)", T_ENGINE,
           "runaway bound ten times too loose"),
    Mutant("E5", "sim/engine.py", "per_stage = sampling == \"stage\"",
           "per_stage = sampling != \"stage\"", T_ENGINE,
           "controller sampled per stage instead of per step"),
    Mutant("E6", "sim/engine.py", "rec[\"wave_moment_Nm\"][k] = yaw_moments[:, 2 * k]",
           "rec[\"wave_moment_Nm\"][k] = yaw_moments[:, 2 * k + 1]", T_ENGINE,
           "wave moment recorded half a step late"),
    # --- compiled engine ----------------------------------------------------------------
    Mutant("F1", "sim/fastengine.py", "np.sqrt(acc[:, 3] / max(n_steps, 1))",
           "np.sqrt(acc[:, 3] / (n_steps + 1))", T_FAST,
           "rudder-rate RMS over n + 1 samples instead of n differences"),
    Mutant("F2", "sim/fastengine.py", "dm_[j] = exc[rows[j], yaw, 2 * k + 1]",
           "dm_[j] = exc[rows[j], yaw, 2 * k]", T_FAST,
           "midpoint stages see the start-of-step wave moment"),
    Mutant("F3", "sim/fastengine.py", "e_c)\n        if kind == ASMC:\n            "
           "cn = min(max(cn, q[ETA_MIN]), q[ETA_MAX])", "e_c)\n        if kind == ASMC:\n"
           "            cn = max(cn, q[ETA_MIN])", T_FAST,
           "ASMC gain not clipped at eta_max (1-DOF lanes)"),
    Mutant("F4", "sim/fastengine.py", "k4[7])\n        if kind == ASMC:\n            "
           "cn = min(max(cn, q[ETA_MIN]), q[ETA_MAX])", "k4[7])\n        if kind == ASMC:\n"
           "            cn = max(cn, q[ETA_MIN])", ("tests/test_lanes4.py", "tests/test_core.py"),
           "ASMC gain not clipped at eta_max (4-DOF lanes)"),
    # --- external loads of the library ships (issue 24's survivors) ----------------------
    Mutant("R1", "ships/mariner.py", "tau[3] / (force_scale * L))", "tau[3] / force_scale)",
           T_LOADS, "Mariner: external yaw moment made non-dimensional as a force (no 1/L)"),
    Mutant("R2", "ships/container.py", "+ tau[3] / moment_scale)", "+ tau[3] / force_scale)",
           T_LOADS, "container ship: external yaw moment made non-dimensional as a force"),
    Mutant("R3", "ships/tanker.py", "+ Nccbbdz * cc * bb * z) + tau[3] / mass",
           "+ Nccbbdz * cc * bb * z) + tau[3] / (mass * L)", T_LOADS,
           "tanker: external yaw moment over mass L instead of mass"),
    # --- wind gusts (issue 24's survivors) ---------------------------------------------
    Mutant("WD1", "sea/wind.py", "(z / 10.0) ** 0.45", "(z / 10.0) ** (2.0 / 3.0)", T_GUSTS,
           "Froya spectrum: height exponent 2/3 instead of 0.45"),
    Mutant("WD2", "sea/wind.py", "return 2.0 * math.pi * f, amplitude, phase",
           "return f, amplitude, phase", T_GUSTS, "gust frequencies in Hz used as rad/s"),
    # --- learning environments (issue 24's survivors) ----------------------------------
    Mutant("EN1", "envs/outcome.py", "obs[j, 1] = min(max(v1, -r_hi), r_hi)",
           "obs[j, 1] = min(max(v1, -h_hi), h_hi)", T_ENVS,
           "yaw-rate observation clipped to the heading bound"),
    Mutant("EN2", "envs/outcome.py", "truncated[j] = (kj == q[11]) and not ended",
           "truncated[j] = kj == q[11]", T_ENVS, "truncated set even when the episode terminated"),
    # --- campaigns ----------------------------------------------------------------------
    Mutant("K1", "studies/sweep.py",
           "seed_offset=b_index\n" + " " * 33 + "* self.seeds_per_chunk",
           "seed_offset=2 * b_index\n" + " " * 33 + "* self.seeds_per_chunk",
           T_CAMPAIGN, "chunk seed offset counted twice (one of the four survivors of issue 15)"),
    Mutant("K2", "studies/campaign.py", "pending = [c for c in chunks if c.index not in done]",
           "pending = [c for c in chunks if c.index > max(done, default=-1)]", T_CAMPAIGN,
           "resume skips missing chunks below the last checkpoint (one of the four survivors)"),
    Mutant("K3", "studies/campaign.py", "rows = np.tile(np.arange(n_seeds), len(chunk.combos))",
           "rows = np.repeat(np.arange(n_seeds), len(chunk.combos))", T_CAMPAIGN,
           "runs of a chunk paired with the wrong seeds' waves"),
    Mutant("K4", "studies/sweep.py",
           "    gains.update({k[len(prefix):]: float(v) for k, v in values.items() "
           "if k.startswith(prefix)})\n", "", T_CAMPAIGN, "swept gains ignored"),
    Mutant("K5", "studies/campaign.py",
           "moments, _ = realise_disturbance(s, chunk.seeds, elevation=False)",
           "moments, _ = realise_disturbance(s, [k + 1 for k in chunk.seeds], elevation=False)",
           T_CAMPAIGN,
           "sweep waves from other seeds than the runner's"),
    Mutant("K6", "studies/sweep.py", "\"seeds\": list(self.seeds),\n", "\n", T_CAMPAIGN,
           "fingerprint ignores the seeds (another sweep's checkpoints resumed)"),
    Mutant("K7", "studies/campaign.py", "return array if array.shape == shape else None",
           "return array", T_CAMPAIGN, "checkpoint of the wrong shape accepted"),
    Mutant("K8", "studies/campaign.py", "perm = [order.index(n) for n in wanted]",
           "perm = list(range(len(wanted)))", T_CAMPAIGN,
           "dataset axes not put back in the file's order"),
    # --- scenario validation ------------------------------------------------------------
    Mutant("SC1", "io/scenario.py", "(\"ge\", lambda v, b: v >= b, \">=\")",
           "(\"ge\", lambda v, b: v > b, \">=\")", T_SCENARIO, "ge bound excludes its value"),
    Mutant("SC2", "io/scenario.py", "(\"le\", lambda v, b: v <= b, \"<=\")",
           "(\"le\", lambda v, b: v < b, \"<=\")", T_SCENARIO, "le bound excludes its value"),
    Mutant("SC3", "io/scenario.py", "(\"gt\", lambda v, b: v > b, \">\")",
           "(\"gt\", lambda v, b: v >= b, \">\")", T_SCENARIO, "gt bound admits its value"),
    Mutant("SC4", "io/scenario.py",
           "        if key not in known:\n            raise ConfigError(f\"{section}.{key}\",",
           "        if key not in known and False:\n"
           "            raise ConfigError(f\"{section}.{key}\",",
           T_SCENARIO, "unknown keys of a section accepted"),
    Mutant("SC5", "io/scenario.py",
           "        if isinstance(value, bool) or not isinstance(value, int | float):\n"
           "            raise ConfigError(path, f\"must be a number",
           "        if not isinstance(value, int | float):\n"
           "            raise ConfigError(path, f\"must be a number", T_SCENARIO,
           "booleans accepted as numbers"),
    Mutant("SC6", "io/scenario.py",
           "            if key not in allowed:\n"
           "                raise ConfigError(f\"controllers.{name}.{key}\",",
           "            if key not in allowed and False:\n"
           "                raise ConfigError(f\"controllers.{name}.{key}\",",
           T_SCENARIO, "unknown controller gains accepted"),
    Mutant("SC7", "io/scenario.py",
           "    if \"choices\" in rules and value not in rules[\"choices\"]:\n        raise",
           "    if False:\n        raise", T_SCENARIO, "choices not enforced"),
    # --- the one simulation core: general compiled loop, 4-DOF kernel, PID, zig-zag ------
    Mutant("G1", "sim/fastengine.py", "            rate_real = (y[nx] - delta) / dt\n",
           "            rate_real = (y[nx] - delta) / (2.0 * dt)\n", T_CORE,
           "general loop's rudder-rate metric halved"),
    Mutant("G2", "sim/fastengine.py",
           "out[nx + 1] = _control_rate(ckind, q, seen_r, seen_psi, delta, c, psi_d, r_d)",
           "out[nx + 1] = _control_rate(ckind, q, y[ir], y[ip], delta, c, psi_d, r_d)", T_CORE,
           "controller state driven by the true, not the measured, heading"),
    Mutant("G3", "models/fourdof.py", "return (x + (thrust_n - drag), y + lift + d_y,",
           "return (x + (thrust_n + drag), y + lift + d_y,", T_CORE,
           "rudder drag pushes the ship ahead"),
    Mutant("G4", "control/baselines.py", "    return e * (1.0 - winding)\n", "    return e\n", T_CORE,
           "PID integrator winds up against the rudder stop"),
    Mutant("G5", "control/controllers.py", "return side * (1.0 - 2.0 * (-side * psi >= heading_rad))",
           "return side * (1.0 - 2.0 * (side * psi >= heading_rad))", T_CORE,
           "zig-zag reverses on the wrong side"),
    Mutant("G6", "sim/engine.py", "            y[nx + 1:nx + 1 + nc] = controller.update(",
           "            y[nx + 1:nx + 1 + nc] = 0.0 * controller.update(", T_CORE,
           "numpy path drops the controllers' discrete update"),
]


def _copy_tree(dest: Path) -> None:
    shutil.copytree(ROOT / "src" / "seapilot", dest / "src" / "seapilot",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "tests", dest / "tests",
                    ignore=shutil.ignore_patterns("__pycache__", ".hypothesis"))
    shutil.copy2(ROOT / "pyproject.toml", dest / "pyproject.toml")
    if (ROOT / "docs").is_dir():  # test_api's doctest selection reads nothing else
        shutil.copytree(ROOT / "docs", dest / "docs")


def _env(work: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.update(PYTHONPATH=str(work / "src"), SEAPILOT_CACHE_DIR=str(work / "cache"),
               CI="true",  # hypothesis replays a fixed set of examples: repeatable kills
               MPLBACKEND="Agg",
               PYTHONDONTWRITEBYTECODE="1")  # never a stale .pyc of a same-size mutant
    return env


def _pytest(work: Path, tests: tuple[str, ...]) -> tuple[int, float, str]:
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-rfE", "-p", "no:cacheprovider",
           "-o", "addopts=", *tests]
    start = time.monotonic()
    try:
        proc = subprocess.run(cmd, cwd=work, env=_env(work), capture_output=True, text=True,
                              timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return -1, time.monotonic() - start, "timeout", ""
    lines = [line for line in proc.stdout.strip().splitlines() if line.strip()]
    # The first failing (or erroring) test: what killed the mutant.
    failed = next((line.split()[1] for line in lines
                   if line.startswith(("FAILED ", "ERROR ")) and len(line.split()) > 1), "")
    last = lines[-1] if lines else proc.stderr[-200:]
    return proc.returncode, time.monotonic() - start, last, failed


def _check(mutant: Mutant, text: str) -> str | None:
    count = text.count(mutant.old)
    if count != 1:
        return f"{mutant.id}: the text to replace occurs {count} times in {mutant.module}"
    return None


def run(mutants: list[Mutant], baseline: bool = True, log=print) -> list[dict]:
    """Apply each mutant in a temporary copy, run its tests; one result dict per mutant."""
    with tempfile.TemporaryDirectory(prefix="seapilot-mutants-") as tmp:
        work = Path(tmp)
        _copy_tree(work)
        pkg = work / "src" / "seapilot"
        originals = {m.module: (pkg / m.module).read_text() for m in mutants}
        problems = [p for m in mutants if (p := _check(m, originals[m.module]))]
        if problems:
            raise SystemExit("stale mutants (update scripts/mutate.py):\n" + "\n".join(problems))
        if baseline:
            for tests in dict.fromkeys(m.tests for m in mutants):
                code, seconds, last, _ = _pytest(work, tests)
                log(f"baseline {' '.join(tests)[:70]}...: {last} ({seconds:.0f} s)")
                if code != 0:
                    raise SystemExit("the unmutated code fails its own selection; fix that first")
        results = []
        for m in mutants:
            path = pkg / m.module
            path.write_text(originals[m.module].replace(m.old, m.new))
            try:
                code, seconds, last, failed = _pytest(work, m.tests)
            finally:
                path.write_text(originals[m.module])
            status = {0: "survived", -1: "killed (timeout)"}.get(code, "killed")
            if code not in (0, -1, 1):
                status = f"killed (pytest exit {code})"
            results.append({**asdict(m), "status": status, "seconds": round(seconds, 1),
                            "last_line": last, "killed_by": failed})
            log(f"{m.id:5s} {status:18s} {seconds:6.1f} s  {m.what}  {failed}")
    return results


def score(results: list[dict]) -> tuple[int, int, float]:
    """Killed and counted (non-equivalent) mutants, and the score in percent."""
    counted = [r for r in results if not r["equivalent"]]
    killed = [r for r in counted if r["status"].startswith("killed")]
    return len(killed), len(counted), 100.0 * len(killed) / max(len(counted), 1)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="ID", help="mutant ids to run")
    parser.add_argument("--module", help="run the mutants of one module (e.g. steering)")
    parser.add_argument("--list", action="store_true", help="list the mutants and check them")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip the check that the unmutated code passes each selection")
    parser.add_argument("--json", type=Path, help="write the results to this file")
    args = parser.parse_args(argv)
    # SIGTERM unwinds like Ctrl-C: the running pytest is killed, the copy removed.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    chosen = MUTANTS
    if args.only:
        unknown = set(args.only) - {m.id for m in MUTANTS}
        if unknown:
            parser.error(f"unknown mutant ids: {', '.join(sorted(unknown))}")
        chosen = [m for m in MUTANTS if m.id in args.only]
    if args.module:
        chosen = [m for m in chosen
                  if m.module.rpartition("/")[2] == f"{args.module.removesuffix('.py')}.py"]
    if not chosen:
        parser.error("no mutants selected")
    if args.list:
        problems = []
        for m in chosen:
            text = (ROOT / "src" / "seapilot" / m.module).read_text()
            problems += [p] if (p := _check(m, text)) else []
            flag = " (equivalent)" if m.equivalent else ""
            print(f"{m.id:5s} {m.module:15s} {m.what}{flag}")
        print("\n".join(problems) or f"{len(chosen)} mutants, all apply")
        return 1 if problems else 0
    results = run(chosen, baseline=not args.no_baseline)
    killed, counted, pct = score(results)
    survivors = [r for r in results if r["status"] == "survived"]
    print(f"\nscore: {killed} of {counted} non-equivalent mutants killed ({pct:.1f} %); "
          f"{len(results) - counted} equivalent")
    for r in survivors:
        tag = f"equivalent: {r['equivalent']}" if r["equivalent"] else "NOT KILLED"
        print(f"  survivor {r['id']} ({r['module']}): {r['what']} - {tag}")
    for r in results:
        if r["equivalent"] and r["status"] != "survived":
            print(f"  {r['id']} is marked equivalent but was killed: not equivalent")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0 if all(r["equivalent"] or r["status"] != "survived" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
