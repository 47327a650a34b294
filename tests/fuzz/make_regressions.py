#!/usr/bin/env python3
"""Writes the regression inputs of the fuzz harnesses (tests/fuzz/regressions/<harness>/): the
loader defects found by fuzzing and the limits they led to (docs/decisions.md, "Untrusted
files and command lines"), as small files. Run from anywhere; the output is
committed, this script documents how each file was made.  python3 tests/fuzz/make_regressions.py
"""
import json
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "regressions")


def safetensors(header, buffer=b"", raw=False):
    text = header if raw else json.dumps(header, separators=(",", ":"))
    data = text.encode()
    return struct.pack("<Q", len(data)) + data + buffer


def write(harness, name, data):
    os.makedirs(os.path.join(ROOT, harness), exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(ROOT, harness, name), mode) as f:
        f.write(data)


I64_MAX = 2**63 - 1
t0 = {"dtype": "F32", "shape": [0, I64_MAX], "data_offsets": [0, 0]}
# Found by fuzzing: a zero-element tensor [0, 2^63-1] hung the actor loader (Eigen looped over the columns).
hang = safetensors({"memory_a.rnn.weight_ih_l0": t0})
assert len(hang) <= 112
for h in ("safetensors", "recurrent_actor"):
    write(h, "shape_0_x_int64max.safetensors", hang)
# The same inside a complete actor file, so the actor's own loading code is reached.
actor = {}
for name in ("weight_ih_l0", "weight_hh_l0"):
    actor["memory_a.rnn." + name] = t0
for name in ("bias_ih_l0", "bias_hh_l0"):
    actor["memory_a.rnn." + name] = {"dtype": "F32", "shape": [0], "data_offsets": [0, 0]}
actor["actor.0.weight"] = t0
actor["actor.0.bias"] = {"dtype": "F32", "shape": [0], "data_offsets": [0, 0]}
write("recurrent_actor", "actor_all_0_x_int64max.safetensors", safetensors(actor))
# Found by fuzzing: g != 3 * h overflowed for a GRU hidden size above INT64_MAX / 3.
h = I64_MAX // 3 + 1
gru = dict(actor)
gru["memory_a.rnn.weight_hh_l0"] = {"dtype": "F32", "shape": [0, h], "data_offsets": [0, 0]}
write("recurrent_actor", "gru_hidden_above_int64max_div3.safetensors", safetensors(gru))
# Zero extents beside small ones: refused by the actor ("extent must be in [1, ...]").
small = {k: dict(v, shape=[0, 4] if len(v["shape"]) == 2 else [0]) for k, v in actor.items()}
write("recurrent_actor", "actor_zero_extents.safetensors", safetensors(small))
# Found by fuzzing: the header parser spent ~100 bytes per 2 header bytes. Long arrays and objects are now
# refused at max_container_items; here at 5000 entries (the 20 MB header is in
# tests/test_safetensors.cpp, which measures the parser's memory).
long_shape = {"n": {"dtype": "F32", "shape": [0] * 5000, "data_offsets": [0, 0]}}
write("safetensors", "shape_5000_entries.safetensors", safetensors(long_shape))
meta = {"__metadata__": {"k%d" % i: "" for i in range(5000)}}
write("safetensors", "metadata_5000_entries.safetensors", safetensors(meta))
write("safetensors", "shape_33_dims.safetensors",
      safetensors({"n": {"dtype": "F32", "shape": [1] * 33, "data_offsets": [0, 4]}}, b"\0" * 4))
write("safetensors", "extent_above_cap.safetensors",
      safetensors({"n": {"dtype": "F16", "shape": [0, 2**24 + 1], "data_offsets": [0, 0]}}))
# Found by fuzz_safetensors: a tensor name with an escaped newline made a two-line message.
newline = safetensors('{"memory_a.\\n.weight_ih_l0":{"dtype":"F32","shape":[0,9223372036854775807],'
                      '"data_offsets":[0,0]}}', raw=True)
write("safetensors", "name_with_newline.safetensors", newline)
write("recurrent_actor", "name_with_newline.safetensors", newline)
write("safetensors", "header_length_max.safetensors", struct.pack("<Q", 2**64 - 1) + b"{}")
write("safetensors", "nested_arrays.safetensors", safetensors('{"a":' + "[" * 64 + "]" * 64 + "}",
                                                               raw=True))
# Reconstructor: the shape check sees a tensor of the right name with an absurd shape.
write("joint_angle_reconstructor", "input_mean_0_x_int64max.safetensors",
      safetensors({"input_mean": t0}))
write("joint_angle_reconstructor", "duplicate_key.safetensors",
      safetensors('{"input_mean":{},"input_mean":{}}', raw=True))

# CSV loaders: a line of many commas (split_fields stops at kCsvMaxFields cells), a huge integer,
# NaN and a truncated file.
commas = "," * 10000 + "\n"
write("motion_bank_csv", "many_commas.csv",
      "# phasesync motion bank v1\nframes_per_cycle=3\nframe_rate_hz=60\nnum_variants=1\n"
      "[variants]\n" + commas)
write("motion_bank_csv", "frames_wrap.csv",
      "# phasesync motion bank v1\nframes_per_cycle=4294967299\nframe_rate_hz=60\n"
      "num_variants=1\n[variants]\n")
write("motion_bank_csv", "frame_rate_nan.csv",
      "# phasesync motion bank v1\nframes_per_cycle=3\nframe_rate_hz=nan\nnum_variants=1\n")
write("nominal_gait_csv", "many_commas.csv", commas)
write("nominal_gait_csv", "header_only.csv",
      "percent_cycle,hip_r_mean,knee_r_mean,ankle_r_mean,hip_l_mean,knee_l_mean,ankle_l_mean\n")
write("imu_csv", "many_commas.csv", commas)
cols = ["time_s"] + ["c%d" % i for i in range(21)]
write("imu_csv", "wrong_header.csv", ",".join(cols) + "\n" + ",".join(["0"] * 22) + "\n")
