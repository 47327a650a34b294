"""A Gymnasium-style environment over the project's Bullet simulator (docs/python.md).

``WalkEnv`` wraps the simulator's batched training environment (sim/include/phasesync_sim/
walk_env.hpp): N environments stepped together in C++ (its own threads, the GIL released).
It follows Gymnasium's vector API without depending on Gymnasium:

    obs, info = env.reset(seed=1)                       # obs: (N, 70) actor observation
    obs, reward, terminated, truncated, info = env.step(actions)   # actions: (N, 6)

``info`` holds ``critic_obs`` (N, 139), ``reward_terms`` (N, 11, named by
``REWARD_TERM_NAMES``) and ``episode_steps``. A finished environment resets itself inside
``step()`` and the observation returned is the new episode's: Gymnasium's same-step autoreset
(``metadata["autoreset_mode"]``), the rsl_rl / Isaac Lab convention. For the environments that
ended (mask ``info["_final_obs"]``), ``info["final_obs"]`` and ``info["final_critic_obs"]`` hold
the ending step's observations, ``info["end_reason"]`` why it ended (``END_REASONS``) and
``info["episode"]`` its return, length and each reward term's mean per step. ``terminated``
(a fall or the tracking-error rule, docs/training.md) and ``truncated`` (the time limit) are the
C++ environment's flags and never both set.
"""

import numbers

import numpy as np

from . import _core

if not _core.HAS_SIM:
    raise ImportError("phasesync was built without the simulator (PHASESYNC_BUILD_SIM=OFF)")

REWARD_TERM_NAMES = _core.REWARD_TERM_NAMES
ENGINES = _core.ENGINES  # the physics engines of this build (docs/engines.md)
ACTOR_OBSERVATION_DIM = _core.ACTOR_OBSERVATION_DIM
CRITIC_OBSERVATION_DIM = _core.CRITIC_OBSERVATION_DIM
ACTION_DIM = _core.NUM_JOINTS
# info["end_reason"] values, WalkEnv::EndReason in walk_env.hpp.
END_REASONS = ("none", "fall", "tracking", "time_limit")
SEED_MAX = 2**64 - 1  # the C++ seed is a std::uint64_t

try:  # the real spaces when Gymnasium is there; the same fields without it
    from gymnasium.spaces import Box
except ImportError:
    Box = None
try:  # Gymnasium 1.0 and later
    from gymnasium.vector import AutoresetMode
    AUTORESET_MODE = AutoresetMode.SAME_STEP
except ImportError:
    AUTORESET_MODE = "SameStep"  # gymnasium.vector.AutoresetMode.SAME_STEP.value


class _Box:
    """The fields of gymnasium.spaces.Box that trainers read, for when Gymnasium is absent."""

    def __init__(self, low, high, shape, dtype):
        self.shape, self.dtype = tuple(shape), np.dtype(dtype)
        self.low = np.full(self.shape, low, dtype=self.dtype)
        self.high = np.full(self.shape, high, dtype=self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype)
                and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    def sample(self, rng=None):
        rng = np.random.default_rng() if rng is None else rng
        low = np.where(np.isfinite(self.low), self.low, -1.0)
        high = np.where(np.isfinite(self.high), self.high, 1.0)
        return rng.uniform(low, high).astype(self.dtype)

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def make_box(low, high, shape, dtype=np.float64):
    if Box is not None:
        return Box(low=low, high=high, shape=tuple(shape), dtype=dtype)
    return _Box(low, high, shape, dtype)


def check_seed(seed):
    """A seed is an integer in [0, 2^64 - 1] (the simulator's std::uint64_t); else ValueError."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, numbers.Integral):
        raise ValueError(f"seed: expected an integer in [0, 2^64 - 1], got {seed!r}")
    if not 0 <= int(seed) <= SEED_MAX:
        raise ValueError(f"seed: {int(seed)} is outside [0, 2^64 - 1]")
    return int(seed)


class WalkEnv:
    """N simulated exoskeleton walks at 60 Hz (docs/training.md for rewards and curricula).

    num_envs, num_threads: batch size and the simulator's worker threads.
    harness: the test rig (body-weight support), as ``phasesync-sim --harness``.
    randomize: the domain randomization of Section VII-B (training); off = a clean simulator.
    rule: the synchronizer rule, "FC" (aligned clocks, the training default) or "HCA".
    action_clip: the bound of the actions before Eq. 7.
    curriculum, curriculum_progress: "WFC" or "ACC" and its progress in [0, 1].
    early_termination: False ends episodes only at the time limit (no fall or tracking rule).
    engine: the physics, "bullet" (the default, the shipped policy's) or "mujoco" (docs/engines.md).
    """

    metadata = {"autoreset_mode": AUTORESET_MODE, "render_modes": []}
    render_mode = None

    def __init__(self, num_envs=1, num_threads=1, harness=False, randomize=True, rule="FC",
                 episode_length_s=10.0, action_clip=_core.ACTION_CLIP, curriculum="WFC",
                 curriculum_progress=0.0, seed=1, early_termination=True, engine="bullet"):
        self._seed = check_seed(seed)
        self.num_envs = int(num_envs)
        self._kwargs = dict(num_envs=self.num_envs, num_threads=int(num_threads),
                            harness=bool(harness), randomize=bool(randomize), rule=rule,
                            episode_length_s=float(episode_length_s),
                            action_clip=float(action_clip), curriculum=curriculum,
                            curriculum_progress=float(curriculum_progress),
                            early_termination=bool(early_termination), engine=str(engine))
        self.action_clip = float(action_clip)
        self._start = None
        self._core = _core.CoreWalkEnv(seed=self._seed, fixed_start=None, **self._kwargs)
        self.max_episode_steps = max(1, round(self._kwargs["episode_length_s"] * 60.0))
        n = self.num_envs
        self.single_observation_space = make_box(-np.inf, np.inf, (ACTOR_OBSERVATION_DIM,))
        self.single_critic_observation_space = make_box(-np.inf, np.inf,
                                                        (CRITIC_OBSERVATION_DIM,))
        self.single_action_space = make_box(-self.action_clip, self.action_clip, (ACTION_DIM,))
        self.observation_space = make_box(-np.inf, np.inf, (n, ACTOR_OBSERVATION_DIM))
        self.critic_observation_space = make_box(-np.inf, np.inf, (n, CRITIC_OBSERVATION_DIM))
        self.action_space = make_box(-self.action_clip, self.action_clip, (n, ACTION_DIM))
        self._clear_episodes()

    def _clear_episodes(self):
        self._return = np.zeros(self.num_envs)
        self._term_sums = np.zeros((self.num_envs, len(REWARD_TERM_NAMES)))
        self._length = np.zeros(self.num_envs, dtype=np.int64)

    def reset(self, seed=None, options=None):
        """Starts a new episode in every environment.

        seed: reseeds every environment's random streams (from (seed, index)), as Gymnasium's.
        options: {"start_phase_cycles", "cadence_scale", "variant"} fixes every episode's start
            instead of the curriculum's draw (replaying a ``phasesync-sim rollout``); {} or None
            keeps the current choice, {"fixed_start": None} returns to the curriculum.
        Returns (actor_obs (N, 70), info).
        """
        # Validate and build first, assign after: a bad seed or start changes nothing.
        new_seed, new_start, rebuild = self._seed, self._start, False
        if seed is not None:
            new_seed, rebuild = check_seed(seed), True
        if options:
            if "fixed_start" in options and options["fixed_start"] is None:
                new_start = None
            else:
                new_start = (float(options.get("start_phase_cycles", 0.0)),
                             float(options.get("cadence_scale", 1.0)),
                             int(options.get("variant", 0)))
            rebuild = True
        if rebuild:
            self._core = _core.CoreWalkEnv(seed=new_seed, fixed_start=new_start, **self._kwargs)
            self._seed, self._start = new_seed, new_start
        self._clear_episodes()
        return self._core.reset()

    def check_actions(self, actions):
        """actions as a float64 (N, 6) array; ValueError naming the problem, before any change."""
        a = np.asarray(actions)
        if a.dtype.kind != "f":
            raise ValueError(f"actions: expected floating-point values, got dtype {a.dtype}")
        shapes = [(self.num_envs, ACTION_DIM)] + ([(ACTION_DIM,)] if self.num_envs == 1 else [])
        if a.shape not in shapes:
            raise ValueError(f"actions: expected shape {shapes[0]}"
                             f"{' or (6,)' if len(shapes) > 1 else ''}, got {a.shape}")
        a = a.astype(np.float64).reshape(self.num_envs, ACTION_DIM)
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
        if bad.size:
            raise ValueError(f"actions: NaN or infinite values in environments {bad.tolist()}")
        return a

    def step(self, actions):
        """One 60 Hz step of every environment; actions (N, 6) (or (6,) when N = 1), floats,
        finite; out of range values are clipped to the action clip by the simulator."""
        obs, reward, terminated, truncated, info = self._core.step(self.check_actions(actions))
        ended = terminated | truncated
        info["_final_obs"] = ended
        info["_final_critic_obs"] = ended
        self._return += reward
        self._term_sums += info["reward_terms"]
        return obs, reward, terminated, truncated, self._log_episodes(info, ended)

    def _log_episodes(self, info, ended):
        """info["episode"]: return "r", length "l" and per-step mean "terms" of each reward term
        for the episodes that ended (mask info["_episode"]); zero elsewhere."""
        length = np.where(ended, self._length + 1, 0)
        self._length = np.where(ended, 0, self._length + 1)
        episode = {"r": np.where(ended, self._return, 0.0), "l": length,
                   "terms": {name: np.where(ended, self._term_sums[:, k] / np.maximum(length, 1),
                                            0.0) for k, name in enumerate(REWARD_TERM_NAMES)}}
        self._return[ended] = 0
        self._term_sums[ended] = 0
        info["episode"], info["_episode"] = episode, ended
        return info

    def robot_state(self, env=0):
        """The true joint positions/velocities and torso x, z, pitch of one environment."""
        return self._core.robot_state(env)

    def set_curriculum_progress(self, progress):
        self._core.set_curriculum_progress(float(progress))

    def close(self):
        self._core = None


def feed_through_action(actor_obs, action_clip=_core.ACTION_CLIP):
    """The feed-through policy of sim/include/phasesync_sim/control/policy.hpp: a = clip((q_ref - q0) /
    0.5, -bound, bound), read from the observation's first six entries (q_ref - q0)."""
    obs = np.asarray(actor_obs, dtype=np.float64)
    return np.clip(obs[..., :ACTION_DIM] / _core.ACTION_SCALE_RAD, -action_clip, action_clip)
