#!/usr/bin/env python3
"""Train with rsl_rl on phasesync's environment, then run the policy in the simulator: rsl_rl's
own OnPolicyRunner and ActorCriticRecurrent GRU (phasesync.rsl_rl's preset, phasesync-train's
hyperparameters), its checkpoint converted by tools/convert_rsl_rl_checkpoint.py into the
safetensors actor that phasesync::RecurrentActor loads, and `phasesync-sim rollout --policy`.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/03_train_rsl_rl.py \\
        --rsl-rl ../shared/vendor/rsl_rl-2.3.3 --iterations 1500 --out runs/rsl_rl

Needs python3-torch, python3-git and rsl_rl 2.3.3 (docs/python.md, "Training with rsl_rl").
"""

import argparse
import os
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[2]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rsl-rl", default=str(REPO.parent / "shared" / "vendor" / "rsl_rl-2.3.3"),
                   help="folder holding the rsl_rl package (not needed if it is installed)")
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--iterations", type=int, default=1500)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="runs/rsl_rl")
    p.add_argument("--length", type=float, default=10.0, help="rollout length in s")
    p.add_argument("--sim", default=os.path.join(os.environ.get("PHASESYNC_BUILD_DIR", "build"),
                                                 "sim", "phasesync-sim"))
    a = p.parse_args()
    sys.path.insert(0, a.rsl_rl)
    from phasesync.rsl_rl import WalkVecEnv, make_runner, train_cfg

    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    env = WalkVecEnv(num_envs=a.envs, num_threads=a.threads, seed=a.seed)
    runner = make_runner(env, train_cfg(seed=a.seed))
    runner.learn(a.iterations)
    for row in env.finish()[-3:]:
        print(f"iteration {row['iteration']}: mean step reward {row['mean_reward']:.4f}, "
              f"{row['episodes']} episodes, mean length {row['episode_length']:.1f} steps")
    checkpoint = out / f"model_{a.iterations}.pt"
    runner.save(str(checkpoint))
    policy = out / "policy.safetensors"
    subprocess.run([sys.executable, str(REPO / "tools" / "convert_rsl_rl_checkpoint.py"),
                    str(checkpoint), str(policy), "--activation", "elu",
                    "--action-clip", str(env.env.action_clip)], check=True)
    subprocess.run([a.sim, "rollout", "--quiet", "--policy", str(policy), "--rule", "FC",
                    "--length", str(a.length), "--seed", str(a.seed), "--out", str(out / "rollout"),
                    "--overwrite"], check=True)
    print(f"wrote {checkpoint}, {policy} and {out / 'rollout'}")


if __name__ == "__main__":
    main()
