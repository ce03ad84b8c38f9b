"""sharewalk/SharedControl-v0 (issue 18, item 1): Gymnasium's checker, the vector env
against SyncVectorEnv of single envs, seeding, the simulator as oracle, bad actions."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import SyncVectorEnv

import sharewalk
import sharewalk.envs as E
from sharewalk.envs.core import OBSERVATION_FIELDS
from sharewalk.errors import InputError


def scenario(vehicle="unicycle", user="drift", duration=2.0, **extra):
    data = {"sim": {"duration_s": duration, "seed": 1},
            "path": {"waypoints": [[0, 0], [4, 1], [8, 0]]},
            "vehicle": {"model": vehicle, "pose": [0.0, 0.3, 0.0]},
            "user": {"model": user, "sigma_radps": 0.3} if user == "drift" else {"model": user},
            "controller": {"strategy": "none"},
            "map": {"obstacles": [[[3.0, 1.9], [5.0, 1.9], [5.0, 2.6], [3.0, 2.6]]]}}
    data.update(extra)
    return data


def braked():
    data = scenario("braked", "haptic_responsive", duration=3.0)
    data["user"] = {"model": "haptic_responsive", "sigma_radps": 0.3}
    return data


@pytest.mark.slow
@pytest.mark.parametrize("make", [lambda: scenario("unicycle"), lambda: scenario("diff_drive"), braked, lambda: None],
                         ids=["unicycle", "diff_drive", "braked", "demo"])
def test_gymnasium_env_checker_passes(make):
    env = gym.make(E.ENV_ID, scenario=make())
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (len(OBSERVATION_FIELDS),)


def test_action_spaces_follow_what_the_walker_can_do():
    assert isinstance(E.SharedControlEnv(braked()).action_space, gym.spaces.MultiDiscrete)
    env = E.SharedControlEnv(scenario("diff_drive"), params={"omega_max_radps": 0.8})
    assert isinstance(env.action_space, gym.spaces.Box)
    np.testing.assert_allclose(env.action_space.low, [0.0, -1.0])
    np.testing.assert_allclose(env.action_space.high, [1.0, 1.0])
    command, _, bad = env.core.command(np.array([[1.0, -0.5]]))  # u = -0.5: half of omega_max
    assert command.omega[0] == pytest.approx(-0.4) and not bad[0]


def test_steering_walkers_and_bad_env_keys_are_input_errors():
    data = sharewalk.sim.scenario.read_scenario_file("scenarios/variable_stiffness_section_7_5.toml")
    with pytest.raises(InputError, match="vehicle.model"):
        E.SharedControlEnv(data)
    with pytest.raises(InputError, match="env.frame_skip"):
        E.SharedControlEnv(scenario(), params={"frame_skip": 0})
    with pytest.raises(InputError, match="env.reward.bogus"):
        E.SharedControlEnv({**scenario(), "env": {"reward": {"bogus": 1}}})


def _rollout(env, actions, steps):
    out = []
    obs, _ = env.reset(seed=7)
    out.append(obs)
    for k in range(steps):
        obs, rew, term, trunc, _ = env.step(actions[k])
        out.append((obs, rew, term, trunc))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("make", [lambda: scenario("diff_drive", duration=0.7), lambda: {**braked(), "sim": {
    "duration_s": 0.7, "seed": 1, "actuation_delay_s": 0.05}}], ids=["diff_drive", "braked_delayed"])
def test_vector_env_equals_sync_vector_env_of_single_envs_through_autoresets(make):
    """A batch of N is N single runs: the same seeds and actions give the same
    observations, rewards and episode ends, across next-step autoresets (episodes of
    0.7 s = 100 steps, run for 260 steps)."""
    n, steps = 3, 260
    vec = E.SharedControlVectorEnv(n, make())
    sync = SyncVectorEnv([lambda: E.SharedControlEnv(make()) for _ in range(n)])
    rng = np.random.default_rng(0)
    actions = np.stack([vec.action_space.sample() for _ in range(steps)])
    actions = rng.permutation(actions)  # any actions, the same for both
    a, b = _rollout(vec, actions, steps), _rollout(sync, actions, steps)
    np.testing.assert_array_equal(a[0], b[0])
    ends = 0
    for (oa, ra, ta, ua), (ob, rb, tb, ub) in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(ta, tb)
        np.testing.assert_array_equal(ua, ub)
        ends += int((ta | ua).sum())
    assert ends >= 2 * n  # every walker went through at least two episodes


def test_reset_with_a_seed_is_reproducible_and_seeds_differ():
    env = E.SharedControlEnv(scenario())
    idle = np.array([0.0, 0.0], dtype=np.float32)

    def walk(seed):
        env.reset(seed=seed)
        return np.array([env.step(idle)[0] for _ in range(40)])

    np.testing.assert_array_equal(walk(3), walk(3))
    assert not np.array_equal(walk(3), walk(4))  # another user's drift


def test_an_idle_agent_is_the_simulator_with_the_user_alone():
    """§2.2 oracle: with the robot passive the walker goes where the simulated user takes
    it; the core's poses equal the simulator's log of the same scenario and seed (strategy
    none), step by step."""
    data = scenario("unicycle", duration=1.0)
    parsed = sharewalk.parse_scenario(data)
    result = sharewalk.simulate(parsed, seed=11)
    core = E.SharedControlCore(parsed, 1)
    core.reset(None, [11])
    steps = len(result.log["x"]) - 1
    for k in range(1, steps + 1):
        core.step(np.zeros((1, 2)))
        np.testing.assert_allclose(core._w.plant.x, result.log["x"][k], rtol=0, atol=1e-12)
        np.testing.assert_allclose(core._w.plant.y, result.log["y"][k], rtol=0, atol=1e-12)


def test_a_braked_agent_turns_the_walker_about_the_blocked_wheel():
    """(5.1): blocking the right wheel (brake -1) gives omega = -v / R."""
    core = E.SharedControlCore(sharewalk.parse_scenario(scenario("braked", "straight")), 1)
    core.reset(None, [0])
    core.step(np.array([[1, 1]]))  # nothing: the walker goes straight
    obs, *_ = core.step(np.array([[0, 1]]))  # block the right wheel
    v, omega = obs[0, OBSERVATION_FIELDS.index("v")], obs[0, OBSERVATION_FIELDS.index("omega")]
    semi_axle = core.scenario.walker.geometry.semi_axle
    assert omega == pytest.approx(-v / semi_axle, rel=1e-6)
    assert obs[0, OBSERVATION_FIELDS.index("authority")] == 1.0
    assert obs[0, OBSERVATION_FIELDS.index("brake")] == -1.0


def test_the_bracelet_is_felt_after_its_lag():
    """§3.1: a bracelet command is felt 55 ms later: 8 steps of 7 ms."""
    core = E.SharedControlCore(sharewalk.parse_scenario(braked()), 1)
    core.reset(None, [0])
    felt = []
    for _ in range(10):
        obs, *_ = core.step(np.array([[1, 2]]))  # vibrate the left bracelet
        felt.append(obs[0, OBSERVATION_FIELDS.index("bracelet")])
    assert core.lag_steps == 8
    assert felt == [0.0] * 8 + [1.0, 1.0]


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.5, np.inf], [1.5, 0.0], [-0.1, 0.0], [1.0, 1.01]])
def test_an_invalid_action_releases_the_walker_and_is_counted(bad):
    env = E.SharedControlEnv(scenario())
    env.reset(seed=0)
    obs, reward, *_, info = env.step(np.array(bad))
    assert np.isfinite(obs).all() and np.isfinite(reward)
    assert obs[OBSERVATION_FIELDS.index("authority")] == 0.0
    assert info["invalid_action"] is True
    assert env.core.episode_metrics()["invalid_actions"][0] == 1


def test_the_reward_integrates_the_thesis_metrics():
    """The sum of rewards of an idle episode without contact is -(mean |l_y|) T (no
    authority, no hand-over), plus the goal bonus if it arrived."""
    data = scenario("unicycle", "straight", duration=1.0)
    data["map"] = {"obstacles": []}
    env = E.SharedControlEnv(data)
    env.reset(seed=0)
    total, done, info = 0.0, False, {}
    while not done:
        _, r, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        total += r
        done = term or trunc
    ep = info["episode"]
    assert ep["collisions"] == 0 and ep["interventions"] == 0
    expected = -ep["mean_abs_lateral_error_m"] * ep["duration_s"] + (10.0 if ep["completed"] else 0.0)
    assert total == pytest.approx(expected, rel=1e-9)


def test_frame_skip_holds_the_action():
    data = scenario("unicycle", duration=1.0)
    one = E.SharedControlEnv(data)
    ten = E.SharedControlEnv(data, params={"frame_skip": 10})
    one.reset(seed=5)
    ten.reset(seed=5)
    a = np.array([1.0, 0.4], dtype=np.float32)
    for _ in range(10):
        o1, *_ = one.step(a)
    o10, *_ = ten.step(a)
    np.testing.assert_array_equal(o1, o10)


@pytest.mark.slow
def test_policies_run_episodes_on_the_vector_env():
    vec = E.SharedControlVectorEnv(4, scenario("unicycle", duration=1.0))
    for name in ("threshold", "random"):
        records = E.run_episodes(vec, E.policy_for(name, vec.core, vec.single_action_space), 6, seed=1)
        assert len(records) == 6
        for r in records:
            assert np.isfinite(r["return"]) and r["duration_s"] > 0


def test_gym_make_vec_uses_the_batched_env():
    envs = gym.make_vec(E.ENV_ID, num_envs=5, scenario=scenario())
    assert isinstance(envs, E.SharedControlVectorEnv)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (5, len(OBSERVATION_FIELDS))
