"""The dm_control wrapper against dm_control itself."""

import numpy as np
import pytest
from dm_control import suite

from ablate_rl.envs import TASKS, DMCEnv, make_env, make_vec_env
from ablate_rl.envs.dmc import episode_seed, suite_tasks


def raw_env(domain, task, seed):
    env = suite.load(domain, task, task_kwargs={"random": 0})
    env.task.random.seed(seed)
    return env


@pytest.mark.parametrize(
    "name",
    ["cartpole_swingup", "walker_run", "hopper_hop", "finger_spin", "ball_in_cup_catch", "manipulator_bring_ball"],
)
def test_flat_obs_and_steps_match_dm_control(name):
    """The study's tasks and others of the suite, chosen by name (image-shaped fields too)."""
    domain, task = suite_tasks()[name]
    ours = make_env(name, seed=7)
    raw = raw_env(domain, task, episode_seed(7, 0, 0, 0))
    obs = ours.reset()
    ts = raw.reset()
    flat = np.concatenate([np.asarray(v, np.float64).ravel() for v in ts.observation.values()])
    assert obs.dtype == np.float32 and obs.shape == (ours.obs_dim,)
    np.testing.assert_allclose(obs, flat.astype(np.float32))
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, ours.act_dim)
        o, r, term, trunc = ours.step(a)
        ts = raw.step(a)
        flat = np.concatenate([np.asarray(v, np.float64).ravel() for v in ts.observation.values()])
        np.testing.assert_allclose(o, flat.astype(np.float32))
        assert r == pytest.approx(ts.reward) and not term and not trunc


def test_actions_outside_limits_are_clipped():
    a, b = DMCEnv("cartpole", "swingup", 1), DMCEnv("cartpole", "swingup", 1)
    a.reset(), b.reset()
    oa, *_ = a.step(np.array([5.0]))
    ob, *_ = b.step(np.array([1.0]))
    np.testing.assert_array_equal(oa, ob)


def test_time_limit_is_a_truncation_not_a_termination():
    env = DMCEnv("cartpole", "balance", 0)
    env.reset()
    flags = [env.step(np.zeros(1))[2:] for _ in range(1000)]
    assert all(f == (False, False) for f in flags[:-1])
    assert flags[-1] == (False, True)


def test_vec_env_autoreset_final_obs_and_episode_seeds():
    envs = make_vec_env("cartpole_balance", 2, seed=3, stream=0)
    first = envs.reset().copy()
    assert not np.allclose(first[0], first[1])  # each env its own initial state
    for _ in range(1000):
        obs = envs.step(np.zeros((2, 1), np.float32))
    assert envs.truncated.all() and not envs.terminated.any() and envs.at_episode_start
    nxt = envs.next_obs_for_bootstrap()
    np.testing.assert_array_equal(nxt, envs.final_obs)
    assert not np.allclose(obs, envs.final_obs)  # obs is the reset obs of episode 2
    assert len(envs.drain_returns()) == 2
    # state restore replays the same reset
    again = make_vec_env("cartpole_balance", 2, seed=3, stream=0)
    np.testing.assert_array_equal(again.load_state_dict(envs.state_dict()), obs)


def test_train_and_eval_streams_differ():
    a = make_vec_env("cartpole_swingup", 1, seed=0, stream=0).reset()
    b = make_vec_env("cartpole_swingup", 1, seed=0, stream=1).reset()
    assert not np.allclose(a, b)


def test_unknown_task_names_the_allowed_ones():
    with pytest.raises(ValueError, match="cartpole_balance") as e:
        make_vec_env("pendulum", 1, 0, 0)
    assert "\n" not in str(e.value) and "env.name='pendulum'" in str(e.value)


def test_every_suite_task_has_one_name_and_the_study_tasks_keep_theirs():
    assert [f"{d}_{t}" for d, t in suite.ALL_TASKS] == list(suite_tasks())
    assert all(suite_tasks()[name] == dt for name, dt in TASKS.items())


def test_actions_in_unit_range_map_onto_a_suite_tasks_own_limits():
    """quadruped's limits are not [-1, 1]: -1 and 1 step as the raw env's minimum and maximum."""
    ours = make_env("quadruped_walk", seed=2)
    raw = raw_env("quadruped", "walk", episode_seed(2, 0, 0, 0))
    ours.reset(), raw.reset()
    spec = raw.action_spec()
    for a, raw_a in [
        (-np.ones(12), spec.minimum),
        (np.ones(12), spec.maximum),
        (np.zeros(12), 0.5 * (spec.minimum + spec.maximum)),
    ]:
        o, r, *_ = ours.step(a)
        ts = raw.step(raw_a)
        flat = np.concatenate([np.asarray(v, np.float64).ravel() for v in ts.observation.values()])
        np.testing.assert_allclose(o, flat.astype(np.float32))
        assert r == pytest.approx(ts.reward)


def test_mujoco_warnings_go_to_the_log_not_to_a_file_in_the_working_directory(tmp_path, monkeypatch, caplog):
    import mujoco

    from ablate_rl.envs.dmc import mujoco_warnings_to_log

    monkeypatch.chdir(tmp_path)
    mujoco_warnings_to_log()
    xml = '<mujoco><compiler settotalmass="1"/><worldbody><body><geom size="0.1"/></body></worldbody></mujoco>'
    with caplog.at_level("WARNING", logger="ablate_rl.mujoco"):
        mujoco.MjModel.from_xml_string(xml)  # a deprecated attribute: MuJoCo warns
    assert any("settotalmass" in r.getMessage() for r in caplog.records)
    assert not list(tmp_path.iterdir())  # no MUJOCO_LOG.TXT
