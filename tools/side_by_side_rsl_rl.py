#!/usr/bin/env python3
"""phasesync-train and rsl_rl 2.3.3 side by side, in one run: the same environment (WalkEnv,
domain randomization, WFC from progress 0, FC), network sizes (GRU 256, MLP 512-256-128),
hyperparameters (phasesync.rsl_rl.train_cfg, phasesync-train's defaults), environments, seed and
iterations. Prints environment steps per second of each (all samples over the training's wall
time, collection and learning, and over its CPU time, which a shared machine distorts less) and
their reward curves (mean reward per step of each iteration, mean return of the episodes that
ended in it); the figures of docs/python.md, "Training with
rsl_rl". Not a test: run it once, on an otherwise idle machine if you can.

    PYTHONPATH=build/python /usr/bin/python3 tools/side_by_side_rsl_rl.py \\
        --train build/train/phasesync-train --rsl-rl ../shared/vendor/rsl_rl-2.3.3 \\
        --envs 64 --iterations 30 --out /tmp/side_by_side
"""

import argparse
import csv
import json
import pathlib
import resource
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[1]


def run_phasesync_train(a, out):
    cmd = [a.train, "--out", str(out), "--fresh", "--quiet", "--envs", str(a.envs),
           "--threads", str(a.threads), "--torch-threads", str(a.threads), "--iterations",
           str(a.iterations), "--seed", str(a.seed), "--checkpoint-every", str(a.iterations)]
    t0, c0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    with open(out / "log.csv") as f:
        rows = list(csv.DictReader(f))
    curve = [(int(r["iteration"]), float(r["mean_reward"]), float(r["episode_return"]))
             for r in rows]
    return wall, cpu, curve


def run_rsl_rl(a):
    import torch
    from phasesync.rsl_rl import WalkVecEnv, make_runner, train_cfg
    torch.set_num_threads(a.threads)
    env = WalkVecEnv(num_envs=a.envs, num_threads=a.threads, seed=a.seed)
    runner = make_runner(env, train_cfg(seed=a.seed))
    t0, c0 = time.perf_counter(), time.process_time()  # every thread of this process
    runner.learn(a.iterations)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    curve = [(h["iteration"], h["mean_reward"], h["episode_return"]) for h in env.finish()]
    return wall, cpu, curve


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--train", required=True, help="the phasesync-train executable")
    p.add_argument("--rsl-rl", required=True, help="folder holding the rsl_rl package")
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--iterations", type=int, default=30)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", required=True, help="folder for phasesync-train's run and the JSON")
    a = p.parse_args()
    sys.path.insert(0, a.rsl_rl)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    steps = a.envs * 24 * a.iterations
    results = {}
    results["phasesync-train"] = run_phasesync_train(a, out / "phasesync-train")
    results["rsl_rl"] = run_rsl_rl(a)
    report = {"envs": a.envs, "iterations": a.iterations, "seed": a.seed, "threads": a.threads,
              "env_steps": steps}
    for name, (wall, cpu, curve) in results.items():
        report[name] = {"wall_s": wall, "cpu_s": cpu, "env_steps_per_s": steps / wall,
                        "env_steps_per_cpu_s": steps / cpu, "curve": curve}
    (out / "side_by_side.json").write_text(json.dumps(report, indent=1))
    fast, known = report["phasesync-train"], report["rsl_rl"]
    print(f"{a.envs} environments x 24 steps x {a.iterations} iterations = {steps} env steps")
    for name in ("phasesync-train", "rsl_rl"):
        r = report[name]
        print(f"{name:>16}: {r['wall_s']:8.1f} s wall, {r['env_steps_per_s']:7.0f} env steps/s; "
              f"{r['cpu_s']:8.1f} s CPU, {r['env_steps_per_cpu_s']:7.0f} env steps per CPU s")
    wall_ratio = fast["env_steps_per_s"] / known["env_steps_per_s"]
    cpu_ratio = fast["env_steps_per_cpu_s"] / known["env_steps_per_cpu_s"]
    print(f"ratio phasesync-train / rsl_rl: wall {wall_ratio:.2f}, CPU {cpu_ratio:.2f}")
    # phasesync-train counts iterations from 1, rsl_rl from 0: rows are paired by position.
    print("iteration | mean step reward (phasesync-train, rsl_rl) | episode return (same)")
    for i, ((_, r1, e1), (_, r2, e2)) in enumerate(zip(fast["curve"], known["curve"]), 1):
        print(f"{i:9d} | {r1:8.4f} {r2:8.4f} | {e1:8.3f} {e2:8.3f}")


if __name__ == "__main__":
    main()
