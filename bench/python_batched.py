#!/usr/bin/env python3
"""Python timing of the bindings (bench/README.md, "Python"): the batched synchronizer step for
4,096 environments and the per-call overhead of a single Synchronizer.step, with
time.perf_counter over many calls, pinned to one core. Writes a JSON summary.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_batched.py --out bench/results/python.json
"""

import argparse
import json
import os
import platform
import time

import numpy as np

import phasesync


def stats(seconds):
    us = 1e6 * np.asarray(seconds)
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)),
            "max_us": float(us.max()), "calls": int(us.size)}


def walking_inputs(bank, rng, n):
    """Encoders near the reference at each environment's human phase (the estimator's real work)."""
    phase = rng.random(n)
    i = (phase * bank.frames_per_cycle).astype(int) % bank.frames_per_cycle
    q = bank.joint_positions_rad(0)[i] + 0.02 * rng.standard_normal((n, 6))
    qd = bank.joint_velocities_radps(0)[i] + 0.1 * rng.standard_normal((n, 6))
    return phase, q, qd


def bench_batched(mod, envs, calls, rng):
    bank = mod.MotionBank.paper(phasesync.default_gait_csv())
    sync = mod.BatchedSynchronizer(bank, mod.SynchronizerConfig(phasesync.RateRule.HCA), envs)
    phase, q, qd = walking_inputs(bank, rng, envs)
    cadence = rng.uniform(0.8, 1.2, envs)
    f = bank.nominal_cycle_frequency_hz / 60
    times = []
    for k in range(calls + 20):
        t0 = time.perf_counter()
        out = sync.step(phase, cadence, q, qd)
        t1 = time.perf_counter()
        if k >= 20:  # warm-up
            times.append(t1 - t0)
        phase = (phase + cadence * f) % 1.0
        q, qd = out["joint_position_rad"], out["joint_velocity_radps"]
    return stats(times)


def bench_single(mod, calls, rng):
    bank = mod.MotionBank.paper(phasesync.default_gait_csv())
    sync = mod.Synchronizer(bank, mod.SynchronizerConfig(phasesync.RateRule.HCA))
    phase, q, qd = walking_inputs(bank, rng, 1)
    inp = mod.SynchronizerInput(human_phase_cycles=float(phase[0]), joint_position_rad=q[0],
                                joint_velocity_radps=qd[0])
    f = bank.nominal_cycle_frequency_hz / 60
    times = []
    for k in range(calls + 200):
        t0 = time.perf_counter()
        out = sync.step(inp)
        t1 = time.perf_counter()
        if k >= 200:
            times.append(t1 - t0)
        inp.human_phase_cycles = (inp.human_phase_cycles + f) % 1.0
        inp.joint_position_rad = out.current.joint_position_rad
    return stats(times)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", type=int, default=4096)
    p.add_argument("--calls", type=int, default=1000)
    p.add_argument("--single-calls", type=int, default=20000)
    p.add_argument("--core", type=int, default=None, help="CPU to pin to (default: the last)")
    p.add_argument("--out", default=None)
    a = p.parse_args()
    core = a.core if a.core is not None else max(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    rng = np.random.default_rng(1)
    result = {"machine": f"{platform.node()} {platform.processor() or platform.machine()}, "
                         f"{os.cpu_count()} CPUs, pinned to CPU {core}",
              "python": platform.python_version(), "numpy": np.__version__,
              "phasesync": phasesync.__version__, "envs": a.envs}
    for name, mod in (("float64", phasesync), ("float32", phasesync.f32)):
        batched = bench_batched(mod, a.envs, a.calls, rng)
        single = bench_single(mod, a.single_calls, rng)
        per_env = batched["median_us"] / a.envs
        result[name] = {
            "batched_step": batched,
            "batched_per_env_us": per_env,
            "single_step": single,
            # What a single call costs on top of the C++ step itself (taken as the batched
            # per-environment cost): argument conversion, the output object, the call.
            "single_call_overhead_us": single["median_us"] - per_env,
        }
        print(f"{name}: batched {a.envs} envs median {batched['median_us'] / 1e3:.3f} ms, p99 "
              f"{batched['p99_us'] / 1e3:.3f} ms ({per_env:.3f} us/env); single step median "
              f"{single['median_us']:.2f} us, p99 {single['p99_us']:.2f} us (overhead "
              f"{result[name]['single_call_overhead_us']:.2f} us)")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(result, f, indent=1)
        print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
