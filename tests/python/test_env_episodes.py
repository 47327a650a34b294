"""WalkEnv's episode semantics (docs/python.md, "Episodes"): final_obs / final_critic_obs equal,
bit for bit, the observations the C++ environment produces at the ending step when it does not
reset there (a twin run with early_termination=False and a longer time limit); terminated and
truncated follow the C++ end reasons and are never both set; the per-episode log adds up; the
spaces match the observations and the action clip; bad input is refused and changes nothing."""

import numpy as np
import pytest

from phasesync import env as psenv

N = 4


def drive(k):
    """The same open-loop actions for every run (independent of the observations, so twin runs
    stay in lockstep after a reset in one of them): hard enough for some falls."""
    return np.tile(np.sin(0.2 * k + np.arange(6))[None, :] * 3.0, (N, 1)) \
        * np.linspace(0.4, 1.0, N)[:, None]


def test_time_limit_final_obs_is_the_ending_step_observation():
    short = psenv.WalkEnv(num_envs=N, episode_length_s=0.5, early_termination=False, seed=5)
    long = psenv.WalkEnv(num_envs=N, episode_length_s=10.0, early_termination=False, seed=5)
    short.reset()
    long.reset()
    rewards = []
    for k in range(30):
        obs, reward, terminated, truncated, info = short.step(drive(k))
        lobs, lreward, _, _, linfo = long.step(drive(k))
        rewards.append(reward)
    assert truncated.all() and not terminated.any()
    assert (info["end_reason"] == psenv.END_REASONS.index("time_limit")).all()
    assert info["_final_obs"].all()
    np.testing.assert_array_equal(info["final_obs"], lobs)  # every bit
    np.testing.assert_array_equal(info["final_critic_obs"], linfo["critic_obs"])
    assert not np.array_equal(obs, lobs)  # the returned observation is the new episode's
    ep = info["episode"]
    assert info["_episode"].all() and (ep["l"] == 30).all()
    np.testing.assert_allclose(ep["r"], np.sum(rewards, axis=0), rtol=1e-12)
    terms = np.array([ep["terms"][name] for name in psenv.REWARD_TERM_NAMES]).T
    np.testing.assert_allclose(terms.sum(axis=1) * 30, ep["r"], rtol=1e-9)


def test_fall_final_obs_and_the_termination_split():
    ending = psenv.WalkEnv(num_envs=N, episode_length_s=1.0, seed=11)
    twin = psenv.WalkEnv(num_envs=N, episode_length_s=10.0, early_termination=False, seed=11)
    ending.reset()
    twin.reset()
    first_end = np.full(N, -1)
    falls = 0
    for k in range(60):
        _, _, terminated, truncated, info = ending.step(drive(k))
        tobs, _, tterm, ttrunc, tinfo = twin.step(drive(k))
        assert not (tterm.any() or ttrunc.any())  # the twin never ends within its 10 s
        assert not (terminated & truncated).any()
        reason = info["end_reason"]
        np.testing.assert_array_equal(terminated, np.isin(reason, [1, 2]))
        np.testing.assert_array_equal(truncated, reason == 3)
        np.testing.assert_array_equal(info["_final_obs"], reason != 0)
        for i in np.flatnonzero((reason != 0) & (first_end < 0)):
            first_end[i] = k
            np.testing.assert_array_equal(info["final_obs"][i], tobs[i])
            np.testing.assert_array_equal(info["final_critic_obs"][i], tinfo["critic_obs"][i])
            assert info["episode"]["l"][i] == k + 1
            if reason[i] == 1:
                falls += 1
                assert twin.robot_state(int(i))["fallen"]  # what the C++ fall rule saw
        assert (info["final_obs"][reason == 0] == 0).all()
    assert falls >= 1, f"no fall in 60 steps (first ends {first_end})"
    assert (first_end >= 0).all()


def test_spaces_and_metadata():
    env = psenv.WalkEnv(num_envs=3, action_clip=2.5)
    obs, info = env.reset(seed=2)
    mode = env.metadata["autoreset_mode"]  # AutoresetMode.SAME_STEP, or its value
    assert getattr(mode, "value", mode) == "SameStep"
    assert env.single_observation_space.shape == (70,)
    assert env.single_critic_observation_space.shape == (139,)
    assert env.observation_space.shape == obs.shape == (3, 70)
    assert env.critic_observation_space.shape == info["critic_obs"].shape == (3, 139)
    assert env.single_action_space.shape == (6,) and env.action_space.shape == (3, 6)
    assert (env.action_space.low == -2.5).all() and (env.action_space.high == 2.5).all()
    assert (env.single_action_space.high == 2.5).all()
    assert env.observation_space.contains(obs)
    assert env.critic_observation_space.contains(info["critic_obs"])
    a = env.action_space.sample()
    assert env.action_space.contains(a) and not env.action_space.contains(a + 5.0)
    if psenv.Box is not None:  # Gymnasium is importable: its own class
        assert type(env.action_space).__module__.startswith("gymnasium")


def twin_envs():
    a = psenv.WalkEnv(num_envs=2, seed=9)
    b = psenv.WalkEnv(num_envs=2, seed=9)
    a.reset()
    b.reset()
    return a, b


def assert_same_next_step(a, b):
    x = a.step(drive(0)[:2])
    y = b.step(drive(0)[:2])
    for u, v in zip(x[:4], y[:4]):
        np.testing.assert_array_equal(u, v)
    np.testing.assert_array_equal(x[4]["critic_obs"], y[4]["critic_obs"])
    np.testing.assert_array_equal(x[4]["episode_steps"], y[4]["episode_steps"])


@pytest.mark.parametrize("bad, message", [
    (np.zeros((2, 5)), r"actions: expected shape \(2, 6\), got \(2, 5\)"),
    (np.zeros(12), r"actions: expected shape \(2, 6\), got \(12,\)"),
    (np.zeros((2, 6), dtype=np.int64), "actions: expected floating-point values, got dtype int64"),
    (np.array([[0.0] * 6, [0.0] * 5 + [np.nan]]), r"actions: NaN or infinite .* \[1\]"),
    (np.full((2, 6), np.inf), r"actions: NaN or infinite .* \[0, 1\]"),
])
def test_bad_actions_are_refused_and_change_nothing(bad, message):
    a, b = twin_envs()
    with pytest.raises(ValueError, match=message):
        a.step(bad)
    assert_same_next_step(a, b)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, True, "3", None])
def test_bad_seeds_are_refused_and_change_nothing(seed):
    a, b = twin_envs()
    if seed is not None:
        with pytest.raises(ValueError, match="seed: "):
            a.reset(seed=seed)
    with pytest.raises(ValueError, match="seed: "):
        psenv.WalkEnv(seed=-1 if seed is None else seed)
    assert_same_next_step(a, b)


def test_the_largest_seed_is_accepted():
    env = psenv.WalkEnv(seed=2**64 - 1)
    obs, _ = env.reset(seed=np.uint64(2**64 - 1))
    assert np.isfinite(obs).all()
