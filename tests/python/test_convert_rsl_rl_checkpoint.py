"""tools/convert_rsl_rl_checkpoint.py on checkpoints saved by the real rsl_rl classes of releases
2.2.4, 3.3.0 and 5.4.2 (tests/data/rsl_rl-checkpoints/README.md): every fixture converts to
exactly the policy files shipped next to it (which the C++ test [rsl_rl] runs), and the Python
actor reproduces rsl_rl's actions to <= 1e-5 (float) and <= 1e-12 (double). Each kind of file
the converter refuses has a test of its message. Needs Debian's python3-torch."""

import contextlib
import io
import json
import subprocess
import sys

import numpy as np
import pytest
import torch

import phasesync
from conftest import FIXTURES, REPO, RSL_RL_FOLDERS

TOOL = REPO / "tools" / "convert_rsl_rl_checkpoint.py"


sys.path.insert(0, str(TOOL.parent))
import convert_rsl_rl_checkpoint as tool  # noqa: E402


class Run:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def convert(*args):
    """The tool's main() in this process (torch is imported once), as the command line runs it."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = tool.main([str(a) for a in args])
        except SystemExit as e:  # argparse's usage errors
            code = e.code
    return Run(code, out.getvalue(), err.getvalue())


def test_command_line():
    r = subprocess.run([sys.executable, str(TOOL), str(FIXTURES / "v3.3.0" / "model_1500.pt"),
                        "/nonexistent/dir/p.safetensors", "--activation", "elu"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--action-clip is required" in r.stderr


def activation(folder):
    return "tanh" if folder.endswith("tanh") else "elu"


def observations(folder):
    rows = []
    for line in (FIXTURES / folder / "obs.txt").read_text().splitlines():
        tag, *values = line.split()
        rows.append((tag == "R", np.array([float(v) for v in values])))
    return rows


@pytest.mark.parametrize("folder", RSL_RL_FOLDERS)
@pytest.mark.parametrize("dtype", ["f32", "f64"])
def test_fixture_converts_to_the_shipped_file(tmp_path, folder, dtype):
    out = tmp_path / f"policy_{dtype}.safetensors"
    r = convert(FIXTURES / folder / "model_1500.pt", out, "--activation", activation(folder),
                "--action-clip", "none", "--dtype", dtype)
    assert r.returncode == 0, r.stderr
    assert "actions 6" in r.stdout and "action_clip none" in r.stdout
    assert out.read_bytes() == (FIXTURES / folder / f"policy_{dtype}.safetensors").read_bytes()


@pytest.mark.parametrize("folder", RSL_RL_FOLDERS)
def test_python_actor_reproduces_rsl_rl(folder):
    expected = json.loads((FIXTURES / folder / "torch_actions.json").read_text())
    worst = {}
    for dtype, mod, tol in (("f32", phasesync.f32, 1e-5), ("f64", phasesync, 1e-12)):
        actor = mod.RecurrentActor(str(FIXTURES / folder / f"policy_{dtype}.safetensors"))
        assert actor.action_clip == float("inf")
        assert actor.activation.name == activation(folder).upper()
        got = []
        for reset, obs in observations(folder):
            if reset:
                actor.reset()
            got.append(actor.act(obs))
        want = np.array(expected[dtype])
        worst[dtype] = np.abs(np.array(got) - want).max()
        assert worst[dtype] <= tol
        assert (np.abs(want) > 1).any()  # a bound of 1 would have been caught
    print(f"{folder}: worst |Python - rsl_rl| float {worst['f32']:.1e}, double {worst['f64']:.1e}")


def test_activation_and_bound_are_required(tmp_path):
    pt = FIXTURES / "v3.3.0" / "model_1500.pt"
    r = convert(pt, tmp_path / "p.safetensors", "--action-clip", "none")
    assert r.returncode == 2 and "--activation is required: a state dict does not record" in r.stderr
    r = convert(pt, tmp_path / "p.safetensors", "--activation", "elu")
    assert r.returncode == 2 and "--action-clip is required" in r.stderr
    for bad in ("0", "1e9", "four", "nan"):
        r = convert(pt, tmp_path / "p.safetensors", "--activation", "elu", "--action-clip", bad)
        assert r.returncode == 1
        assert f"--action-clip: '{bad}' is not a number in [0.01, 100] or 'none'" in r.stderr
    assert not (tmp_path / "p.safetensors").exists()
    r = convert(pt, tmp_path / "p.safetensors", "--activation", "relu", "--action-clip", "2.5")
    assert r.returncode == 0
    actor = phasesync.RecurrentActor(str(tmp_path / "p.safetensors"))
    assert actor.action_clip == 2.5 and actor.activation == phasesync.Activation.RELU


def refused(tmp_path, path, pattern):
    r = convert(path, tmp_path / "out.safetensors", "--activation", "elu", "--action-clip", "none")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    assert r.stderr.startswith(f"error: {path}: "), r.stderr
    assert pattern in r.stderr, r.stderr
    assert not (tmp_path / "out.safetensors").exists()


class Tiny(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.gru = torch.nn.GRU(70, 8)
        self.mlp = torch.nn.Linear(8, 6)

    def forward(self, x):
        y, _ = self.gru(x)
        return self.mlp(y)


@pytest.mark.filterwarnings("ignore")
def test_torchscript_export_is_refused(tmp_path):
    path = tmp_path / "policy.pt"
    torch.jit.script(Tiny()).save(str(path))
    refused(tmp_path, path, "a TorchScript export")


@pytest.mark.filterwarnings("ignore")  # torch's tracer warnings while exporting the GRU
def test_onnx_export_is_refused(tmp_path):
    path = tmp_path / "policy.onnx"
    torch.onnx.export(Tiny(), torch.zeros(1, 1, 70), str(path))
    refused(tmp_path, path, "an ONNX export")
    # The same bytes under another name are recognized too.
    other = tmp_path / "policy.bin"
    other.write_bytes(path.read_bytes())
    refused(tmp_path, other, "an ONNX export")


def state_dependent_std(checkpoint, key_state, last, noise):
    state = checkpoint[key_state]
    for k in noise:
        state.pop(k, None)
    state[f"{last}.weight"] = torch.zeros(12, 8)
    state[f"{last}.bias"] = torch.zeros(12)
    return checkpoint


def test_state_dependent_std_is_refused(tmp_path):
    c3 = torch.load(FIXTURES / "v3.3.0" / "model_1500.pt", map_location="cpu")
    path3 = tmp_path / "sds3.pt"
    torch.save(state_dependent_std(c3, "model_state_dict", "actor.6", ["std"]), path3)
    refused(tmp_path, path3, "a state_dependent_std policy (rsl_rl 3.1+)")
    c5 = torch.load(FIXTURES / "v5.4.2" / "model_1500.pt", map_location="cpu")
    path5 = tmp_path / "sds5.pt"
    torch.save(state_dependent_std(c5, "actor_state_dict", "mlp.6", ["distribution.std_param"]),
               path5)
    refused(tmp_path, path5, "(6 actions x 2)")


def test_other_files_are_refused(tmp_path):
    c = torch.load(FIXTURES / "v3.3.0" / "model_1500.pt", map_location="cpu")
    lstm = dict(c)
    lstm["model_state_dict"] = dict(c["model_state_dict"])
    lstm["model_state_dict"]["memory_a.rnn.weight_hh_l0"] = torch.zeros(64, 16)
    lstm["model_state_dict"]["memory_a.rnn.weight_ih_l0"] = torch.zeros(64, 70)
    torch.save(lstm, tmp_path / "lstm.pt")
    refused(tmp_path, tmp_path / "lstm.pt", "an LSTM has 4H rows and is not supported")
    deep = dict(c)
    deep["model_state_dict"] = dict(c["model_state_dict"])
    deep["model_state_dict"]["memory_a.rnn.weight_ih_l1"] = torch.zeros(48, 16)
    torch.save(deep, tmp_path / "deep.pt")
    refused(tmp_path, tmp_path / "deep.pt", "a multi-layer RNN")
    torch.save({"state_dict": {}}, tmp_path / "other.pt")
    refused(tmp_path, tmp_path / "other.pt", "is it an rsl_rl checkpoint?")
    (tmp_path / "text.pt").write_text("not a checkpoint\n")
    refused(tmp_path, tmp_path / "text.pt", "torch.load failed")
    mlp = dict(c)
    mlp["model_state_dict"] = {k: v for k, v in c["model_state_dict"].items()
                               if not k.startswith("memory_a.")}
    torch.save(mlp, tmp_path / "mlp.pt")
    refused(tmp_path, tmp_path / "mlp.pt", "only recurrent (GRU) policies are supported")


def test_loader_refuses_a_file_of_the_old_converter(tmp_path):
    from convert_rsl_rl_checkpoint import write_safetensors
    src = FIXTURES / "v3.3.0" / "policy_f32.safetensors"
    import struct
    raw = src.read_bytes()
    n = struct.unpack("<Q", raw[:8])[0]
    header = json.loads(raw[8:8 + n])
    header.pop("__metadata__")
    blob = raw[8 + n:]
    tensors = []
    for name, t in header.items():
        b, e = t["data_offsets"]
        values = struct.unpack(f"<{(e - b) // 4}f", blob[b:e])
        tensors.append((name, "F32", t["shape"], values))
    old = tmp_path / "old.safetensors"
    write_safetensors(str(old), tensors, {"format": "rsl_rl actor", "source": "model.pt"})
    with pytest.raises(ValueError, match="did not record the action bound"):
        phasesync.RecurrentActor(str(old))
