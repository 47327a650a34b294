"""The batched synchronizer equals N single steps, row by row and bit for bit, including rejected
rows (NaN outputs, code < 0, state unchanged) and per-environment resets by mask."""

import numpy as np
import pytest

import phasesync

N = 48


def inputs(rng, k):
    phase = (0.1 * np.arange(N) + k * 1.02 / 62) % 1.0
    cadence = 0.8 + 0.4 * rng.random(N)
    q = 0.3 * rng.standard_normal((N, 6))
    qd = rng.standard_normal((N, 6))
    valid = rng.random(N) > 0.1
    variant = rng.integers(0, 17, N)
    if k % 7 == 3:  # some rejected rows
        q[5, 2] = np.nan
        cadence[11] = -1.0
        variant[17] = 40
    return phase, cadence, q, qd, valid, variant


@pytest.mark.parametrize("mod", [phasesync, phasesync.f32], ids=["f64", "f32"])
@pytest.mark.parametrize("rule", ["HCA", "FC_RESET"])
def test_batched_equals_single_steps(bank, bank32, mod, rule):
    b = bank if mod is phasesync else bank32
    dt = np.dtype(mod.dtype).type
    cfg = mod.SynchronizerConfig(getattr(phasesync.RateRule, rule))
    batch = mod.BatchedSynchronizer(b, cfg, N)
    singles = [mod.Synchronizer(b, cfg) for _ in range(N)]
    rng = np.random.default_rng(1)
    rejected = 0
    for k in range(120):
        phase, cadence, q, qd, valid, variant = inputs(rng, k)
        if k == 60:  # per-environment reset by mask
            mask = np.arange(N) % 3 == 0
            batch.reset(mask, 0.25)
            for i in np.flatnonzero(mask):
                singles[i].reset(0.25)
        out = batch.step(phase, cadence, q, qd, human_phase_valid=valid, variant=variant)
        assert out["joint_position_rad"].shape == (N, 6)
        assert out["preview_joint_position_rad"].shape == (N, 2, 6)
        assert out["delta"].dtype == np.dtype(mod.dtype)
        for i in range(N):
            inp = mod.SynchronizerInput(
                human_phase_cycles=phase[i], human_phase_valid=bool(valid[i]),
                cadence_scale=cadence[i], variant=int(variant[i]), joint_position_rad=q[i],
                joint_velocity_radps=qd[i])
            code = singles[i].check_input(inp)
            if int(code.value) < 0:
                assert out["result"][i] == int(code.value)
                rejected += 1
                assert np.isnan(out["delta"][i]) and np.isnan(out["joint_position_rad"][i]).all()
                continue
            s = singles[i].step(inp)
            assert out["result"][i] == int(s.result.value)  # Ok or HumanPhaseUnavailable
            assert out["delta"][i] == dt(s.delta)
            assert out["delivered_phase_cycles"][i] == s.delivered_phase_cycles
            assert out["robot_phase_cycles"][i] == s.robot_phase_cycles
            assert out["filtered_robot_error_cycles"][i] == s.filtered_robot_error_cycles
            assert out["jumped"][i] == s.jumped
            np.testing.assert_array_equal(out["joint_position_rad"][i],
                                          s.current.joint_position_rad)
            np.testing.assert_array_equal(out["joint_velocity_radps"][i],
                                          s.current.joint_velocity_radps)
            np.testing.assert_array_equal(out["preview_joint_position_rad"][i, 1],
                                          s.previews[1].joint_position_rad)
            np.testing.assert_array_equal(out["torso_orientation_wxyz"][i],
                                          s.current.torso_orientation_wxyz)
        st = batch.state()
        np.testing.assert_array_equal(st["cursor_frame"], [s.cursor.frame for s in singles])
        np.testing.assert_array_equal(st["cursor_cycle"], [s.cursor.cycle for s in singles])
    assert rejected >= 2 * 17  # the NaN and variant rows always; the cadence row when valid


def test_batched_shapes_are_checked(bank):
    batch = phasesync.BatchedSynchronizer(bank, phasesync.SynchronizerConfig(), 4)
    with pytest.raises(ValueError, match=r"human_phase_cycles: expected shape \(4,\)"):
        batch.step(np.zeros(5))
    with pytest.raises(ValueError, match=r"joint_position_rad: expected shape \(4, 6\)"):
        batch.step(np.zeros(4), joint_position_rad=np.zeros((4, 5)))
    out = batch.step(0.5)  # scalars broadcast
    assert (out["result"] == 0).all()


def test_batched_has_room_for_32_candidates(bank):
    cfg = phasesync.SynchronizerConfig()
    cfg.estimator.num_candidates = 33
    phasesync.Synchronizer(bank, cfg)  # the single one has room for 64
    with pytest.raises(ValueError, match="num_candidates must be in"):
        phasesync.BatchedSynchronizer(bank, cfg, 4)
    cfg.estimator.num_candidates = 32
    assert phasesync.BatchedSynchronizer(bank, cfg, 4).num_envs == 4
