#!/usr/bin/env python3
"""Python timing of the bindings (bench/README.md, "Python"): the batched synchronizer step for
4,096 environments and the per-call overhead of a single Synchronizer.step, with
time.perf_counter (wall) and time.thread_time (CPU of the calling thread, which runs the C++ loop)
over many calls, pinned to one core. On a shared machine the wall figures include the time other
processes held the core; the CPU figures do not. Writes a JSON summary.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_batched.py --out bench/results/python.json
"""

import argparse
import json
import os
import platform
import time

import numpy as np

import phasesync


def stats(seconds, cpu_seconds):
    us, cpu = 1e6 * np.asarray(seconds), 1e6 * np.asarray(cpu_seconds)
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)),
            "max_us": float(us.max()), "cpu_median_us": float(np.median(cpu)),
            "cpu_p99_us": float(np.percentile(cpu, 99)), "calls": int(us.size)}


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
    times, cpu = [], []
    for k in range(calls + 20):
        c0, t0 = time.thread_time(), time.perf_counter()
        out = sync.step(phase, cadence, q, qd)
        t1, c1 = time.perf_counter(), time.thread_time()
        if k >= 20:  # warm-up
            times.append(t1 - t0)
            cpu.append(c1 - c0)
        assert (out["result"] >= 0).all()
        phase = (phase + cadence * f) % 1.0
        q, qd = out["joint_position_rad"], out["joint_velocity_radps"]
    return stats(times, cpu)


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
    # One call is far below thread_time's resolution; its CPU time is taken over blocks of 1000.
    cpu = []
    for _ in range(max(1, calls // 1000)):
        c0 = time.thread_time()
        for _ in range(1000):
            sync.step(inp)
        cpu.append((time.thread_time() - c0) / 1000)
    return stats(times, cpu)


def bench_overhead(mod, rounds, rng):
    """The Python cost of one Synchronizer.step beyond the C++ step: CPU time of 1,000 single
    calls against that of a batched step over 256 environments (small enough to stay in cache,
    like the single one), interleaved round by round so both see the same machine."""
    bank = mod.MotionBank.paper(phasesync.default_gait_csv())
    cfg = mod.SynchronizerConfig(phasesync.RateRule.HCA)
    sync, batch = mod.Synchronizer(bank, cfg), mod.BatchedSynchronizer(bank, cfg, 256)
    phase, q, qd = walking_inputs(bank, rng, 256)
    inp = mod.SynchronizerInput(human_phase_cycles=float(phase[0]), joint_position_rad=q[0],
                                joint_velocity_radps=qd[0])
    f = bank.nominal_cycle_frequency_hz / 60
    single, batched = [], []
    for _ in range(rounds):
        c0 = time.thread_time()
        for _ in range(1000):  # the cursor advances; the human phase stays (0.5 s of it)
            out = sync.step(inp)
        inp.human_phase_cycles = (inp.human_phase_cycles + 1000 * f) % 1.0
        single.append((time.thread_time() - c0) / 1000)
        c0 = time.thread_time()
        for _ in range(4):
            res = batch.step(phase, None, q, qd)
            phase = (phase + f) % 1.0
        batched.append((time.thread_time() - c0) / (4 * 256))
    del out, res
    s_us, b_us = 1e6 * np.median(single), 1e6 * np.median(batched)
    return {"single_call_cpu_us": float(s_us), "cpp_step_cpu_us": float(b_us),
            "overhead_us": float(s_us - b_us), "rounds": rounds}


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
              "load_average_at_start": os.getloadavg(),
              "python": platform.python_version(), "numpy": np.__version__,
              "phasesync": phasesync.__version__, "envs": a.envs}
    for name, mod in (("float64", phasesync), ("float32", phasesync.f32)):
        batched = bench_batched(mod, a.envs, a.calls, rng)
        single = bench_single(mod, a.single_calls, rng)
        overhead = bench_overhead(mod, max(10, a.single_calls // 1000), rng)
        per_env = batched["cpu_median_us"] / a.envs
        result[name] = {
            "batched_step": batched,
            "batched_per_env_us": per_env,
            "single_step": single,
            # What a single call costs on top of the C++ step itself: argument conversion, the
            # output object, the call (bench_overhead).
            "single_call": overhead,
            "single_call_overhead_us": overhead["overhead_us"],
        }
        print(f"{name}: batched {a.envs} envs: wall median {batched['median_us'] / 1e3:.3f} ms, "
              f"p99 {batched['p99_us'] / 1e3:.3f} ms; CPU median "
              f"{batched['cpu_median_us'] / 1e3:.3f} ms, p99 {batched['cpu_p99_us'] / 1e3:.3f} ms "
              f"({per_env:.3f} us/env). Single step: wall median {single['median_us']:.2f} us, "
              f"p99 {single['p99_us']:.2f} us; CPU {overhead['single_call_cpu_us']:.2f} us "
              f"against {overhead['cpp_step_cpu_us']:.2f} us for the C++ step: Python overhead "
              f"{overhead['overhead_us']:.2f} us")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(result, f, indent=1)
        print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
