"""The learning environments: the one-step stepper, the Gymnasium environments, the vector
environment and its autoreset, and any policy judged as a controller.

The stepper is checked against the engine (the SMC law as a policy reproduces
``simulate_batch``'s series to 1e-12), the environments against ``seapilot.simulate``
(the same sea, bit for bit) and against Gymnasium's own ``SyncVectorEnv`` (the vector
environment, autoreset included), the policy controller against the SMC's Table 2 row.
"""

import math
import warnings

import numpy as np
import pytest

import seapilot
from seapilot.control.policy import ObservationSpec, PolicyController, check_actions
from seapilot.errors import ConfigError
from seapilot.sim.engine import PurePythonWarning, simulate_batch
from seapilot.sim.stepper import step, step_reference, stepper
from seapilot.studies.runner import realise_disturbance

gym = pytest.importorskip("gymnasium", reason="the environments need the optional gymnasium "
                                              "package (pip install \".[gym]\" in the "
                                              "seapilot folder)")
import seapilot.envs  # noqa: E402  (registers the ids; needs gymnasium)
from seapilot.envs import HeadingEnv, HeadingVectorEnv  # noqa: E402

SCENARIO = seapilot.load_scenario("liu2019")
SHORT = {"simulation": {"duration_s": 3.0}}
ONE_CHANGE = {"heading_changes_deg": [10.0], "change_times_s": [1.0]}


def smc_policy(spec: ObservationSpec, smc):
    """The SMC law (eq. 18) read back from an observation: a batched policy."""
    def policy(obs):
        obs = np.atleast_2d(obs)
        e = obs[:, 0] * spec.heading_limit_rad
        r = obs[:, 1] * spec.yaw_rate_scale_rad_s
        delta = obs[:, 2] * spec.max_rudder_rad
        r_d = obs[:, 3] * spec.yaw_rate_scale_rad_s
        a_d = obs[:, 4] * spec.acceleration_scale_rad_s2
        # heading_error(psi, psi_d) = e, so psi = e with psi_d = 0 gives the same s.
        dc, _ = smc.command(r, e, delta, None, 0.0, r_d, a_d)
        return np.clip(dc / spec.max_rudder_rad, -1.0, 1.0)[:, None]

    return policy


# ---------------------------------------------------------------------------------------
# The stepper
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize(("time_constant_s", "rtol"), [(0.8, 1e-12), (0.0, 1e-9)])
def test_stepping_the_smc_law_reproduces_simulate_batch(time_constant_s, rtol):
    """Bit for bit the engine's numpy loop; the compiled loop to 1e-12 relative (to 1e-9
    with the ideal servo, whose dead band turns the engine's own compiled-vs-numpy
    rounding differences of 1e-16 into about 1e-10 over 120 s)."""
    s = SCENARIO.with_overrides(simulation={"duration_s": 120.0},
                                steering={"time_constant_s": time_constant_s})
    n, dt = s.simulation.n_steps, s.simulation.dt_s
    seeds = [0, 7]
    moments, _ = realise_disturbance(s, seeds, elevation=False)
    plant, steering, smc = s.plant(), s.steering_machine(), s.controller("smc")
    batch = simulate_batch(plant, steering, smc, moments, dt, n, seeds=seeds)
    numpy_loop = simulate_batch(plant, steering, smc, moments, dt, n, seeds=seeds,
                                path="reference")
    stp = stepper(plant, steering, dt)
    for advance in (step, step_reference):
        x, delta = np.zeros((2, 2)), np.zeros(2)
        k, on = np.zeros(2, dtype=np.int64), np.ones(2, dtype=bool)
        series = {"yaw_rad": np.zeros((2, n + 1)), "yaw_rate_rad_s": np.zeros((2, n + 1)),
                  "rudder_rad": np.zeros((2, n + 1))}
        for i in range(n + 1):
            series["yaw_rad"][:, i], series["yaw_rate_rad_s"][:, i] = x[1], x[0]
            series["rudder_rad"][:, i] = delta
            if i < n:
                dc = smc.command(x[0], x[1], delta, np.zeros((0, 2)), 0.0, 0.0, 0.0)[0]
                advance(stp, x, delta, dc, moments, k, on)
        for name, got in series.items():
            np.testing.assert_array_equal(got, numpy_loop.signals[name])
            ref = batch.signals[name]
            assert np.abs(got - ref).max() <= rtol * np.abs(ref).max(), (advance.__name__,
                                                                          name)
        assert k.tolist() == [n, n]


def test_compiled_step_equals_its_numpy_reference_and_leaves_inactive_ships():
    rng = np.random.default_rng(1)
    s = SCENARIO.with_overrides(steering={"dead_band_deg": 0.0})
    stp = stepper(s.plant(), s.steering_machine(), 0.1)
    n = 64
    state = [rng.normal(0, 0.05, n), rng.normal(0, 0.3, n), rng.uniform(-0.4, 0.4, n)]
    exc = rng.normal(0, 5e5, (n, 41))
    command = rng.uniform(-0.6, 0.6, n)
    k0 = rng.integers(0, 20, n)
    active = rng.random(n) < 0.8
    out = []
    for advance in (step, step_reference):
        x, delta = np.stack([state[0], state[1]]), state[2].copy()
        k = k0.copy()
        advance(stp, x, delta, command, exc, k, active)
        out.append((x[0], x[1], delta, k))
    for a, b in zip(out[0][:3], out[1][:3], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(out[0][3], k0 + active)
    np.testing.assert_array_equal(out[0][0][~active], state[0][~active])
    assert np.all(np.abs(out[0][2]) <= math.radians(25.0))


def test_stepping_the_fourdof_ship_with_the_smc_law_reproduces_simulate_batch():
    s = SCENARIO.with_overrides(simulation={"duration_s": 30.0}, vessel={"plant": "fourdof"})
    n, dt = s.simulation.n_steps, s.simulation.dt_s
    seeds = [0, 7]
    moments, _ = realise_disturbance(s, seeds, elevation=False)
    plant, steering, smc = s.plant(), s.steering_machine(), s.controller("smc")
    batch = simulate_batch(plant, steering, smc, moments, dt, n, seeds=seeds)
    numpy_loop = simulate_batch(plant, steering, smc, moments, dt, n, seeds=seeds,
                                path="reference")
    stp = stepper(plant, steering, dt)
    for advance in (step, step_reference):
        x, delta = plant.initial_state(2), np.zeros(2)
        k, on = np.zeros(2, dtype=np.int64), np.ones(2, dtype=bool)
        yaw, roll = np.zeros((2, n + 1)), np.zeros((2, n + 1))
        for i in range(n + 1):
            yaw[:, i], roll[:, i] = x[5], x[4]
            if i < n:
                dc = smc.command(x[3], x[5], delta, np.zeros((0, 2)), 0.0, 0.0, 0.0)[0]
                advance(stp, x, delta, dc, moments, k, on)
        for name, got in (("yaw_rad", yaw), ("roll_rad", roll)):
            np.testing.assert_array_equal(got, numpy_loop.signals[name])
            ref = batch.signals[name]
            assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max(), name


def test_stepper_takes_a_plant_with_a_kernel_spec_and_steps_a_library_ship():
    with pytest.raises(TypeError, match="kernel spec"):
        stepper(object(), SCENARIO.steering_machine(), 0.1)
    s = SCENARIO.with_overrides(vessel={"model": "mariner"}, sea={"moment": "wave_shaped"})
    plant = s.plant()
    stp = stepper(plant, s.steering_machine(), 0.1)
    x, delta = plant.initial_state(3), np.zeros(3)
    ref_x, ref_delta = x.copy(), delta.copy()
    rng = np.random.default_rng(3)
    exc = rng.normal(0, 1e5, (3, 3, 21))
    command = np.array([0.1, -0.2, 0.3])
    k, k_ref, on = np.zeros(3, dtype=np.int64), np.zeros(3, dtype=np.int64), np.ones(3, bool)
    for _ in range(10):
        step(stp, x, delta, command, exc, k, on)
        step_reference(stp, ref_x, ref_delta, command, exc, k_ref, on)
    np.testing.assert_allclose(x, ref_x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(delta, ref_delta, rtol=1e-12, atol=1e-15)
    assert k.tolist() == [10, 10, 10] and np.all(x != plant.initial_state(3))


def test_compiled_outcome_equals_the_numpy_observation_and_reward():
    """Course changing with noisy sensors: the one-pass kernel against the numpy forms."""
    from seapilot.envs.task import HeadingTask

    task = HeadingTask.build("course_change", "changing",
                             {"sensors": {"heading_noise_deg": 0.5, "yaw_rate_bias_deg_s": 0.1}},
                             heading_limit_deg=5.0)
    rng = np.random.default_rng(2)
    n = 200
    episodes = task.realise(range(n))
    k = rng.integers(1, task.n_steps + 1, n)
    k[:3] = task.n_steps
    r = rng.normal(0, 0.02, n)
    psi = task.reference_heading_rad[k] + rng.normal(0, 0.08, n)
    psi[:3] = 0.0  # on the last step's order: truncated, not terminated
    delta, before = rng.uniform(-0.4, 0.4, n), rng.uniform(-0.4, 0.4, n)
    obs, reward, terminated, truncated = task.outcome(
        r, psi, delta, before, k, episodes.heading_error_rad, episodes.yaw_rate_error_rad_s)
    want_obs = task.observe(r, psi, delta, k, episodes.heading_error_rad,
                            episodes.yaw_rate_error_rad_s)
    want_reward, want_end = task.reward(psi, before, delta, k)
    np.testing.assert_allclose(obs, want_obs, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(reward, want_reward, rtol=1e-14)
    np.testing.assert_array_equal(terminated, want_end)
    np.testing.assert_array_equal(truncated, (k == task.n_steps) & ~want_end)
    assert 0 < terminated.sum() < n and truncated.any()


# ---------------------------------------------------------------------------------------
# The environments
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("env_id", seapilot.envs.ENV_IDS)
def test_env_checker_passes(env_id):
    from gymnasium.utils.env_checker import check_env

    overrides = {"simulation": {"duration_s": 20.0}}
    if "Changing" in env_id:
        overrides["reference"] = ONE_CHANGE
    env = gym.make(env_id, render_mode="rgb_array", overrides=overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker's warnings are failures too
        check_env(env.unwrapped, skip_render_check=False)
    frame = env.unwrapped.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8 and frame.std() > 0


NOISY = {"heading_noise_deg": 0.5, "yaw_rate_noise_deg_s": 0.1, "heading_bias_deg": 0.2}


@pytest.mark.parametrize(("plant", "sensors"), [("yaw1dof", {}), ("fourdof", {}),
                                                ("yaw1dof", NOISY)])
def test_reset_seed_gives_the_sea_and_the_run_of_simulate(plant, sensors):
    """The sea (and sensor errors) of seed k: the SMC law read from the observation
    steers the episode exactly as seapilot.simulate's SMC does on seed k."""
    s = SCENARIO.with_overrides(simulation={"duration_s": 60.0}, vessel={"plant": plant},
                                sensors=sensors)
    env = HeadingEnv(s)
    run = seapilot.simulate(s, "smc", seed=11)
    obs, info = env.reset(seed=11)
    assert info["seed"] == 11
    moments = env.unwrapped._episode.moments_Nm[0]
    yaw_moment = moments if moments.ndim == 1 else moments[-1]  # 4-DOF: sway, roll, yaw
    np.testing.assert_array_equal(yaw_moment[0::2], run.signals["wave_moment_Nm"])
    policy = smc_policy(env.observation_spec, s.controller("smc"))
    limit = env.observation_spec.heading_limit_rad
    seen = [obs[0] * limit]  # the heading the controller sees: measured with sensors
    rewards = []
    for _ in range(s.simulation.n_steps):
        obs, reward, terminated, truncated, _ = env.step(policy(obs)[0])
        seen.append(obs[0] * limit)
        rewards.append(reward)
    assert truncated and not terminated
    seen_ref = run.signals["measured_yaw_rad" if sensors else "yaw_rad"]
    np.testing.assert_allclose(seen, seen_ref, rtol=0, atol=1e-12 * np.abs(seen_ref).max())
    ref = run.signals["yaw_rad"]
    # The reward is the documented one: minus the squared heading error in units of 1 deg
    # plus the squared rudder rate over the rate limit.
    rate = np.diff(run.signals["rudder_rad"]) / 0.1 / math.radians(15.0)
    expected = -((ref[1:] / math.radians(1.0)) ** 2 + rate**2)
    np.testing.assert_allclose(rewards, expected, rtol=1e-9, atol=1e-12)


def test_the_same_seed_gives_the_same_episode():
    def episode(seed):
        env = gym.make("seapilot/CourseChanging-v0",
                       overrides={**SHORT, "reference": ONE_CHANGE})
        obs, _ = env.reset(seed=seed)
        actions = np.random.default_rng(0).uniform(-1, 1, (30, 1))
        out = [obs]
        for a in actions:
            obs, reward, terminated, truncated, _ = env.step(a)
            out.append(np.append(obs, reward))
            if terminated or truncated:
                break
        return np.concatenate(out)

    np.testing.assert_array_equal(episode(4), episode(4))
    assert not np.array_equal(episode(4), episode(5))


def test_a_reset_without_seed_draws_the_next_sea_from_the_generator():
    env = HeadingEnv(overrides=SHORT)
    a = env.reset(seed=2)[1]["seed"], env.reset()[1]["seed"]
    b = env.reset(seed=2)[1]["seed"], env.reset()[1]["seed"]
    assert a == b and a[0] == 2 and a[1] != 2


def _sync(n, seed, **kwargs):
    sync = gym.vector.SyncVectorEnv([lambda: HeadingEnv(**kwargs) for _ in range(n)])
    return sync, sync.reset(seed=seed)


@pytest.mark.parametrize("plant", ["yaw1dof", "fourdof"])
def test_vector_env_equals_single_envs_with_gymnasium_autoreset(plant):
    """N ships stepped together equal Gymnasium's SyncVectorEnv of single environments,
    through terminations, truncations and NEXT_STEP autoresets."""
    kwargs = dict(scenario="liu2019", overrides={"simulation": {"duration_s": 2.0},
                                                 "vessel": {"plant": plant}},
                  heading_limit_deg=0.3)
    n = 5
    vec = HeadingVectorEnv(n, **kwargs)
    sync, (sync_obs, sync_info) = _sync(n, 3, **kwargs)
    obs, info = vec.reset(seed=3)
    np.testing.assert_array_equal(info["seed"], [3, 4, 5, 6, 7])
    np.testing.assert_allclose(obs, sync_obs, rtol=0, atol=1e-12)
    rng = np.random.default_rng(5)
    ended = resets = 0
    for _ in range(70):
        actions = rng.uniform(-1, 1, (n, 1))
        got = vec.step(actions)
        want = sync.step(actions)
        for a, b in zip(got[:4], want[:4], strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
        ended += int((got[2] | got[3]).sum())
        if "seed" in got[4]:
            resets += int(got[4]["_seed"].sum())
            mask = got[4]["_seed"]
            assert want[4]["_seed"].tolist() == mask.tolist()
            np.testing.assert_array_equal(got[4]["seed"][mask], want[4]["seed"][mask])
    assert got[2].dtype == bool and got[1].dtype == np.float64
    assert ended >= 2 * n and resets >= n  # both kinds of ends and their resets happened


def test_autoreset_follows_next_step_semantics():
    vec = gym.make_vec("seapilot/CourseKeeping-v0", num_envs=3,
                       vectorization_mode="vector_entry_point",
                       overrides={"simulation": {"duration_s": 0.5}})
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs0, _ = vec.reset(seed=0)
    full = np.ones((3, 1))
    for i in range(5):
        obs, reward, terminated, truncated, info = vec.step(full)
        assert not terminated.any() and truncated.tolist() == [i == 4] * 3 and info == {}
    assert np.all(reward < 0) and np.all(obs[:, 2] > 0)
    # The next step ignores the actions, starts new seas, and says so.
    obs, reward, terminated, truncated, info = vec.step(np.full((3, 1), np.nan))
    np.testing.assert_array_equal(obs, obs0)  # at rest on the course again
    assert reward.tolist() == [0.0] * 3 and not (terminated | truncated).any()
    assert info["_seed"].all() and len(set(info["seed"].tolist()) | {0, 1, 2}) == 6
    obs, reward, *_ = vec.step(full)
    assert np.all(obs[:, 2] > 0)


# ---------------------------------------------------------------------------------------
# Any policy as a controller
# ---------------------------------------------------------------------------------------

def test_a_policy_copying_the_smc_reproduces_its_table2_row():
    s = SCENARIO.with_overrides(simulation={"seeds": 4})
    spec = ObservationSpec.for_steering(s.steering_machine())
    policy = PolicyController(smc_policy(spec, s.controller("smc")), spec, batched=True,
                              name="smc_copy")
    assert seapilot.check_component(policy, "controller").ok
    with pytest.warns(PurePythonWarning):
        copy = seapilot.simulate(s, policy, seeds=s.simulation.seed_list, record="none")
    smc = seapilot.simulate(s, "smc", seeds=s.simulation.seed_list, record="none")
    assert copy.controller == "smc_copy"
    for key in ("yaw_deg", "yaw_rate_deg_s", "rudder_deg", "rudder_rate_deg_s"):
        np.testing.assert_allclose(copy.metrics[key], smc.metrics[key], rtol=1e-12)


class Predictor:
    """A trained model in the Stable-Baselines3 style: predict returns (action, state)."""

    def predict(self, obs, deterministic=False):
        assert deterministic
        return np.clip(3.0 * obs[..., :1] + 2.0 * obs[..., 1:2], -1, 1), None


def test_a_model_with_predict_steers_and_is_judged_on_the_same_seeds():
    s = SCENARIO.with_overrides(simulation={"duration_s": 60.0, "seeds": 2})
    env = HeadingEnv(s)
    for batched in (False, True):
        ctl = env.policy_controller(Predictor(), batched=batched, name="p")
        with pytest.warns(PurePythonWarning):
            out = seapilot.simulate_scenario(s, ["smc", ctl], record="none")
        assert list(out) == ["smc", "p"] and out["p"].seeds == out["smc"].seeds
        assert np.all(out["p"].metrics["yaw_deg"] < 10.0)
    # The Table 2 statistics and the paired comparison take it like any controller.
    from seapilot.sim.metrics import paired_difference
    from seapilot.studies.reproduce import spread_csv, table2_from_results

    assert "\nyaw_deg,p," in spread_csv(table2_from_results(out))
    assert paired_difference(out["p"].metrics["yaw_deg"], out["smc"].metrics["yaw_deg"])["n"] == 2


# ---------------------------------------------------------------------------------------
# Bad arguments
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize(("kwargs", "field"), [
    ({"scenario": "no_such_scenario"}, "scenario"),
    ({"scenario": 3}, "scenario"),
    ({"overrides": {"simulation": {"controller_sampling": "stage"}}},
     "simulation.controller_sampling"),
    ({"overrides": {"sensors": {"observer": "wave_filter"}}}, "sensors.observer"),
    ({"scenario": "course_change"}, "reference.heading_changes_deg"),
    ({"heading_limit_deg": -1.0}, "heading_limit_deg"),
    ({"rudder_rate_weight": float("nan")}, "rudder_rate_weight"),
])
def test_bad_environment_arguments_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=f"^{field}: "):
        gym.make("seapilot/CourseKeeping-v0", **kwargs)
    with pytest.raises(ConfigError, match=f"^{field}: "):
        HeadingVectorEnv(2, **kwargs)


def test_bad_render_mode_and_vector_size():
    with pytest.raises(ConfigError, match="^render_mode: must be None or 'rgb_array'"):
        HeadingEnv(render_mode="human")
    with pytest.raises(ConfigError, match=r"^num_envs: must be an integer in \[1, "):
        HeadingVectorEnv(0)


@pytest.mark.parametrize(("action", "message"), [
    (np.zeros(2), r"action: must have shape \(1,\), got shape \(2,\)"),
    (np.array([np.nan]), "action: must be finite"),
    (np.array([1.5]), r"action: must lie in \[-1, 1\]"),
    ("left", "action: must be real numbers"),
])
def test_bad_actions_get_a_clear_error(action, message):
    env = HeadingEnv(overrides=SHORT)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))
    env.reset(seed=0)
    with pytest.raises(ConfigError, match=message):
        env.step(action)
    vec = HeadingVectorEnv(2, overrides=SHORT)
    vec.reset(seed=0)
    with pytest.raises(ConfigError, match=r"actions: must have shape \(2, 1\)"):
        vec.step(np.zeros((3, 1)))
    with pytest.raises(ConfigError, match="actions: must be finite"):
        vec.step(np.array([[0.0], [np.nan]]))


def test_a_policy_returning_a_bad_action_is_named():
    ctl = PolicyController(lambda obs: np.array([3.0]))
    with pytest.raises(ConfigError, match=r"policy action: must lie in \[-1, 1\]"):
        ctl.command(np.zeros(2), np.zeros(2), np.zeros(2), None, 0.0, 0.0, 0.0)
    with pytest.raises(ConfigError, match="policy: must be a callable"):
        PolicyController(42)
    assert check_actions(np.array([[0.5]]), (1,)).shape == (1,)
