"""Throughput of the simulation core against a scalar pure-Python RK4 loop, on one core.

(a) The batch path: ``runner.realise_disturbance`` (irregular waves, the liu2019 sea, one
    realisation per seed, no elevation) and ``engine.simulate_batch`` with
    ``record="none"`` (compiled RK4, Table 2 metrics accumulated in the loop) for
    ``--runs`` runs (default 1000) of SMC+NDO, 600 s at dt = 0.1 s.  Best wall time of
    ``--repeats`` repetitions, numba compilation excluded (warmed up first and reported).
    Measured twice: with the default sea synthesis (``fft_grid``, one inverse FFT a run)
    and, before it, with release 0.1's (``random_in_bin``, 200 components summed exactly).
(a4) The same for the 4-DOF plant (surge, sway, roll, yaw) with sway, roll and yaw wave
    forces from the RAOs, ``--runs-4dof`` runs (default 200).
(a2) (a) on both cores: ``runner.simulate_scenario(workers=2)``, against the same with one
    worker, both unpinned, in the same run, for 4000 and 12000 runs (about 1 s and 3 s of
    one core; skipped on a one-core machine).
(b) The baseline: the same closed loop (ZOH command, steering machine, NDO, RK4 stages,
    rudder stop) written as a straightforward scalar program in plain Python floats, wave
    synthesis included like (a): the moment is the sum of release 0.1's 200 regular
    components evaluated sample by sample (what a straightforward program does).  Its
    metrics are checked against the batch engine's on the same (``random_in_bin``) waves.
    The last line's ratio is (a) against this baseline.
(b') For context: the scalar loop alone, fed the library's vectorised wave synthesis, so
    that the gain of the compiled loop by itself is visible too.
(c) For context only: the engine's numpy path (``engine.simulate_batch(path="reference")``,
    vectorised over runs, recording every signal) on the same waves.

The process is pinned to one CPU and every thread pool (numba, BLAS) is limited to one
thread.  The last line is ``throughput_ratio=<batch/baseline> run_steps_per_s=<batch>``.

    python benchmarks/bench_throughput.py [--runs 1000] [--baseline-runs 16]
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from seapilot.io.scenario import load_scenario  # noqa: E402
from seapilot.sea.waves import (  # noqa: E402
    encounter_frequency,
    realise_batch,
    wave_components,
)
from seapilot.seeding import generator  # noqa: E402
from seapilot.sim import engine  # noqa: E402
from seapilot.studies.runner import realise_disturbance, simulate_scenario  # noqa: E402


def batch(scenario, seeds):
    """Waves and compiled closed loop for all seeds: the Table 2 metrics."""
    sim = scenario.simulation
    moments, _ = realise_disturbance(scenario, seeds, elevation=False)
    return engine.simulate_batch(scenario.plant(), scenario.steering_machine(),
                                 scenario.controller("smc_ndo"), moments, sim.dt_s,
                                 sim.n_steps, record="none").metrics


def best_of(repeats, fn):
    """Best wall and CPU time of ``repeats`` calls of ``fn``."""
    walls, cpus = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return min(walls), min(cpus)


def pure_python_waves(scenario, seed, step, n_samples):
    """The wave moment as a straightforward scalar program writes it: the sum of the
    regular components evaluated at every sample time, in plain Python floats.

    The components (frequencies, amplitudes, phases, RAO values) are the library's own
    draw for this seed, so the series equals ``disturbance.realise`` to rounding.
    """
    dist = scenario.disturbance()
    rng = generator(seed, "waves")
    omega, amp, eps = wave_components(dist.spectrum, dist.n_components, rng,
                                       dist.spectrum.frequency_range())
    w_e = encounter_frequency(omega, dist.speed_m_s, dist.heading_rad)
    f = dist.rao(omega, dist.speed_m_s, dist.heading_rad)
    comps = [(float(w), float(a * abs(c)), float(np.angle(c) + e))
             for w, a, c, e in zip(w_e, amp, f, eps, strict=True)]
    return [sum(a * math.cos(w * (i * step) + ph) for w, a, ph in comps)
            for i in range(n_samples)]


def baseline_run(scenario, seed, pure_waves=True):
    """One run as a plain scalar Python loop; returns (yaw RMSE deg, rudder RMSE deg).

    With ``pure_waves`` the wave moment is synthesised in plain Python too (the
    straightforward baseline, like for like with (a), which includes the waves); without,
    it comes from the library's vectorised synthesis and only the loop is scalar.
    """
    sim = scenario.simulation
    dt, n = sim.dt_s, sim.n_steps
    if pure_waves:
        d = pure_python_waves(scenario, seed, 0.5 * dt, 2 * n + 1)
    else:
        d = scenario.disturbance().realise(0.5 * dt, 2 * n + 1, generator(seed, "waves"))
        d = d.moment_Nm.tolist()
    con = scenario.controller("smc_ndo")
    a1, a2, a3, a4 = (con.design.a1, con.design.a2, con.design.a3, con.design.a4)
    k, phi, h1, h2, eta0, lam = con.k, con.phi, con.h1, con.h2, con.eta0, con.ndo_gain
    sm = scenario.steering_machine()
    dmax, rmax, db, tc = (sm.max_angle_rad, sm.max_rate_rad_s, sm.dead_band_rad,
                          sm.effective_time_constant(dt))

    def f(r, delta, z, dd, dc):
        e = min(max(dc, -dmax), dmax) - delta
        if abs(e) < db:
            e = 0.0
        rate = min(max(e / tc, -rmax), rmax)
        r_dot = a1 * r + a2 * r * abs(r) + a3 * delta + a4 * dd
        z_dot = -lam * z + lam * (-(a1 + lam) / a4 * r - a2 / a4 * r * abs(r) - a3 / a4 * delta)
        return r_dot, r, rate, z_dot

    r = psi = delta = z = 0.0
    sum_psi = sum_delta = 0.0
    half = 0.5 * dt
    for step in range(n + 1):
        e_psi = math.pi - (math.pi - psi) % (2.0 * math.pi)
        s = h1 * r + h2 * e_psi
        d_hat = z + lam / a4 * r
        u = -k * r - a4 * d_hat - (eta0 / h1) * math.tanh(s / phi)
        dc = (u - a2 * r * abs(r)) / a3
        sum_psi += e_psi * e_psi
        sum_delta += delta * delta
        if step == n:
            break
        d0, dm, d1 = d[2 * step], d[2 * step + 1], d[2 * step + 2]
        k1 = f(r, delta, z, d0, dc)
        k2 = f(r + half * k1[0], delta + half * k1[2], z + half * k1[3], dm, dc)
        k3 = f(r + half * k2[0], delta + half * k2[2], z + half * k2[3], dm, dc)
        k4 = f(r + dt * k3[0], delta + dt * k3[2], z + dt * k3[3], d1, dc)
        r += dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        psi += dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        delta += dt / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
        delta = min(max(delta, -dmax), dmax)
        z += dt / 6.0 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
    return (math.degrees(math.sqrt(sum_psi / (n + 1))),
            math.degrees(math.sqrt(sum_delta / (n + 1))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--baseline-runs", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--runs-4dof", type=int, default=200)
    args = parser.parse_args()
    all_cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    if all_cpus:
        cpu = all_cpus[-1]
        os.sched_setaffinity(0, {cpu})
        print(f"pinned to CPU {cpu}; load average {os.getloadavg()[0]:.2f} "
              f"on {os.cpu_count()} CPUs")
    scenario = load_scenario("liu2019")
    steps = scenario.simulation.n_steps
    print(f"scenario liu2019: SMC+NDO, irregular waves (rao), "
          f"{scenario.simulation.duration_s:g} s at dt = {scenario.simulation.dt_s:g} s "
          f"({steps} steps)")

    start = time.perf_counter()
    batch(scenario.with_overrides(simulation={"duration_s": 1.0}), [0, 1])
    print(f"numba warm-up (compile or load from cache): {time.perf_counter() - start:.2f} s")

    seeds = list(range(args.runs))
    old_sea = scenario.with_overrides(sea={"synthesis": "random_in_bin"})
    results = {}
    for label, case in (("random_in_bin", old_sea), ("fft_grid", scenario)):
        walls, cpus = [], []
        for _ in range(args.repeats):
            w0, c0 = time.perf_counter(), time.process_time()
            metrics = batch(case, seeds)
            walls.append(time.perf_counter() - w0)
            cpus.append(time.process_time() - c0)
        rw, rc = args.runs * steps / min(walls), args.runs * steps / min(cpus)
        wave_wall, _ = best_of(args.repeats, lambda c=case: realise_disturbance(
            c, seeds, elevation=False))
        results[label] = rw, metrics
        print(f"(a) batch engine, {label} sea{' (before)' if label != 'fft_grid' else ''}: "
              f"{args.runs} runs in {min(walls):.3f} s wall (best of {args.repeats}; CPU "
              f"{min(cpus):.3f} s), waves ~{100 * wave_wall / min(walls):.0f} % of it: "
              f"{rw:.4g} run-steps/s wall, {rc:.4g} CPU")
    rw = results["fft_grid"][0]
    metrics = results["random_in_bin"][1]  # the baseline's waves
    sim = scenario.simulation
    scenario = old_sea

    loop_walls = []
    for _ in range(2):
        w0 = time.perf_counter()
        for s in range(args.baseline_runs):
            baseline_run(scenario, s, pure_waves=False)
        loop_walls.append(time.perf_counter() - w0)
    rl = args.baseline_runs * steps / min(loop_walls)
    print(f"(b') scalar RK4 loop alone (waves from the library's vectorised synthesis): "
          f"{args.baseline_runs} runs, {rl:.4g} run-steps/s -> batch is {rw / rl:.1f}x")
    n_pure = max(2, args.baseline_runs // 4)
    base_walls = []
    for _ in range(2):
        w0 = time.perf_counter()
        base = [baseline_run(scenario, s) for s in range(n_pure)]
        base_walls.append(time.perf_counter() - w0)
    bw = min(base_walls)
    rb = n_pure * steps / bw
    print(f"(b) pure-Python scalar RK4, waves included (summed component by component): "
          f"{n_pure} runs in {bw:.2f} s (best of 2): {rb:.4g} run-steps/s")
    yaw = np.array([b[0] for b in base])
    rudder = np.array([b[1] for b in base])
    n = n_pure
    agree = max(np.max(np.abs(yaw / metrics["yaw_deg"][:n] - 1)),
                np.max(np.abs(rudder / metrics["rudder_deg"][:n] - 1)))
    print(f"baseline vs batch metrics, largest relative difference: {agree:.2e}")

    # The 4-DOF plant with sway, roll and yaw wave forces, one core.
    seeds4 = list(range(args.runs_4dof))
    for label in ("random_in_bin", "fft_grid"):
        four = load_scenario("liu2019").with_overrides(vessel={"plant": "fourdof"},
                                                       sea={"synthesis": label})
        batch(four.with_overrides(simulation={"duration_s": 1.0}), [0, 1])
        w4, c4 = best_of(args.repeats, lambda f=four: batch(f, seeds4))
        w4_waves, _ = best_of(args.repeats, lambda f=four: realise_disturbance(
            f, seeds4, elevation=False))
        print(f"(a4) 4-DOF plant, sway/roll/yaw wave forces, {label} sea"
              f"{' (before)' if label != 'fft_grid' else ''}: {args.runs_4dof} runs in "
              f"{w4:.3f} s wall (CPU {c4:.3f} s), waves ~{100 * w4_waves / w4:.0f} % of it: "
              f"{args.runs_4dof * steps / w4:.4g} run-steps/s wall, "
              f"{args.runs_4dof * steps / c4:.4g} CPU")

    # Both cores: chunks of seeds in two processes, against one, same run.
    if len(all_cpus) >= 2:
        os.sched_setaffinity(0, set(all_cpus))
        os.environ["NUMBA_NUM_THREADS"] = str(len(all_cpus))
        # Two sizes: 4000 runs (about 1 s of one core) and 12000 (about 3 s, a campaign):
        # forking the two workers costs a fixed ~0.06 s, which the small one feels.
        base = replace(load_scenario("liu2019"), controllers={"smc_ndo": {}})
        simulate_scenario(base.with_overrides(simulation={"seeds": 2, "duration_s": 1.0}))
        for n_two in (max(args.runs, 4000), max(args.runs, 12000)):
            one = base.with_overrides(simulation={"seeds": n_two})
            w1, _ = best_of(args.repeats, lambda o=one: simulate_scenario(o, record="none"))
            w2, _ = best_of(args.repeats, lambda o=one: simulate_scenario(o, record="none",
                                                                         workers=2))
            print(f"(a2) simulate_scenario, {n_two} runs: 1 worker {w1:.3f} s, 2 workers "
                  f"{w2:.3f} s: {w1 / w2:.2f}x ({n_two * steps / w2:.4g} run-steps/s on "
                  f"{len(all_cpus)} CPUs)")
        os.sched_setaffinity(0, {cpu})

    # For context: the numpy path of the engine, vectorised over runs (waves excluded).
    n_ref = min(args.runs, 200)
    moments, _ = realise_batch(scenario.disturbance(), 0.5 * sim.dt_s, 2 * steps + 1,
                               [generator(s, "waves") for s in range(n_ref)], elevation=False)
    w0 = time.perf_counter()
    engine.simulate_batch(scenario.plant(), scenario.steering_machine(),
                          scenario.controller("smc_ndo"), moments, sim.dt_s, steps,
                          path="reference")
    re_ = n_ref * steps / (time.perf_counter() - w0)
    print(f"(c) for context, the engine's numpy path ({n_ref} runs, no waves): "
          f"{re_:.4g} run-steps/s")
    print(f"throughput_ratio={rw / rb:.1f} run_steps_per_s={rw:.0f}")


if __name__ == "__main__":
    main()
