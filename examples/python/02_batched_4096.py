#!/usr/bin/env python3
"""The loop a vectorized training environment runs: one BatchedSynchronizer step for 4,096
environments per control step, each with its own human clock, cadence and amplitude variant,
with per-environment resets by mask when episodes end.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/02_batched_4096.py --steps 600

It prints the median and worst step time; bench/python_batched.py measures it properly.
"""

import argparse
import time

import numpy as np

import phasesync


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", type=int, default=4096)
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--float32", action="store_true", help="the single-precision synchronizer")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    mod = phasesync.f32 if a.float32 else phasesync
    bank = mod.MotionBank.paper(phasesync.default_gait_csv())
    f_nom, dt = bank.nominal_cycle_frequency_hz, 1 / 60
    sync = mod.BatchedSynchronizer(bank, mod.SynchronizerConfig(phasesync.RateRule.HCA), a.envs)
    rng = np.random.default_rng(a.seed)
    human = rng.random(a.envs)
    cadence = rng.uniform(0.75, 1.25, a.envs)
    variant = rng.integers(0, 13, a.envs)
    episode_end = rng.integers(60, 600, a.envs)
    q_ref = np.zeros((a.envs, 6))
    qd_ref = np.zeros((a.envs, 6))
    times = []
    for k in range(a.steps):
        # Encoders: last step's reference plus tracking noise (a stand-in for the simulator).
        q = q_ref + 0.02 * rng.standard_normal(q_ref.shape)
        qd = qd_ref + 0.1 * rng.standard_normal(qd_ref.shape)
        t0 = time.perf_counter()
        out = sync.step(human % 1.0, cadence, q, qd, variant=variant)
        times.append(time.perf_counter() - t0)
        assert (out["result"] >= 0).all()
        q_ref, qd_ref = out["joint_position_rad"], out["joint_velocity_radps"]
        human += cadence * f_nom * dt
        done = k >= episode_end
        if done.any():  # new episodes: new clock, cadence and variant where an episode ended
            human[done] = rng.random(done.sum())
            cadence[done] = rng.uniform(0.75, 1.25, done.sum())
            variant[done] = rng.integers(0, 13, done.sum())
            episode_end[done] = k + rng.integers(60, 600, done.sum())
            sync.reset(done, human % 1.0)
    ms = 1e3 * np.array(times)
    err = np.degrees(2 * np.pi * np.abs(out["human_error_cycles"]))
    print(f"{a.envs} environments x {a.steps} steps ({np.dtype(mod.dtype).name}): step median "
          f"{np.median(ms):.2f} ms, worst {ms.max():.2f} ms; final |e_h| median {np.median(err):.1f}"
          f" deg")


if __name__ == "__main__":
    main()
