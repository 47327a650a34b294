#!/usr/bin/env python3
"""Convert an rsl_rl ActorCriticRecurrent checkpoint (.pt) into the safetensors file that
phasesync::RecurrentActor loads (include/phasesync/recurrent_actor.hpp, docs/policy-format.md).

Usage:
    python3 tools/convert_rsl_rl_checkpoint.py model_39999.pt policy.safetensors [--dtype f32|f64]
    python3 tools/convert_rsl_rl_checkpoint.py --selftest OUTDIR

What it does:
  * loads the checkpoint with torch.load(path, map_location="cpu") and takes
    checkpoint["model_state_dict"] (the ActorCriticRecurrent state dict Isaac Lab / rsl_rl save);
  * keeps only the actor side: memory_a.*, actor.*, actor_obs_normalizer.*; the critic
    (memory_c.*, critic.*), the action noise (std / log_std) and the optimizer are dropped;
  * older rsl_rl runners keep the observation normalizer outside the model, in
    checkpoint["obs_norm_state_dict"]; if present (and the model has no actor_obs_normalizer.*),
    its _mean/_var/_std become actor_obs_normalizer._mean/_var/_std;
  * integer buffers such as actor_obs_normalizer.count are dropped (the reader accepts floating
    dtypes only); floating tensors are written as F32 (default) or F64, row-major, little-endian;
  * checks that the actor is a single-layer GRU (weight_ih_l0 with 3H rows, no *_l1) followed by
    Linear layers actor.0, actor.2, ..., and prints the sizes it found.

torch is needed only to read the .pt file (a pickle: load checkpoints you trust). The safetensors
file is written by write_safetensors() below with the Python standard library; the `safetensors`
package is not needed. tools/make_test_policy.py reuses write_safetensors().

--selftest OUTDIR builds a tiny rsl_rl-like actor with torch (GRU 16 on 70-D, ELU MLP 32-16,
6 actions, normalizer), saves it as OUTDIR/selftest.pt, converts it to OUTDIR/selftest.safetensors
and writes torch's own outputs for five observations to OUTDIR/selftest_expected.json, in the
format of tests/data/test_policy_expected.json. Then
    PHASESYNC_POLICY=OUTDIR/selftest.safetensors \\
    PHASESYNC_POLICY_EXPECTED=OUTDIR/selftest_expected.json \\
    ./build/tests/phasesync_tests "[torch_check]"
compares the C++ actor with torch (docs/policy-format.md records the result).
"""

import argparse
import json
import os
import struct
import sys

ACTOR_PREFIXES = ("memory_a.", "actor.", "actor_obs_normalizer.")
_FORMATS = {"F32": ("f", 4), "F64": ("d", 8)}


def write_safetensors(path, tensors, metadata=None):
    """Write a safetensors file with the standard library only.

    tensors: list of (name, dtype, shape, values) with dtype "F32" or "F64", shape a list of ints
    and values a flat, row-major sequence of numbers of length prod(shape).
    """
    header = {}
    if metadata:
        header["__metadata__"] = {str(k): str(v) for k, v in metadata.items()}
    blobs = []
    offset = 0
    for name, dtype, shape, values in tensors:
        if name in header:
            raise ValueError(f"tensor '{name}' given twice")
        code, size = _FORMATS[dtype]
        numel = 1
        for extent in shape:
            numel *= int(extent)
        if numel != len(values):
            raise ValueError(f"tensor '{name}': shape {list(shape)} needs {numel} values, "
                             f"given {len(values)}")
        blob = struct.pack(f"<{numel}{code}", *values)
        header[name] = {"dtype": dtype, "shape": [int(e) for e in shape],
                        "data_offsets": [offset, offset + len(blob)]}
        blobs.append(blob)
        offset += len(blob)
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 8)  # pad to 8 bytes, as the reference writer does
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for blob in blobs:
            f.write(blob)


def actor_tensors(checkpoint):
    """The actor-side floating tensors of an rsl_rl checkpoint, as {name: torch.Tensor}."""
    import torch

    if "model_state_dict" not in checkpoint:
        raise SystemExit("error: checkpoint has no 'model_state_dict' (is it an rsl_rl "
                         f"checkpoint?); keys: {sorted(checkpoint.keys())}")
    state = checkpoint["model_state_dict"]
    kept = {k: v for k, v in state.items() if k.startswith(ACTOR_PREFIXES)}
    if not any(k.startswith("actor_obs_normalizer.") for k in kept):
        legacy = checkpoint.get("obs_norm_state_dict")
        if legacy:
            for k, v in legacy.items():
                kept["actor_obs_normalizer." + k] = v
            print("note: normalizer taken from checkpoint['obs_norm_state_dict']")
    out = {}
    for name, tensor in kept.items():
        if not torch.is_floating_point(tensor):
            print(f"note: dropping non-floating tensor {name} ({tensor.dtype})")
            continue
        out[name] = tensor.detach().cpu().contiguous()
    return out


def check_layout(tensors):
    """Checks the single-layer GRU + Linear chain; returns a one-line summary."""
    def shape(name):
        if name not in tensors:
            raise SystemExit(f"error: tensor '{name}' missing")
        return list(tensors[name].shape)

    if "memory_a.rnn.weight_ih_l1" in tensors:
        raise SystemExit("error: multi-layer RNN (memory_a.rnn.*_l1): only one GRU layer is "
                         "supported")
    rows, obs = shape("memory_a.rnn.weight_ih_l0")
    hh = shape("memory_a.rnn.weight_hh_l0")
    if rows % 3 != 0 or hh != [rows, rows // 3]:
        raise SystemExit(f"error: memory_a.rnn weights {[rows, obs]} / {hh} are not a GRU "
                         "(an LSTM has 4H rows and is not supported)")
    hidden = rows // 3
    sizes = []
    index, width = 0, hidden
    while f"actor.{index}.weight" in tensors:
        out_dim, in_dim = shape(f"actor.{index}.weight")
        if in_dim != width:
            raise SystemExit(f"error: actor.{index}.weight is {[out_dim, in_dim]}, expected "
                             f"input {width}")
        shape(f"actor.{index}.bias")
        sizes.append(out_dim)
        width = out_dim
        index += 2
    if not sizes:
        raise SystemExit("error: no actor.0.weight")
    norm = "actor_obs_normalizer._mean" in tensors
    return f"obs {obs}, GRU {hidden}, MLP {sizes[:-1]}, actions {sizes[-1]}, normalizer {norm}"


def convert(src, dst, dtype="F32"):
    import torch

    checkpoint = torch.load(src, map_location="cpu")
    tensors = actor_tensors(checkpoint)
    summary = check_layout(tensors)
    target = torch.float64 if dtype == "F64" else torch.float32
    items = []
    for name in sorted(tensors):
        t = tensors[name].to(target)
        items.append((name, dtype, list(t.shape), t.reshape(-1).tolist()))
    write_safetensors(dst, items, {"source": os.path.basename(src), "format": "rsl_rl actor"})
    print(f"wrote {dst}: {len(items)} tensors; {summary}")


def selftest(outdir):
    import torch
    from torch import nn

    torch.manual_seed(7)
    obs_dim, hidden, dims, actions = 70, 16, [32, 16], 6

    class Memory(nn.Module):
        def __init__(self):
            super().__init__()
            self.rnn = nn.GRU(input_size=obs_dim, hidden_size=hidden, num_layers=1)

    class Normalizer(nn.Module):  # the buffers of rsl_rl's EmpiricalNormalization
        def __init__(self):
            super().__init__()
            self.register_buffer("_mean", (torch.rand(1, obs_dim) - 0.5))
            self.register_buffer("_std", 0.2 + 1.8 * torch.rand(1, obs_dim))
            self.register_buffer("_var", self._std ** 2)
            self.register_buffer("count", torch.tensor(1000, dtype=torch.long))

    class Model(nn.Module):
        def __init__(self):
            super().__init__()
            self.memory_a = Memory()
            layers, width = [], hidden
            for d in dims:
                layers += [nn.Linear(width, d), nn.ELU()]
                width = d
            layers.append(nn.Linear(width, actions))
            self.actor = nn.Sequential(*layers)
            self.actor_obs_normalizer = Normalizer()
            self.memory_c = Memory()  # critic side, must be dropped
            self.critic = nn.Sequential(nn.Linear(hidden, 1))
            self.std = nn.Parameter(torch.ones(actions))

    model = Model()
    with torch.no_grad():
        model.actor[-1].weight.mul_(12.0)  # push some means past +-1 so the clip is exercised
    os.makedirs(outdir, exist_ok=True)
    pt = os.path.join(outdir, "selftest.pt")
    st = os.path.join(outdir, "selftest.safetensors")
    torch.save({"model_state_dict": model.state_dict(), "iter": 0}, pt)
    convert(pt, st)

    # torch's reference: the float32 weights evaluated in double precision.
    ref = Model()
    ref.load_state_dict(model.state_dict())
    ref = ref.double()
    norm = ref.actor_obs_normalizer
    steps = []
    h = torch.zeros(1, 1, hidden, dtype=torch.float64)
    gen = torch.Generator().manual_seed(11)
    with torch.no_grad():
        for _ in range(5):
            x32 = (norm._mean + norm._std * (4 * torch.rand(1, obs_dim, generator=gen,
                                                            dtype=torch.float64) - 2)).float()
            x = x32.double()
            xn = (x - norm._mean) / (norm._std + 1e-2)  # EmpiricalNormalization.forward
            out, h = ref.memory_a.rnn(xn.unsqueeze(0), h)
            mean = ref.actor(out.squeeze(0))
            steps.append({"observation": x[0].tolist(), "hidden": h[0, 0].tolist(),
                          "mean_action": mean[0].tolist(),
                          "action": mean.clamp(-1, 1)[0].tolist()})
    expected = {"policy": st, "source": "torch " + torch.__version__ + " nn.GRU + nn.Sequential",
                "observation_size": obs_dim, "hidden_size": hidden, "action_size": actions,
                "steps": steps}
    path = os.path.join(outdir, "selftest_expected.json")
    with open(path, "w") as f:
        json.dump(expected, f, indent=1)
    print(f"wrote {path}")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkpoint", nargs="?", help="rsl_rl checkpoint (.pt)")
    p.add_argument("output", nargs="?", help="output .safetensors")
    p.add_argument("--dtype", choices=["f32", "f64"], default="f32")
    p.add_argument("--selftest", metavar="OUTDIR",
                   help="build a tiny torch actor, convert it and write torch's outputs")
    a = p.parse_args(argv)
    if a.selftest:
        selftest(a.selftest)
    elif a.checkpoint and a.output:
        convert(a.checkpoint, a.output, a.dtype.upper())
    else:
        p.error("give CHECKPOINT OUTPUT, or --selftest OUTDIR")


if __name__ == "__main__":
    main(sys.argv[1:])
