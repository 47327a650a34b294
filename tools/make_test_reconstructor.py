#!/usr/bin/env python3
"""Generate the shipped test model of the joint-angle reconstructor and its expected outputs.

    /usr/bin/python3 tools/make_test_reconstructor.py      # needs torch (offline tool)

  tests/data/test_reconstructor.safetensors   F32, random weights, the layout of
                                              include/phasesync/joint_angle_reconstructor.hpp
  tests/data/test_reconstructor_expected.json a fixed 44-sample IMU sequence and, after each
                                              sample, the expected validity and hip/knee/ankle

The expected values come from an implementation independent of the C++ header: torch's own
modules (nn.Conv1d after a left F.pad, nn.TransformerEncoderLayer(norm_first=True,
batch_first=True) with torch's causal mask, nn.LayerNorm, nn.Linear), run in float64 on a fresh
window of the last 32 raw samples at every step. The weights and the inputs are rounded to float32
first, so the file holds exactly the numbers the expected values were computed from.
Sizes are the defaults of phasesync::ReconstructorDims (the shipped architecture).
"""

import json
import math
import os
import sys

import torch
import torch.nn.functional as tf
from torch import nn

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from convert_rsl_rl_checkpoint import write_safetensors  # noqa: E402

CHANNELS, WINDOW, KERNEL, CONV, MODEL, HEADS, FF, LAYERS, JOINTS = 18, 32, 5, 32, 32, 4, 64, 2, 3
EPS = 1e-5
SAMPLES = 44
SEED = 20261212


class Reconstructor(nn.Module):
    def __init__(self):
        super().__init__()
        self.register_buffer("input_mean", torch.zeros(CHANNELS))
        self.register_buffer("input_std", torch.ones(CHANNELS))
        self.conv1 = nn.Conv1d(CHANNELS, CONV, KERNEL)
        self.conv2 = nn.Conv1d(CONV, MODEL, KERNEL)
        self.pos_embedding = nn.Parameter(torch.zeros(WINDOW, MODEL))
        self.layers = nn.ModuleList([
            nn.TransformerEncoderLayer(MODEL, HEADS, FF, dropout=0.0, activation="relu",
                                       layer_norm_eps=EPS, batch_first=True, norm_first=True)
            for _ in range(LAYERS)])
        self.final_norm = nn.LayerNorm(MODEL, eps=EPS)
        self.head = nn.Linear(MODEL, JOINTS)
        self.register_buffer("target_mean", torch.zeros(JOINTS))
        self.register_buffer("target_std", torch.ones(JOINTS))

    def forward(self, raw):  # raw [B, WINDOW, CHANNELS] -> angles [B, JOINTS] at the last sample
        x = ((raw - self.input_mean) / self.input_std).transpose(1, 2)  # [B, C, W]
        x = torch.relu(self.conv1(tf.pad(x, (KERNEL - 1, 0))))
        x = torch.relu(self.conv2(tf.pad(x, (KERNEL - 1, 0))))
        z = x.transpose(1, 2) + self.pos_embedding
        mask = nn.Transformer.generate_square_subsequent_mask(WINDOW).to(z.dtype)
        for layer in self.layers:
            z = layer(z, src_mask=mask)
        y = self.head(self.final_norm(z[:, -1, :]))
        return y * self.target_std + self.target_mean


def f32(t):
    return t.to(torch.float32).to(torch.float64)


def imu_sequence(gen):
    """A gait-like two-IMU sequence: accelerations around gravity, gyros and angles oscillating."""
    t = torch.arange(SAMPLES, dtype=torch.float64) / 19.75
    cols = []
    for c in range(CHANNELS):
        kind = (c % 9) // 3  # 0 acc, 1 gyro, 2 orientation
        amp = [3.0, 2.0, 0.4][kind]
        offset = [9.81 if c % 3 == 2 else 0.0, 0.0, 0.1 * (c % 3)][kind]
        phase = float(torch.rand(1, generator=gen)) * 2 * math.pi
        noise = 0.1 * amp * torch.randn(SAMPLES, generator=gen, dtype=torch.float64)
        cols.append(offset + amp * torch.sin(2 * math.pi * 0.9 * t + phase) + noise)
    return f32(torch.stack(cols, dim=1))  # [SAMPLES, CHANNELS]


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    torch.manual_seed(SEED)
    gen = torch.Generator().manual_seed(SEED)
    model = Reconstructor().double()
    with torch.no_grad():
        # torch's default init everywhere, plus non-trivial normalizers, LayerNorm affines and
        # positional embedding so that every tensor of the file matters.
        imu = imu_sequence(gen)
        model.input_mean.copy_(imu.mean(0) + 0.1 * torch.randn(CHANNELS, generator=gen,
                                                               dtype=torch.float64))
        model.input_std.copy_(imu.std(0) * (0.8 + 0.4 * torch.rand(CHANNELS, generator=gen,
                                                                   dtype=torch.float64)))
        model.pos_embedding.copy_(0.5 * torch.randn(WINDOW, MODEL, generator=gen,
                                                    dtype=torch.float64))
        for name, p in model.named_parameters():
            if "norm" in name:
                base = 1.0 if name.endswith("weight") else 0.0
                p.copy_(base + 0.2 * torch.randn(p.shape, generator=gen, dtype=torch.float64))
        model.target_mean.copy_(torch.tensor([0.2, 0.5, -0.05], dtype=torch.float64))
        model.target_std.copy_(torch.tensor([0.35, 0.4, 0.15], dtype=torch.float64))
        for p in list(model.parameters()) + list(model.buffers()):
            p.copy_(f32(p))
    model.eval()

    state = model.state_dict()
    tensors = [(name, "F32", list(v.shape), v.reshape(-1).tolist()) for name, v in state.items()]
    weights = os.path.join(root, "tests", "data", "test_reconstructor.safetensors")
    os.makedirs(os.path.dirname(weights), exist_ok=True)
    write_safetensors(weights, tensors, {
        "format": "phasesync.joint_angle_reconstructor.v1", "layer_norm_eps": repr(EPS),
        "generator": "tools/make_test_reconstructor.py"})

    samples = []
    with torch.no_grad():
        for t in range(SAMPLES):
            valid = t + 1 >= WINDOW
            if valid:
                angles = model(imu[t + 1 - WINDOW:t + 1].unsqueeze(0))[0].tolist()
            else:
                angles = model.target_mean.tolist()  # warm-up: the header holds the training mean
            # 1/0: the project's strict JSON reader has no true/false.
            samples.append({"imu": imu[t].tolist(), "valid": int(valid), "angles_rad": angles})
    expected = {
        "model": "tests/data/test_reconstructor.safetensors",
        "source": "tools/make_test_reconstructor.py (torch modules, float64, one window per step)",
        "window": WINDOW, "channels": CHANNELS, "joints": JOINTS,
        "samples": samples,
    }
    out = os.path.join(root, "tests", "data", "test_reconstructor_expected.json")
    with open(out, "w") as f:
        json.dump(expected, f, indent=1)
        f.write("\n")
    spread = max(abs(a - b) for s in samples[WINDOW:] for a, b in
                 zip(s["angles_rad"], samples[WINDOW - 1]["angles_rad"]))
    print(f"wrote {weights} ({os.path.getsize(weights)} bytes) and {out}; "
          f"largest change of an output over the valid steps: {spread:.3f} rad")


if __name__ == "__main__":
    main()
