"""A rejected input raises phasesync.RejectedInput (a ValueError) with the library's code and
changes nothing: after the rejection, an object steps exactly like a twin that never saw it."""

import numpy as np
import pytest

import phasesync

NAN = float("nan")


def good_input(k):
    return dict(human_phase_cycles=(0.2 + k / 60) % 1.0, cadence_scale=1.05,
                joint_position_rad=0.1 * np.sin(np.arange(6) + k),
                joint_velocity_radps=0.3 * np.cos(np.arange(6) + k))


BAD = [
    ("ErrorNonFinite", dict(dt_s=NAN)),
    ("ErrorNonFinite", dict(joint_position_rad=np.array([0, 0, NAN, 0, 0, 0.0]))),
    ("ErrorNonFinite", dict(human_phase_cycles=float("inf"))),
    ("ErrorNonPositiveTimeStep", dict(dt_s=0.0)),
    ("ErrorNonPositiveTimeStep", dict(dt_s=-1 / 60)),
    ("ErrorNonPositiveCadence", dict(cadence_scale=0.0)),
    ("ErrorNonPositiveCadence", dict(cadence_scale=-1.0)),
    ("ErrorIndexOutOfRange", dict(variant=17)),
    ("ErrorIndexOutOfRange", dict(variant=-1)),
    ("ErrorStaleSensor", dict(encoder_age_s=1.0)),
    ("ErrorStaleSensor", dict(encoder_age_s=-0.01)),
]


def outputs(out):
    return (out.result, out.delta, out.delivered_phase_cycles, out.robot_phase_cycles,
            out.filtered_robot_error_cycles, tuple(out.current.joint_position_rad),
            out.diagnostics.steps)


@pytest.mark.parametrize("mod", [phasesync, phasesync.f32], ids=["f64", "f32"])
@pytest.mark.parametrize("code,bad", BAD, ids=[f"{c}-{i}" for i, (c, _) in enumerate(BAD)])
def test_synchronizer_rejection_changes_nothing(bank, bank32, mod, code, bad):
    b = bank if mod is phasesync else bank32
    cfg = mod.SynchronizerConfig(phasesync.RateRule.HCA)
    sync, twin = mod.Synchronizer(b, cfg), mod.Synchronizer(b, cfg)
    for k in range(30):
        sync.step(mod.SynchronizerInput(**good_input(k)))
        twin.step(mod.SynchronizerInput(**good_input(k)))
    inp = mod.SynchronizerInput(**{**good_input(30), **bad})
    assert sync.check_input(inp).name == code
    with pytest.raises(ValueError, match=f"^{code}: Synchronizer.step: .*nothing changed"):
        sync.step(inp)
    assert (sync.cursor.frame, sync.cursor.cycle) == (twin.cursor.frame, twin.cursor.cycle)
    for k in range(30, 60):
        assert outputs(sync.step(mod.SynchronizerInput(**good_input(k)))) == \
            outputs(twin.step(mod.SynchronizerInput(**good_input(k))))


def test_invalid_config_raises_with_the_message(bank):
    cfg = phasesync.SynchronizerConfig()
    cfg.rate.bound = 1.5
    with pytest.raises(ValueError, match="ErrorInvalidConfig: Synchronizer: rate rule: bound b"):
        phasesync.Synchronizer(bank, cfg)


def test_human_phase_unavailable_is_not_an_error(bank):
    sync = phasesync.Synchronizer(bank)
    out = sync.step(phasesync.SynchronizerInput(human_phase_valid=False, human_phase_cycles=NAN))
    assert out.result == phasesync.Result.HumanPhaseUnavailable
    assert np.isfinite(out.delta) and not out.human_phase_used


def test_actor_rejection_keeps_the_hidden_state(bank):
    from conftest import REPO
    actor = phasesync.RecurrentActor(str(REPO / "data/models/test_policy.safetensors"))
    obs = np.linspace(-1, 1, actor.observation_size)
    actor.act(obs)
    h = actor.hidden_state.copy()
    bad = obs.copy()
    bad[3] = NAN
    with pytest.raises(ValueError, match="^ErrorNonFinite: RecurrentActor.act"):
        actor.act(bad)
    with pytest.raises(ValueError, match="^ErrorIndexOutOfRange: RecurrentActor.act"):
        actor.act(obs[:10])
    np.testing.assert_array_equal(actor.hidden_state, h)
    with pytest.raises(ValueError, match="^ErrorNonFinite"):
        actor.hidden_state = np.full(actor.hidden_size, NAN)
    np.testing.assert_array_equal(actor.hidden_state, h)
    actor.reset()
    assert not actor.hidden_state.any()


def test_actor_load_error_names_the_file(tmp_path):
    p = tmp_path / "broken.safetensors"
    p.write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00{}")
    with pytest.raises(ValueError, match=str(p)):
        phasesync.RecurrentActor(str(p))


def test_human_estimator_rejection_changes_nothing():
    est, twin = phasesync.HumanPhaseEstimator(), phasesync.HumanPhaseEstimator()
    for k in range(200):
        x = 0.4 * np.sin(2 * np.pi * k / 62)
        est.step(x)
        twin.step(x)
    for bad in (dict(hip_angle_rad=NAN), dict(hip_angle_rad=0.1, dt_s=0.0),
                dict(hip_angle_rad=0.1, dt_s=NAN)):
        with pytest.raises(ValueError, match="^Error"):
            est.step(**bad)
        assert est.same_state(twin)


def test_robot_estimator_rejection(bank):
    est = phasesync.RobotPhaseEstimator(bank)
    c = phasesync.PhaseCursor()
    with pytest.raises(ValueError, match="^ErrorIndexOutOfRange"):
        est.update(99, c, 1.0, np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="^ErrorNonFinite"):
        est.update(0, c, NAN, np.zeros(6), np.zeros(6))
    assert est.filtered_offset_cycles == 0.0
