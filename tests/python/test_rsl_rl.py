"""The round trip with rsl_rl 2.3.3 (../shared/vendor/rsl_rl-2.3.3, docs/python.md, "Training with
rsl_rl"): its own OnPolicyRunner and ActorCriticRecurrent GRU train three iterations on 16 of
phasesync's environments through phasesync.rsl_rl; the checkpoint converts with
tools/convert_rsl_rl_checkpoint.py; the header's RecurrentActor (phasesync.RecurrentActor, f32 and
f64) reproduces rsl_rl's actions to the converter's interop tolerances (1e-5 float, 1e-12 double);
phasesync-sim rollout --policy walks it. Skips, saying why, without the vendored rsl_rl or torch."""

import subprocess
import sys

import numpy as np
import pytest

import phasesync
from conftest import REPO
from phasesync import env as psenv

RSL_RL = REPO.parent / "shared" / "vendor" / "rsl_rl-2.3.3"
if not (RSL_RL / "rsl_rl" / "__init__.py").is_file():
    pytest.skip(f"rsl_rl 2.3.3 not found at {RSL_RL} (a clone without ../shared)",
                allow_module_level=True)
torch = pytest.importorskip("torch", reason="python3-torch is not installed")
sys.path.insert(0, str(RSL_RL))
from phasesync.rsl_rl import WalkVecEnv, make_runner, train_cfg  # noqa: E402

TOOL = REPO / "tools" / "convert_rsl_rl_checkpoint.py"
CLIP = psenv.WalkEnv().action_clip  # the environment's action bound, written into the policy


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    torch.set_num_threads(1)
    env = WalkVecEnv(num_envs=16, num_threads=1, seed=1)
    runner = make_runner(env, train_cfg(seed=1))
    runner.learn(3)
    out = tmp_path_factory.mktemp("rsl_rl")
    runner.save(str(out / "model_3.pt"))
    return env, runner, out


def test_three_iterations_ran_with_the_adapter(trained):
    env, runner, _ = trained
    history = env.finish()
    assert [h["iteration"] for h in history] == [0, 1, 2]
    assert all(h["env_steps"] == 16 * 24 for h in history)
    assert sum(h["episodes"] for h in history) > 0
    assert all(np.isfinite(h["mean_reward"]) for h in history)
    assert env.iteration == 2 and env.curriculum_progress == 2 / 10000  # WFC's 10000
    ckpt = torch.load(runner_checkpoint(trained), map_location="cpu")
    assert "memory_a.rnn.weight_ih_l0" in ckpt["model_state_dict"]
    assert "obs_norm_state_dict" in ckpt


def runner_checkpoint(trained):
    return trained[2] / "model_3.pt"


@pytest.fixture(scope="module")
def converted(trained):
    out = trained[2]
    for dtype in ("f32", "f64"):
        r = subprocess.run([sys.executable, str(TOOL), str(runner_checkpoint(trained)),
                            str(out / f"policy_{dtype}.safetensors"), "--activation", "elu",
                            "--action-clip", str(CLIP), "--dtype", dtype],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert f"action_clip {CLIP:g}" in r.stdout and "GRU 256" in r.stdout, r.stdout
    return out


def rsl_rl_actions(trained, observations, dtype):
    """rsl_rl's own inference path (EmpiricalNormalization, ActorCriticRecurrent.act_inference)
    rebuilt from the saved checkpoint, from a zero GRU state, in dtype, clipped to the bound the
    environment applied during training."""
    from rsl_rl.modules import ActorCriticRecurrent, EmpiricalNormalization
    ckpt = torch.load(runner_checkpoint(trained), map_location="cpu")
    kwargs = {k: v for k, v in train_cfg()["policy"].items() if k != "class_name"}
    policy = ActorCriticRecurrent(70, 139, 6, **kwargs)
    policy.load_state_dict(ckpt["model_state_dict"])
    normalizer = EmpiricalNormalization(shape=[70])
    normalizer.load_state_dict(ckpt["obs_norm_state_dict"])
    policy, normalizer = policy.to(dtype).eval(), normalizer.to(dtype).eval()
    with torch.inference_mode():
        got = [policy.act_inference(normalizer(torch.as_tensor(o[None, :], dtype=dtype)))[0]
               for o in observations]
    return np.clip(torch.stack(got).numpy().astype(np.float64), -CLIP, CLIP)


def test_header_actor_matches_rsl_rl(trained, converted):
    out = trained[2]
    # Observations of a walk driven by the converted actor itself, two episodes' starts.
    actor = phasesync.RecurrentActor(str(out / "policy_f64.safetensors"))
    assert actor.action_clip == CLIP
    env = psenv.WalkEnv(num_envs=1, seed=3)
    obs, _ = env.reset()
    observations = []
    for _ in range(90):
        observations.append(obs[0].copy())
        obs, *_ = env.step(actor.act(obs[0])[None, :])
    worst = {}
    for dtype, mod, tdtype, tol in (("f32", phasesync.f32, torch.float32, 1e-5),
                                    ("f64", phasesync, torch.float64, 1e-12)):
        header = mod.RecurrentActor(str(out / f"policy_{dtype}.safetensors"))
        got = np.array([header.act(o) for o in observations])
        want = rsl_rl_actions(trained, observations, tdtype)
        worst[dtype] = np.abs(got - want).max()
        assert worst[dtype] <= tol, (dtype, worst[dtype])
    assert np.abs(want).max() > 0.05  # the actions are not all near zero
    print(f"worst |header - rsl_rl|: float {worst['f32']:.1e}, double {worst['f64']:.1e}")


def test_phasesync_sim_rollout_walks_it(trained, converted, sim_exe, tmp_path):
    r = subprocess.run([sim_exe, "rollout", "--quiet", "--policy",
                        str(converted / "policy_f32.safetensors"), "--rule", "FC", "--length",
                        "3", "--seed", "1", "--threads", "1", "--out", str(tmp_path / "run")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr  # a fall is fine, an error is not
    rows = (tmp_path / "run" / "rollouts" / "rollout_FC.csv").read_text().splitlines()
    assert len(rows) > 2


def test_adapter_refuses_bad_input_and_changes_nothing():
    a = WalkVecEnv(num_envs=2, seed=4)
    b = WalkVecEnv(num_envs=2, seed=4)
    zeros = torch.zeros(2, 6)
    for bad, message in ((zeros[:, :5], r"actions: expected shape \(2, 6\)"),
                         (torch.zeros(2, 6, dtype=torch.int32), "actions: expected floating"),
                         (torch.full((2, 6), float("nan")), "actions: NaN or infinite"),
                         (np.zeros((2, 6)), "actions: expected a torch.Tensor")):
        with pytest.raises(ValueError, match=message):
            a.step(bad)
    with pytest.raises(ValueError, match="seed: "):
        WalkVecEnv(num_envs=2, seed=-3)
    with pytest.raises(ValueError, match="seed: "):
        train_cfg(seed=2**64)
    with pytest.raises(ValueError, match="curriculum_iterations"):
        WalkVecEnv(num_envs=2, curriculum_iterations=0)
    with pytest.raises(ValueError, match="episode_length_buf"):
        a.episode_length_buf = torch.zeros(2, dtype=torch.long)
    x, y = a.step(zeros), b.step(zeros)
    for u, v in zip(x[:3], y[:3]):
        assert torch.equal(u, v)
    assert torch.equal(x[3]["observations"]["critic"], y[3]["observations"]["critic"])


def test_adapter_contract_and_curriculum():
    env = WalkVecEnv(num_envs=3, seed=2, episode_length_s=0.2, curriculum_iterations=4)
    obs, extras = env.get_observations()
    assert obs.dtype == torch.float32 and obs.shape == (3, 70) and obs.device.type == "cpu"
    assert extras["observations"]["critic"].shape == (3, 139)
    assert env.max_episode_length == 12 and env.num_actions == 6

    class Runner:  # what the adapter reads of OnPolicyRunner
        num_steps_per_env = 5
        current_learning_iteration = 2  # a resumed run

    env.attach_runner(Runner())
    progress, ended_early = [], torch.zeros(3, dtype=torch.bool)
    for k in range(12):
        obs, rew, dones, extras = env.step(torch.zeros(3, 6))
        progress.append(env.curriculum_progress)
        assert rew.dtype == torch.float32 and rew.shape == (3,) and dones.dtype == torch.long
        assert set(extras) >= {"observations", "time_outs", "log", "final_critic_obs"}
        assert extras["observations"]["critic"].shape == (3, 139)
        assert (extras["time_outs"] <= dones).all()  # a time-out is an end, never the reverse
        if k < 11:
            ended_early |= dones.bool()
    # 12 steps = 0.2 s: every environment still in its first episode times out now.
    assert torch.equal(extras["time_outs"].bool() | ended_early, torch.ones(3, dtype=torch.bool))
    assert not extras["time_outs"][ended_early].any()
    assert progress == [0.5] * 5 + [0.75] * 5 + [1.0] * 2  # iterations 2, 3, 4 of 4
    assert env.iteration == 4


def test_the_example_runs_the_loop(sim_exe, tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, str(REPO / "examples" / "python" / "03_train_rsl_rl.py"),
                        "--rsl-rl", str(RSL_RL), "--envs", "8", "--threads", "1",
                        "--iterations", "1", "--length", "2", "--out", str(out), "--sim", sim_exe],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "iteration 0: mean step reward" in r.stdout
    assert (out / "policy.safetensors").is_file()
    assert (out / "rollout" / "rollouts" / "rollout_FC.csv").is_file()
