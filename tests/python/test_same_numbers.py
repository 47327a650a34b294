"""The Python objects give the same numbers as the C++ API on the same inputs: every output of the
synchronizer (all four rules), the robot- and human-phase estimators, the recurrent actor and
Eq. 7 is compared bit for bit with tests/python/reference_steps.cpp, which calls the headers
directly and prints hex floats. Double and float."""

import subprocess

import numpy as np
import pytest

import phasesync
from conftest import FIXTURES, REPO

TEST_POLICY = str(REPO / "data" / "models" / "test_policy.safetensors")


def run_reference(exe, text):
    out = subprocess.run([exe], input=text, capture_output=True, text=True, check=True).stdout
    return [line.split() for line in out.splitlines()]


def hexs(values):
    return " ".join(float(v).hex() for v in values)


def parse(tokens):
    return [float.fromhex(t) for t in tokens]


def walking_inputs(rng, n, bank):
    """Realistic inputs: a human clock at a varying cadence, encoders near the reference."""
    q = bank.joint_positions_rad(0)
    qd = bank.joint_velocities_radps(0)
    rows, phase = [], 0.3
    for k in range(n):
        cadence = 1.0 + 0.2 * np.sin(0.01 * k)
        phase += cadence / 62.0
        i = int(phase * 62 + 3) % 62
        valid = not (200 <= k < 230)  # a human-phase dropout
        rows.append([phase % 1.0, float(valid), 0.0, cadence, k // 400 % 3,
                     *(q[i] + 0.03 * rng.standard_normal(6)),
                     *(cadence * qd[i] + 0.1 * rng.standard_normal(6)), 0.0, 1 / 60])
    return rows


@pytest.mark.parametrize("dtype", ["f64", "f32"])
@pytest.mark.parametrize("rule", ["FC", "FC_RESET", "RRC", "HCA"])
def test_synchronizer_bit_identical(reference_exe, bank, bank32, dtype, rule):
    mod = phasesync if dtype == "f64" else phasesync.f32
    b = bank if dtype == "f64" else bank32
    rows = walking_inputs(np.random.default_rng(3), 900, bank)
    ref = run_reference(reference_exe, f"sync {dtype} {rule} {len(rows)}\n" +
                        "".join(hexs(r) + "\n" for r in rows))
    sync = mod.Synchronizer(b, mod.SynchronizerConfig(getattr(phasesync.RateRule, rule)))
    jumps = 0
    for r, expected in zip(rows, ref):
        inp = mod.SynchronizerInput(
            human_phase_cycles=r[0], human_phase_valid=bool(r[1]), human_phase_age_s=r[2],
            cadence_scale=r[3], variant=int(r[4]), joint_position_rad=np.array(r[5:11]),
            joint_velocity_radps=np.array(r[11:17]), encoder_age_s=r[17], dt_s=r[18])
        out = sync.step(inp)
        jumps += out.jumped
        assert int(expected[0]) == int(out.result.value)
        got = [out.delta, out.playback_scale, out.delivered_phase_cycles, out.robot_phase_cycles,
               out.human_error_cycles, out.filtered_robot_error_cycles,
               out.raw_robot_offset_cycles, out.estimator_cost, out.jump_cycles,
               *out.current.joint_position_rad, *out.current.joint_velocity_radps,
               *out.previews[0].joint_position_rad, *out.previews[1].joint_position_rad,
               *out.current.torso_orientation_wxyz, sync.cursor.frame]
        assert got == parse(expected[1:-1])  # exact equality, every bit
        assert sync.cursor.cycle == int(expected[-1])
    if rule == "FC_RESET":
        assert jumps > 0  # the reset path ran


@pytest.mark.parametrize("dtype", ["f64", "f32"])
def test_previews_are_the_joint_states_of_the_frames_there(bank, bank32, dtype):
    mod = phasesync if dtype == "f64" else phasesync.f32
    b = bank if dtype == "f64" else bank32
    sync = mod.Synchronizer(b, mod.SynchronizerConfig(phasesync.RateRule.HCA))
    for r in walking_inputs(np.random.default_rng(4), 120, bank):
        out = sync.step(mod.SynchronizerInput(
            human_phase_cycles=r[0], cadence_scale=r[3], variant=int(r[4]),
            joint_position_rad=np.array(r[5:11]), joint_velocity_radps=np.array(r[11:17]),
            dt_s=r[18]))
        for p in out.previews:
            assert isinstance(p, mod.PreviewFrame)
            whole = b.query(int(r[4]), p.cursor.frame, p.cursor.cycle, p.playback_scale)
            assert p.phase_cycles == whole.phase_cycles
            assert np.array_equal(p.joint_position_rad, whole.joint_position_rad)
            assert np.array_equal(p.joint_velocity_radps, whole.joint_velocity_radps)


@pytest.mark.parametrize("dtype", ["f64", "f32"])
def test_robot_estimator_bit_identical(reference_exe, bank, bank32, dtype):
    mod = phasesync if dtype == "f64" else phasesync.f32
    b = bank if dtype == "f64" else bank32
    rng = np.random.default_rng(5)
    q, qd = bank.joint_positions_rad(1), bank.joint_velocities_radps(1)
    rows = []
    for k in range(300):
        frame = (0.37 * k) % 62
        i = int(frame + 2) % 62
        rows.append([1, frame, k // 170, 1.1, *(q[i] + 0.02 * rng.standard_normal(6)),
                     *(qd[i] + 0.05 * rng.standard_normal(6))])
    ref = run_reference(reference_exe, f"robot {dtype} {len(rows)}\n" +
                        "".join(hexs(r) + "\n" for r in rows))
    est = mod.RobotPhaseEstimator(b)
    for r, expected in zip(rows, ref):
        cursor = mod.PhaseCursor()
        cursor.frame, cursor.cycle = r[1], int(r[2])
        out = est.update(int(r[0]), cursor, r[3], np.array(r[4:10]), np.array(r[10:16]))
        assert [out.raw_offset_cycles, out.filtered_offset_cycles, out.robot_phase_cycles,
                out.best_cost] == parse(expected[1:])


@pytest.mark.parametrize("dtype", ["f64", "f32"])
def test_human_estimator_bit_identical(reference_exe, bank, dtype):
    mod = phasesync if dtype == "f64" else phasesync.f32
    hip = bank.joint_positions_rad(0)[:, 0]
    rng = np.random.default_rng(9)
    rows, phase = [], 0.0
    for k in range(1500):
        phase += 1.05 / 62
        x = np.interp((phase % 1) * 62, np.arange(63), np.append(hip, hip[0]))
        thigh = float("nan") if k < 700 else 2.0 * np.cos(2 * np.pi * phase)
        rows.append([x + 0.005 * rng.standard_normal(), 1 / 60, thigh])
    ref = run_reference(reference_exe, f"human {dtype} {len(rows)}\n" +
                        "".join(hexs(r) + "\n" for r in rows))
    est = mod.HumanPhaseEstimator()
    valid = 0
    for r, expected in zip(rows, ref):
        out = est.step(r[0], r[1], None if np.isnan(r[2]) else r[2])
        assert [out.phase_cycles, out.cadence_scale, out.frequency_hz,
                out.confidence] == parse(expected[1:5])
        assert int(out.valid) == int(expected[5])
        valid += out.valid
    assert valid > 500  # it locked, so the whole estimator ran


@pytest.mark.parametrize("dtype", ["f64", "f32"])
@pytest.mark.parametrize("policy", [TEST_POLICY,
                                    str(FIXTURES / "v3.3.0-tanh" / "policy_f64.safetensors")])
def test_actor_bit_identical(reference_exe, dtype, policy):
    mod = phasesync if dtype == "f64" else phasesync.f32
    actor = mod.RecurrentActor(policy)
    rng = np.random.default_rng(2)
    lines = []
    for k in range(40):
        lines.append("R" if k == 20 else hexs(2 * rng.standard_normal(actor.observation_size)))
    ref = run_reference(reference_exe, f"actor {dtype} {policy} {len(lines)}\n" +
                        "".join(line + "\n" for line in lines))
    for line, expected in zip(lines, ref):
        if line == "R":
            actor.reset()
            continue
        a = actor.act(np.array([float.fromhex(t) for t in line.split()]))
        assert list(a) == parse(expected[1:])


def test_eq7_bit_identical(reference_exe):
    a = np.random.default_rng(4).uniform(-6, 6, size=(50, 6))
    ref = run_reference(reference_exe, f"eq7 {len(a)}\n" + "".join(hexs(r) + "\n" for r in a))
    q = phasesync.action_to_joint_targets(a)
    assert q.shape == (50, 6)
    for row, expected in zip(q, ref):
        assert list(row) == parse(expected[1:])
    # Eq. 7 by hand: clip(q0 + 0.5 clip(a, -4, 4), q_min, q_max).
    by_hand = np.clip(phasesync.NEUTRAL_POSE_RAD + 0.5 * np.clip(a, -4, 4),
                      phasesync.JOINT_LOWER_RAD, phasesync.JOINT_UPPER_RAD)
    np.testing.assert_array_equal(q, by_hand)


def test_circular_helpers():
    x = np.array([-1.25, -0.5, 0.0, 0.49, 0.5, 2.75])
    np.testing.assert_array_equal(phasesync.wrap_unit_cycles(x), [0.75, 0.5, 0.0, 0.49, 0.5, 0.75])
    np.testing.assert_array_equal(phasesync.wrap_signed_cycles(x),
                                  [-0.25, -0.5, 0.0, 0.49, -0.5, -0.25])
    assert phasesync.circular_difference_cycles(0.05, 0.95) == pytest.approx(0.1)
    assert phasesync.f32.wrap_unit_cycles(np.float32(1.25)) == np.float32(0.25)
