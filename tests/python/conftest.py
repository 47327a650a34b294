"""Shared fixtures of the Python tests (docs/python.md). Run from the repository root with the
build tree's package on the path:

    PYTHONPATH=build/python PHASESYNC_BUILD_DIR=build /usr/bin/python3 -m pytest tests/python
"""

import os
import pathlib

import pytest

import phasesync

REPO = pathlib.Path(__file__).resolve().parents[2]
FIXTURES = REPO / "tests" / "data" / "rsl_rl-checkpoints"
RSL_RL_FOLDERS = sorted(p.name for p in FIXTURES.iterdir() if p.is_dir())


def build_dir():
    d = os.environ.get("PHASESYNC_BUILD_DIR")
    if not d:
        d = str(pathlib.Path(phasesync.__file__).resolve().parents[2])
    return pathlib.Path(d)


@pytest.fixture(scope="session")
def bank():
    return phasesync.MotionBank.paper(phasesync.default_gait_csv())


@pytest.fixture(scope="session")
def bank32():
    return phasesync.f32.MotionBank.paper(phasesync.default_gait_csv())


@pytest.fixture(scope="session")
def reference_exe():
    exe = build_dir() / "python" / "phasesync_python_reference"
    assert exe.is_file(), f"{exe} missing: build the target phasesync_python_reference"
    return str(exe)


@pytest.fixture(scope="session")
def sim_exe():
    exe = build_dir() / "sim" / "phasesync-sim"
    assert exe.is_file(), f"{exe} missing: build the target phasesync-sim"
    return str(exe)
