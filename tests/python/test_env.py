"""The Python environment over the Bullet simulator: Gymnasium-style reset/step with the 70-D
actor and 139-D critic observations, the 11 reward terms and the termination flags; driven by
the feed-through policy it replays `phasesync-sim rollout` for the same seed and start."""

import csv
import subprocess

import numpy as np
import pytest

import phasesync
from phasesync import env as psenv

SEED, START, CADENCE, LENGTH_S = 7, 0.3, 1.1, 2.0


def read_rollout(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    names = phasesync.JOINT_NAMES
    robot = np.array([[float(r[f"robot_{j}_deg"]) for j in names] for r in rows])
    action = np.array([[float(r[f"action_{j}"]) for j in names] for r in rows])
    torso = np.array([[float(r["torso_x_m"]), float(r["torso_z_m"])] for r in rows])
    return robot, action, torso


@pytest.mark.parametrize("engine", psenv.ENGINES)
def test_feed_through_rollout_matches_phasesync_sim(sim_exe, tmp_path, engine):
    subprocess.run([sim_exe, "rollout", "--harness", "--quiet", "--policy", "feed-through",
                    "--rule", "FC", "--warmup", "0", "--length", str(LENGTH_S), "--cadence",
                    str(CADENCE), "--start-phase", str(START), "--seed", str(SEED),
                    "--threads", "1", "--engine", engine, "--out", str(tmp_path)], check=True)
    robot, action, torso = read_rollout(tmp_path / "rollouts" / "rollout_FC.csv")
    steps = int(round(LENGTH_S * 60))
    assert len(robot) == steps

    # MuJoCo's limbs come within 1.5 cm of Bullet's here, but that crosses the training's 0.30 m
    # tracking rule at step 74 (docs/engines.md); the comparison is with the rollout, not the rule.
    env = psenv.WalkEnv(num_envs=1, harness=True, randomize=False, rule="FC", engine=engine,
                        early_termination=engine == "bullet")
    obs, info = env.reset(seed=SEED, options={"start_phase_cycles": START,
                                              "cadence_scale": CADENCE, "variant": 0})
    worst_q = worst_a = 0.0
    for k in range(steps):
        state = env.robot_state(0)
        q_deg = np.degrees(state["joint_position_rad"])
        worst_q = max(worst_q, np.abs(q_deg - robot[k]).max())
        np.testing.assert_allclose(q_deg, robot[k], rtol=1e-7, atol=1e-7)
        np.testing.assert_allclose([state["torso_x_m"], state["torso_z_m"]], torso[k],
                                   rtol=1e-7, atol=1e-9)
        a = psenv.feed_through_action(obs[0])
        worst_a = max(worst_a, np.abs(a - action[k]).max())
        np.testing.assert_allclose(a, action[k], rtol=1e-7, atol=1e-9)
        obs, reward, terminated, truncated, info = env.step(a[None, :])
        assert not terminated[0] and not truncated[0]
    # The CSV keeps 9 significant digits; the differences are that rounding, not dynamics.
    print(f"worst |env - phasesync-sim|: joints {worst_q:.2e} deg, actions {worst_a:.2e}")


def test_reset_step_signature_and_shapes():
    env = psenv.WalkEnv(num_envs=3, num_threads=1, randomize=True)
    obs, info = env.reset(seed=3)
    assert obs.shape == (3, 70) and info["critic_obs"].shape == (3, 139)
    assert np.isfinite(obs).all()
    total_reward = np.zeros(3)
    for _ in range(30):
        obs, reward, terminated, truncated, info = env.step(psenv.feed_through_action(obs))
        assert obs.shape == (3, 70) and reward.shape == (3,)
        assert terminated.dtype == bool and truncated.dtype == bool
        assert info["reward_terms"].shape == (3, len(psenv.REWARD_TERM_NAMES))
        np.testing.assert_allclose(info["reward_terms"].sum(axis=1), reward, rtol=1e-12)
        total_reward += reward
    assert (total_reward > 0).all()  # tracking kernels dominate while the robot follows
    # Same seed, same episode; another seed, another draw.
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_episode_end_flags():
    env = psenv.WalkEnv(num_envs=1, randomize=False, episode_length_s=0.5)
    obs, _ = env.reset(seed=1)
    flags = []
    for _ in range(31):
        obs, _, terminated, truncated, info = env.step(psenv.feed_through_action(obs))
        flags.append((bool(terminated[0]), bool(truncated[0]), int(info["episode_steps"][0])))
    assert flags[29] == (False, True, 0)  # step 30 = 0.5 s: truncated, reset inside step()
    assert flags[30][2] == 1


def test_bad_configuration():
    with pytest.raises(ValueError, match="rule"):
        psenv.WalkEnv(rule="RRC")
    with pytest.raises(ValueError, match="engine: 'ode' is not bullet or mujoco"):
        psenv.WalkEnv(engine="ode")
    with pytest.raises(ValueError, match="fixed_start"):
        psenv.WalkEnv().reset(options={"variant": 99})
