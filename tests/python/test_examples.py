"""The Python examples run (short versions) and write what they say."""

import os
import subprocess
import sys

from conftest import REPO


def run(script, *args):
    env = dict(os.environ)
    return subprocess.run([sys.executable, str(REPO / "examples" / "python" / script), *args],
                          capture_output=True, text=True, env=env, check=True).stdout


def test_kinematic_signal_test_writes_a_png(tmp_path):
    png = tmp_path / "kinematic.png"
    out = run("01_kinematic_signal_test.py", "--duration", "20", "--out", str(png))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    mae = {}
    for line in out.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 3 and cells[0] in ("FC", "FC reset", "RRC", "HCA"):
            mae[cells[0]] = float(cells[1])
    assert set(mae) == {"FC", "FC reset", "RRC", "HCA"}
    # The scenario's claim (as in the C++ example's check): HCA beats RRC and FC continuation.
    assert mae["HCA"] < mae["RRC"] - 1 and mae["HCA"] < mae["FC"] - 1


def test_batched_loop_runs():
    out = run("02_batched_4096.py", "--envs", "256", "--steps", "120")
    assert out.startswith("256 environments x 120 steps (float64): step median ")
