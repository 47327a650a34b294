"""rsl_rl's VecEnv over phasesync.env.WalkEnv, and the training preset (docs/python.md).

    from phasesync.rsl_rl import WalkVecEnv, train_cfg, make_runner
    env = WalkVecEnv(num_envs=256, num_threads=2, seed=1)
    runner = make_runner(env, train_cfg())           # rsl_rl's OnPolicyRunner, GRU actor-critic
    runner.learn(1500)

The adapter follows the VecEnv contract of rsl_rl 2.x (rsl_rl/env/vec_env.py): torch tensors on
the CPU, the 139-D critic observation in ``extras["observations"]["critic"]``, the time-limit ends
in ``extras["time_outs"]`` (rsl_rl bootstraps them), episode statistics in ``extras["log"]``.
The curriculum progress follows the runner's iteration once ``make_runner`` (or
``attach_runner``) has connected them: progress = iteration / curriculum_iterations, as
phasesync-train's --curriculum-iterations. torch is imported with this module; rsl_rl only by
``make_runner``.
"""

import numpy as np
import torch

from . import env as psenv

# phasesync-train's defaults (train/ppo_trainer.cpp, Options), the paper's Section VII-A.
CURRICULUM_DEFAULTS = {"WFC": dict(learning_rate=1.5e-4, entropy_coef=0.004,
                                   curriculum_iterations=10000),
                       "ACC": dict(learning_rate=2e-4, entropy_coef=0.003,
                                   curriculum_iterations=5000)}


def train_cfg(curriculum="WFC", seed=1):
    """The OnPolicyRunner configuration of phasesync-train's defaults: GRU 256 and ELU MLPs
    512-256-128 for actor and critic, 24 steps per environment, 5 epochs of 4 minibatches, clip
    0.2, gamma 0.99, lambda 0.95, value coefficient 1, gradient norm 1, initial std 0.3, fixed
    learning rate, empirical normalization of both observations."""
    if curriculum not in CURRICULUM_DEFAULTS:
        raise ValueError(f"curriculum: '{curriculum}' is not WFC or ACC")
    d = CURRICULUM_DEFAULTS[curriculum]
    return {
        "seed": psenv.check_seed(seed),
        "num_steps_per_env": 24,
        "save_interval": 50,
        "empirical_normalization": True,
        "policy": {"class_name": "ActorCriticRecurrent", "actor_hidden_dims": [512, 256, 128],
                   "critic_hidden_dims": [512, 256, 128], "activation": "elu",
                   "rnn_type": "gru", "rnn_hidden_dim": 256, "rnn_num_layers": 1,
                   "init_noise_std": 0.3},
        "algorithm": {"class_name": "PPO", "num_learning_epochs": 5, "num_mini_batches": 4,
                      "clip_param": 0.2, "gamma": 0.99, "lam": 0.95, "value_loss_coef": 1.0,
                      "entropy_coef": d["entropy_coef"], "learning_rate": d["learning_rate"],
                      "max_grad_norm": 1.0, "use_clipped_value_loss": True,
                      "schedule": "fixed", "desired_kl": 0.01},
    }


class WalkVecEnv:
    """rsl_rl's VecEnv (registered as its virtual subclass by make_runner) over a WalkEnv.

    Keyword arguments go to phasesync.env.WalkEnv (num_envs, num_threads, seed, curriculum, ...).
    curriculum_iterations: iterations to full curriculum progress (default by curriculum as
    phasesync-train's: WFC 10000, ACC 5000).
    """

    device = torch.device("cpu")
    num_obs = psenv.ACTOR_OBSERVATION_DIM
    num_privileged_obs = psenv.CRITIC_OBSERVATION_DIM
    num_actions = psenv.ACTION_DIM

    def __init__(self, curriculum_iterations=None, **env_kwargs):
        curriculum = env_kwargs.get("curriculum", "WFC")
        if curriculum not in CURRICULUM_DEFAULTS:
            raise ValueError(f"curriculum: '{curriculum}' is not WFC or ACC")
        if curriculum_iterations is None:
            curriculum_iterations = CURRICULUM_DEFAULTS[curriculum]["curriculum_iterations"]
        if not (isinstance(curriculum_iterations, int) and curriculum_iterations > 0):
            raise ValueError(f"curriculum_iterations: expected a positive integer, got "
                             f"{curriculum_iterations!r}")
        self.curriculum_iterations = curriculum_iterations
        self.env = psenv.WalkEnv(**env_kwargs)
        self.num_envs = self.env.num_envs
        self.max_episode_length = self.env.max_episode_steps
        self.cfg = dict(env_kwargs, curriculum_iterations=curriculum_iterations)
        self._runner = None
        self._steps_per_iteration = 1
        self._start_iteration = None
        self._steps = 0
        self.iteration = 0
        self.curriculum_progress = float(env_kwargs.get("curriculum_progress", 0.0))
        self.history = []  # one dict per iteration: see _close_iteration
        self._reset_window()
        self._set_observations(*self.env.reset())

    # rsl_rl writes episode_length_buf when learn(init_at_random_ep_len=True); the simulator owns
    # the episode clock, so that write is refused instead of being silently ignored.
    @property
    def episode_length_buf(self):
        return self._episode_length

    @episode_length_buf.setter
    def episode_length_buf(self, value):
        raise ValueError("episode_length_buf: the simulator owns the episode clock; use "
                         "learn(init_at_random_ep_len=False)")

    def attach_runner(self, runner):
        """Drives the curriculum from runner's iteration (its num_steps_per_env steps each)."""
        self._runner = runner
        self._steps_per_iteration = int(runner.num_steps_per_env)
        self._start_iteration = None
        self._steps = 0

    def _set_observations(self, obs, info):
        self._obs = torch.as_tensor(obs, dtype=torch.float32)
        self._critic = torch.as_tensor(info["critic_obs"], dtype=torch.float32)
        self._episode_length = torch.as_tensor(info["episode_steps"], dtype=torch.long)

    def _extras(self):
        return {"observations": {"critic": self._critic}}

    def get_observations(self):
        return self._obs, self._extras()

    def reset(self):
        self._set_observations(*self.env.reset())
        return self.get_observations()

    def _update_curriculum(self):
        if self._runner is None:
            return
        if self._start_iteration is None:  # learn() started (or resumed) here
            self._start_iteration = int(self._runner.current_learning_iteration)
        iteration = self._start_iteration + self._steps // self._steps_per_iteration
        if iteration != self.iteration and self._window_steps:
            self._close_iteration()
        self.iteration = iteration
        self.curriculum_progress = min(1.0, iteration / self.curriculum_iterations)
        self.env.set_curriculum_progress(self.curriculum_progress)

    def step(self, actions):
        if not isinstance(actions, torch.Tensor):
            raise ValueError(f"actions: expected a torch.Tensor, got {type(actions).__name__}")
        if not actions.is_floating_point():
            raise ValueError(f"actions: expected floating-point values, got {actions.dtype}")
        a = self.env.check_actions(actions.detach().to("cpu", torch.float64).numpy())
        self._update_curriculum()
        obs, reward, terminated, truncated, info = self.env.step(a)
        self._steps += 1
        self._set_observations(obs, info)
        dones = terminated | truncated
        extras = self._extras()
        extras["time_outs"] = torch.as_tensor(truncated, dtype=torch.float32)
        extras["final_critic_obs"] = torch.as_tensor(info["final_critic_obs"],
                                                     dtype=torch.float32)
        extras["log"] = self._log(reward, info, terminated, truncated)
        return (self._obs, torch.as_tensor(reward, dtype=torch.float32),
                torch.as_tensor(dones, dtype=torch.long), extras)

    def _reset_window(self):
        self._window_steps = 0
        self._window_reward = 0.0
        self._window_episodes = []

    def _log(self, reward, info, terminated, truncated):
        """extras["log"]: this step's mean reward and, when episodes ended, their mean return,
        length, fall rate and each reward term's per-step mean ("/"-namespaced, rsl_rl's rule)."""
        self._window_steps += 1
        self._window_reward += float(np.mean(reward))
        log = {"/phasesync/step_reward": float(np.mean(reward))}
        ended = info["_episode"]
        if ended.any():
            ep = info["episode"]
            log["/phasesync/episode_return"] = float(ep["r"][ended].mean())
            log["/phasesync/episode_length"] = float(ep["l"][ended].mean())
            log["/phasesync/fall_rate"] = float(terminated[ended].mean())
            for name, v in ep["terms"].items():
                log[f"/phasesync/term_{name}"] = float(v[ended].mean())
            self._window_episodes.extend(zip(ep["r"][ended].tolist(), ep["l"][ended].tolist(),
                                             terminated[ended].tolist()))
        return log

    def _close_iteration(self):
        """One row of history: the iteration's mean step reward, its ended episodes' mean return,
        length and fall rate."""
        eps = self._window_episodes
        self.history.append({
            "iteration": self.iteration,
            "mean_reward": self._window_reward / self._window_steps,
            "episodes": len(eps),
            "episode_return": float(np.mean([e[0] for e in eps])) if eps else float("nan"),
            "episode_length": float(np.mean([e[1] for e in eps])) if eps else float("nan"),
            "fall_rate": float(np.mean([e[2] for e in eps])) if eps else float("nan"),
            "env_steps": self._window_steps * self.num_envs,
        })
        self._reset_window()

    def finish(self):
        """Closes the last iteration's history row (call after learn())."""
        if self._window_steps:
            self._close_iteration()
        return self.history

    def close(self):
        self.env.close()


def make_runner(env, cfg=None, device="cpu"):
    """rsl_rl's OnPolicyRunner on env, without a log directory (2.3.3 then calls
    store_code_state(None) in the first iteration unless disable_logs is set, and save() reads
    logger_type, which only a log directory sets: both are set here), seeded
    from cfg["seed"] and attached to env's curriculum. Save with runner.save(path)."""
    from rsl_rl.env import VecEnv
    from rsl_rl.runners import OnPolicyRunner
    VecEnv.register(WalkVecEnv)
    cfg = train_cfg() if cfg is None else cfg
    torch.manual_seed(cfg.get("seed", 1))
    runner = OnPolicyRunner(env, cfg, log_dir=None, device=device)
    runner.disable_logs = True
    runner.logger_type = "tensorboard"
    env.attach_runner(runner)
    return runner
