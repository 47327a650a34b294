#!/usr/bin/env python3
"""Generate the small test policy and its expected outputs, with the Python standard library only.

    python3 tools/make_test_policy.py            # writes the two files below

  data/models/test_policy.safetensors   F32, rsl_rl ActorCriticRecurrent names (memory_a.rnn.*,
                                         actor.0/2/4.*, actor_obs_normalizer._mean/_std [1, 70])
  tests/data/test_policy_expected.json   five observations and, after each, the GRU state, the
                                         unclipped mean action and the clipped action

Sizes: 70-D observation (the actor observation of Section VI-E), GRU 8, ELU MLP 16-8, 6 actions.
Weights come from a fixed 64-bit LCG and are rounded to float32 before anything is computed, so
the file holds exactly the numbers the expected values were computed from. The forward pass below
is an independent, plain-Python transcription of PyTorch's GRU (gate order r, z, n, b_hn inside
the reset product), ELU and rsl_rl's EmpiricalNormalization ((x - mean) / (std + 1e-2)), evaluated
in double precision; tests/test_recurrent_actor.cpp checks the C++ actor against it.
"""

import json
import math
import os
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from convert_rsl_rl_checkpoint import write_safetensors  # noqa: E402

OBS, HIDDEN, LAYERS, ACTIONS = 70, 8, [16, 8], 6
STEPS = 5
EPS = 1e-2


class Lcg:
    """Knuth's MMIX LCG; uniform() uses the top 53 bits."""

    def __init__(self, seed):
        self.state = seed & (2**64 - 1)

    def uniform(self, lo, hi):
        self.state = (6364136223846793005 * self.state + 1442695040888963407) % 2**64
        return lo + (hi - lo) * ((self.state >> 11) / 2.0**53)


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def matrix(rng, rows, cols, scale):
    return [[f32(rng.uniform(-scale, scale)) for _ in range(cols)] for _ in range(rows)]


def vector(rng, n, lo, hi):
    return [f32(rng.uniform(lo, hi)) for _ in range(n)]


def matvec(m, v):
    return [math.fsum(a * b for a, b in zip(row, v)) for row in m]


def sigmoid(x):
    return 1.0 / (1.0 + math.exp(-x))


def elu(x):
    return x if x > 0.0 else math.expm1(x)


def build(rng):
    k = 1.0 / math.sqrt(HIDDEN)  # PyTorch's GRU init range
    p = {
        "memory_a.rnn.weight_ih_l0": matrix(rng, 3 * HIDDEN, OBS, k),
        "memory_a.rnn.weight_hh_l0": matrix(rng, 3 * HIDDEN, HIDDEN, k),
        "memory_a.rnn.bias_ih_l0": vector(rng, 3 * HIDDEN, -k, k),
        "memory_a.rnn.bias_hh_l0": vector(rng, 3 * HIDDEN, -k, k),
    }
    width = HIDDEN
    for i, d in enumerate(LAYERS + [ACTIONS]):
        scale = 1.0 / math.sqrt(width)
        if d == ACTIONS:
            scale *= 4.0  # push some means past +-1 so the clip is exercised
        p[f"actor.{2 * i}.weight"] = matrix(rng, d, width, scale)
        p[f"actor.{2 * i}.bias"] = vector(rng, d, -scale, scale)
        width = d
    p["actor_obs_normalizer._mean"] = vector(rng, OBS, -0.5, 0.5)
    p["actor_obs_normalizer._std"] = vector(rng, OBS, 0.2, 2.0)
    return p


def step(p, x, h):
    mean, std = p["actor_obs_normalizer._mean"], p["actor_obs_normalizer._std"]
    xn = [(xi - m) / (s + EPS) for xi, m, s in zip(x, mean, std)]
    gi = [a + b for a, b in zip(matvec(p["memory_a.rnn.weight_ih_l0"], xn),
                                p["memory_a.rnn.bias_ih_l0"])]
    gh = [a + b for a, b in zip(matvec(p["memory_a.rnn.weight_hh_l0"], h),
                                p["memory_a.rnn.bias_hh_l0"])]
    H = HIDDEN
    h_new = []
    for i in range(H):
        r = sigmoid(gi[i] + gh[i])
        z = sigmoid(gi[H + i] + gh[H + i])
        n = math.tanh(gi[2 * H + i] + r * gh[2 * H + i])
        h_new.append((1.0 - z) * n + z * h[i])
    y = h_new
    count = len(LAYERS) + 1
    for i in range(count):
        y = [a + b for a, b in zip(matvec(p[f"actor.{2 * i}.weight"], y), p[f"actor.{2 * i}.bias"])]
        if i + 1 < count:
            y = [elu(v) for v in y]
    return h_new, y


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    rng = Lcg(20240607)
    p = build(rng)

    tensors = []
    for name, value in p.items():
        if name.startswith("actor_obs_normalizer."):
            shape, flat = [1, OBS], value  # rsl_rl keeps the normalizer buffers as [1, obs]
        elif isinstance(value[0], list):
            shape, flat = [len(value), len(value[0])], [v for row in value for v in row]
        else:
            shape, flat = [len(value)], value
        tensors.append((name, "F32", shape, flat))
    policy = os.path.join(root, "data", "models", "test_policy.safetensors")
    os.makedirs(os.path.dirname(policy), exist_ok=True)
    write_safetensors(policy, tensors, {"generator": "tools/make_test_policy.py"})

    steps = []
    h = [0.0] * HIDDEN
    mean, std = p["actor_obs_normalizer._mean"], p["actor_obs_normalizer._std"]
    for _ in range(STEPS):
        x = [f32(m + s * rng.uniform(-2.0, 2.0)) for m, s in zip(mean, std)]
        h, y = step(p, x, h)
        steps.append({"observation": x, "hidden": h, "mean_action": y,
                      "action": [min(1.0, max(-1.0, v)) for v in y]})
    clipped = sum(1 for s in steps for v in s["mean_action"] if abs(v) > 1.0)
    expected = {
        "policy": "data/models/test_policy.safetensors",
        "source": "tools/make_test_policy.py (pure-Python GRU + ELU MLP, double precision)",
        "observation_size": OBS, "hidden_size": HIDDEN, "action_size": ACTIONS,
        "steps": steps,
    }
    out = os.path.join(root, "tests", "data", "test_policy_expected.json")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as f:
        json.dump(expected, f, indent=1)
        f.write("\n")
    print(f"wrote {policy} and {out} ({clipped} of {STEPS * ACTIONS} means clipped)")


if __name__ == "__main__":
    main()
