#!/usr/bin/env python3
"""Convert an rsl_rl recurrent-policy checkpoint (.pt) into the safetensors file that
phasesync::RecurrentActor loads (include/phasesync/recurrent_actor.hpp, docs/policy-format.md).

Usage:
    python3 tools/convert_rsl_rl_checkpoint.py model_1500.pt policy.safetensors \\
        --activation elu --action-clip none [--dtype f32|f64]
    python3 tools/convert_rsl_rl_checkpoint.py --selftest OUTDIR

It takes the checkpoints rsl_rl's OnPolicyRunner.save() writes:
  * 2.x and 3.x (ActorCriticRecurrent): checkpoint["model_state_dict"] with memory_a.rnn.*,
    actor.N.*, actor_obs_normalizer.* (3.x) and std or log_std; in 2.x the normalizer is
    checkpoint["obs_norm_state_dict"], outside the model;
  * 4.0 and later (RNNModel actor): checkpoint["actor_state_dict"] with rnn.rnn.*, mlp.N.*,
    obs_normalizer.* and distribution.std_param or log_std_param. These keys are renamed to the
    2.x/3.x names above, which are the file's names.
It keeps the actor side only (the critic, the action noise and the optimizer are dropped), drops
integer buffers such as the normalizer's count, and writes F32 (default) or F64, row-major.

Two facts the checkpoint does not record must be given, so that nothing is guessed silently:
  --activation elu|tanh|relu   the activation between the MLP's Linear layers (rsl_rl's default
                               is elu); written as metadata "activation";
  --action-clip B|none         the bound the actor's mean action is clipped to before Eq. 7, in
                               [0.01, 100], or none (rsl_rl and Isaac Lab do not clip by
                               default); written as metadata "action_clip".

Refused, with a message that says why: a TorchScript export (exported/policy.pt) or an ONNX file
(convert the training checkpoint model_N.pt instead); a state_dependent_std policy (rsl_rl 3.1+,
the last layer outputs mean and std together); an LSTM or a multi-layer RNN; anything that is not
an rsl_rl checkpoint.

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
import zipfile

ACTOR_PREFIXES = ("memory_a.", "actor.", "actor_obs_normalizer.")
# rsl_rl 4.0+ actor_state_dict names -> the file's (2.x/3.x) names.
RENAMES_4X = (("rnn.", "memory_a."), ("mlp.", "actor."), ("obs_normalizer.", "actor_obs_normalizer."))
NOISE_KEYS = ("std", "log_std", "distribution.std_param", "distribution.log_std_param")
ACTIVATIONS = ("elu", "tanh", "relu")
MIN_ACTION_CLIP, MAX_ACTION_CLIP = 0.01, 100.0  # paper_defaults.hpp, kMin/kMaxActionClip
_FORMATS = {"F32": ("f", 4), "F64": ("d", 8)}
FORMAT = "rsl_rl recurrent actor (tools/convert_rsl_rl_checkpoint.py)"


class ConversionError(Exception):
    """A checkpoint the converter refuses; the message names the file and the reason."""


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


def parse_action_clip(text):
    """'none' -> "none"; a number in [0.01, 100] -> its text; anything else raises ValueError."""
    if text == "none":
        return "none"
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (MIN_ACTION_CLIP <= v <= MAX_ACTION_CLIP):
        raise ValueError(f"--action-clip: '{text}' is not a number in [0.01, 100] or 'none'")
    return repr(v) if v != int(v) else str(int(v))


def refuse_exports(path):
    """Refuses TorchScript and ONNX exports before torch.load (which would fail obscurely)."""
    if zipfile.is_zipfile(path):
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
        if any(n.split("/", 1)[-1] == "constants.pkl" or "/code/" in n for n in names):
            raise ConversionError(
                f"{path}: a TorchScript export (such as rsl_rl's exported/policy.pt), not a "
                "training checkpoint; convert the checkpoint the runner saved (model_N.pt)")
    with open(path, "rb") as f:
        start = f.read(64)
    if path.endswith(".onnx") or (start[:1] == b"\x08" and b"pytorch" in start[:64]):
        raise ConversionError(
            f"{path}: an ONNX export (such as rsl_rl's exported/policy.onnx), not a training "
            "checkpoint; convert the checkpoint the runner saved (model_N.pt)")


def actor_state(path, checkpoint):
    """The actor's state dict under the file's (2.x/3.x) names, and the rsl_rl generation."""
    if not isinstance(checkpoint, dict):
        raise ConversionError(f"{path}: holds a {type(checkpoint).__name__}, not a checkpoint "
                              "dictionary (is it an rsl_rl checkpoint?)")
    if "actor_state_dict" in checkpoint:  # rsl_rl 4.0 and later
        state = {}
        for key, value in checkpoint["actor_state_dict"].items():
            for old, new in RENAMES_4X:
                if key.startswith(old):
                    key = new + key[len(old):]
                    break
            state[key] = value
        return state, "4.0+"
    if "model_state_dict" in checkpoint:  # rsl_rl 2.x and 3.x
        state = {k: v for k, v in checkpoint["model_state_dict"].items()}
        if not any(k.startswith("actor_obs_normalizer.") for k in state):
            legacy = checkpoint.get("obs_norm_state_dict")
            if legacy:  # 2.x: the normalizer lives outside the model
                for k, v in legacy.items():
                    state["actor_obs_normalizer." + k] = v
        return state, "2.x/3.x"
    raise ConversionError(f"{path}: no 'model_state_dict' (rsl_rl 2.x/3.x) or 'actor_state_dict' "
                          f"(rsl_rl 4.0+); is it an rsl_rl checkpoint? keys: "
                          f"{sorted(map(str, checkpoint.keys()))}")


def actor_tensors(path, state):
    """The actor-side floating tensors, as {name: torch.Tensor}."""
    import torch

    out = {}
    for name, tensor in state.items():
        if not name.startswith(ACTOR_PREFIXES) or not torch.is_floating_point(tensor):
            continue
        out[name] = tensor.detach().cpu().contiguous()
    if not out:
        raise ConversionError(f"{path}: no actor tensors (memory_a.*/actor.* or rnn.*/mlp.*); "
                              "is it an rsl_rl recurrent policy?")
    return out


def check_layout(path, tensors, state):
    """Checks the single-layer GRU + Linear chain and the noise head; returns a summary."""
    def shape(name):
        if name not in tensors:
            raise ConversionError(f"{path}: tensor '{name}' missing")
        return list(tensors[name].shape)

    if "memory_a.rnn.weight_ih_l1" in tensors:
        raise ConversionError(f"{path}: a multi-layer RNN (memory_a.rnn.*_l1); only one GRU "
                              "layer is supported")
    if "memory_a.rnn.weight_ih_l0" not in tensors:
        raise ConversionError(f"{path}: no recurrent layer (memory_a.rnn.weight_ih_l0); only "
                              "recurrent (GRU) policies are supported")
    rows, obs = shape("memory_a.rnn.weight_ih_l0")
    hh = shape("memory_a.rnn.weight_hh_l0")
    if rows % 3 != 0 or hh != [rows, rows // 3]:
        raise ConversionError(f"{path}: memory_a.rnn weights {[rows, obs]} / {hh} are not a GRU "
                              "(an LSTM has 4H rows and is not supported)")
    hidden = rows // 3
    sizes = []
    index, width = 0, hidden
    while f"actor.{index}.weight" in tensors:
        out_dim, in_dim = shape(f"actor.{index}.weight")
        if in_dim != width:
            raise ConversionError(f"{path}: actor.{index}.weight is {[out_dim, in_dim]}, "
                                  f"expected input {width}")
        shape(f"actor.{index}.bias")
        sizes.append(out_dim)
        width = out_dim
        index += 2
    if not sizes:
        raise ConversionError(f"{path}: no actor.0.weight (mlp.0.weight in rsl_rl 4.0+)")
    noise = [k for k in NOISE_KEYS if k in state]
    if not noise:
        last = f"actor.{index - 2}.weight"
        raise ConversionError(
            f"{path}: no std/log_std parameter and the last layer ({last}) gives {sizes[-1]} "
            f"outputs: a state_dependent_std policy (rsl_rl 3.1+), whose last layer outputs the "
            f"mean and the std together ({sizes[-1] // 2} actions x 2). It is not supported: "
            "train with state_dependent_std=False")
    actions = list(state[noise[0]].shape)[-1]
    if actions != sizes[-1]:
        raise ConversionError(f"{path}: the last layer gives {sizes[-1]} outputs but "
                              f"'{noise[0]}' has {actions} actions (a state_dependent_std "
                              "policy?)")
    norm = "actor_obs_normalizer._mean" in tensors
    return f"obs {obs}, GRU {hidden}, MLP {sizes[:-1]}, actions {sizes[-1]}, normalizer {norm}"


def convert(src, dst, activation, action_clip, dtype="F32"):
    """Converts src to dst; raises ConversionError (or ValueError for an option)."""
    import torch

    if activation not in ACTIVATIONS:
        raise ValueError(f"--activation: '{activation}' is not one of {', '.join(ACTIVATIONS)}")
    clip = parse_action_clip(action_clip)
    refuse_exports(src)
    try:
        checkpoint = torch.load(src, map_location="cpu")
    except Exception as e:  # a pickle that is not a torch checkpoint, a truncated file, ...
        raise ConversionError(f"{src}: torch.load failed ({type(e).__name__}: {e}); is it an "
                              "rsl_rl checkpoint?") from None
    state, generation = actor_state(src, checkpoint)
    tensors = actor_tensors(src, state)
    summary = check_layout(src, tensors, state)
    target = torch.float64 if dtype == "F64" else torch.float32
    items = []
    for name in sorted(tensors):
        t = tensors[name].to(target)
        items.append((name, dtype, list(t.shape), t.reshape(-1).tolist()))
    metadata = {"format": FORMAT, "source": os.path.basename(src), "rsl_rl": generation,
                "activation": activation, "action_clip": clip}
    write_safetensors(dst, items, metadata)
    return f"wrote {dst}: {len(items)} tensors; rsl_rl {generation}; {summary}; " \
           f"activation {activation}; action_clip {clip}"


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
    print(convert(pt, st, "elu", "1"))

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
    p.add_argument("--activation", choices=ACTIVATIONS,
                   help="activation between the MLP's Linear layers (rsl_rl's default: elu)")
    p.add_argument("--action-clip", metavar="B|none",
                   help="bound of the mean action in [0.01, 100], or none (rsl_rl and Isaac Lab "
                        "do not clip by default)")
    p.add_argument("--dtype", choices=["f32", "f64"], default="f32",
                   help="tensor type of the written actor (default f32)")
    p.add_argument("--selftest", metavar="OUTDIR",
                   help="build a tiny torch actor, convert it and write torch's outputs")
    a = p.parse_args(argv)
    if a.selftest:
        selftest(a.selftest)
        return 0
    if not (a.checkpoint and a.output):
        p.error("give CHECKPOINT OUTPUT, or --selftest OUTDIR")
    if a.activation is None:
        p.error("--activation is required: a state dict does not record the activation "
                "(rsl_rl's default is elu; give tanh or relu if the policy was trained with it)")
    if a.action_clip is None:
        p.error("--action-clip is required: give the bound the policy was trained with, or none "
                "(rsl_rl and Isaac Lab do not clip by default)")
    try:
        print(convert(a.checkpoint, a.output, a.activation, a.action_clip, a.dtype.upper()))
    except (ConversionError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
