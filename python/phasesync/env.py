"""A Gymnasium-style environment over the project's Bullet simulator (docs/python.md).

``WalkEnv`` wraps the simulator's batched training environment (sim/include/phasesync_sim/
walk_env.hpp): N environments stepped together in C++ (its own threads, the GIL released).
It follows Gymnasium's vector API without depending on Gymnasium:

    obs, info = env.reset(seed=1)                       # obs: (N, 70) actor observation
    obs, reward, terminated, truncated, info = env.step(actions)   # actions: (N, 6)

``info`` holds ``critic_obs`` (N, 139), ``reward_terms`` (N, 11, named by
``REWARD_TERM_NAMES``) and ``episode_steps``. A finished environment resets itself inside
``step()`` and the observation returned is the new episode's (the rsl_rl / Isaac Lab
convention). With Gymnasium installed, ``gymnasium.vector.VectorEnv`` or a three-line wrapper
adds the spaces.
"""

import numpy as np

from . import _core

if not _core.HAS_SIM:
    raise ImportError("phasesync was built without the simulator (PHASESYNC_BUILD_SIM=OFF)")

REWARD_TERM_NAMES = _core.REWARD_TERM_NAMES
ACTOR_OBSERVATION_DIM = _core.ACTOR_OBSERVATION_DIM
CRITIC_OBSERVATION_DIM = _core.CRITIC_OBSERVATION_DIM
ACTION_DIM = _core.NUM_JOINTS


class WalkEnv:
    """N simulated exoskeleton walks at 60 Hz (docs/training.md for rewards and curricula).

    num_envs, num_threads: batch size and the simulator's worker threads.
    harness: the test rig (body-weight support), as ``phasesync-sim --harness``.
    randomize: the domain randomization of Section VII-B (training); off = a clean simulator.
    rule: the synchronizer rule, "FC" (aligned clocks, the training default) or "HCA".
    action_clip: the bound of the actions before Eq. 7.
    curriculum, curriculum_progress: "WFC" or "ACC" and its progress in [0, 1].
    """

    def __init__(self, num_envs=1, num_threads=1, harness=False, randomize=True, rule="FC",
                 episode_length_s=10.0, action_clip=_core.ACTION_CLIP, curriculum="WFC",
                 curriculum_progress=0.0, seed=1):
        self.num_envs = int(num_envs)
        self._kwargs = dict(num_envs=self.num_envs, num_threads=int(num_threads),
                            harness=bool(harness), randomize=bool(randomize), rule=rule,
                            episode_length_s=float(episode_length_s),
                            action_clip=float(action_clip), curriculum=curriculum,
                            curriculum_progress=float(curriculum_progress))
        self.action_clip = float(action_clip)
        self._seed = int(seed)
        self._start = None
        self._core = self._make()

    def _make(self):
        return _core.CoreWalkEnv(seed=self._seed, fixed_start=self._start, **self._kwargs)

    def reset(self, seed=None, options=None):
        """Starts a new episode in every environment.

        seed: reseeds every environment's random streams (from (seed, index)), as Gymnasium's.
        options: {"start_phase_cycles", "cadence_scale", "variant"} fixes every episode's start
            instead of the curriculum's draw (replaying a ``phasesync-sim rollout``); {} or None
            keeps the current choice, {"fixed_start": None} returns to the curriculum.
        Returns (actor_obs (N, 70), info).
        """
        rebuild = False
        if seed is not None:
            self._seed, rebuild = int(seed), True
        if options:
            if "fixed_start" in options and options["fixed_start"] is None:
                self._start = None
            else:
                self._start = (float(options.get("start_phase_cycles", 0.0)),
                               float(options.get("cadence_scale", 1.0)),
                               int(options.get("variant", 0)))
            rebuild = True
        if rebuild:
            self._core = self._make()
        return self._core.reset()

    def step(self, actions):
        """One 60 Hz step of every environment; actions (N, 6) (or (6,) when N = 1)."""
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, ACTION_DIM)
        return self._core.step(a)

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
