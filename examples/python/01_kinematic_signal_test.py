#!/usr/bin/env python3
"""Example 01 in Python: FC continuation, FC reset, RRC and HCA side by side on one human clock
(PhaseSync-Exo, Section VI-C), each with a kinematic robot that follows its delivered reference
with a 100 ms transport delay (the C++ example's default --lag-model delay). Writes a PNG of the
human-clock phase error of each rule and prints the table.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/01_kinematic_signal_test.py \\
        --out kinematic.png

The scenario is examples/01_kinematic_signal_test.cpp's: the human clock starts 0.2 cycle ahead,
its cadence steps from 1.0 to 1.15 at 10 s, 30 s at 60 Hz; RRC runs with b = 0.25 and HCA with
b = 0.10 (the paper's kinematic and WFC bounds).
"""

import argparse
import collections

import numpy as np

import phasesync


def run(args):
    bank = phasesync.MotionBank.paper(phasesync.default_gait_csv())
    n = bank.frames_per_cycle
    f_nom = bank.nominal_cycle_frequency_hz
    dt = 1.0 / phasesync.CONTROL_RATE_HZ
    steps = int(round(args.duration / dt))
    rules = {"FC": (phasesync.RateRule.FC, 0.10), "FC reset": (phasesync.RateRule.FC_RESET, 0.10),
             "RRC": (phasesync.RateRule.RRC, 0.25), "HCA": (phasesync.RateRule.HCA, 0.10)}
    errors = {}
    for name, (rule, bound) in rules.items():
        config = phasesync.SynchronizerConfig(rule)
        config.rate.bound = bound
        sync = phasesync.Synchronizer(bank, config)
        # The robot has been walking with the reference: its phase is the delivered phase of
        # delay_steps ago (history of (phase, playback scale)).
        history = collections.deque(
            [(-j * f_nom * dt * args.cadence, args.cadence) for j in range(args.delay_steps, -1, -1)])
        human, delivered_unwrapped, e = args.offset, 0.0, []
        for k in range(steps):
            t = k * dt
            cadence = args.cadence if t < args.cadence_step_at else args.cadence_step_to
            robot_phase, robot_rate = history[0]
            frame = sync.bank.query(0, (robot_phase % 1.0) * n, playback_scale=robot_rate)
            out = sync.step(phasesync.SynchronizerInput(
                human_phase_cycles=human % 1.0, cadence_scale=cadence,
                joint_position_rad=frame.joint_position_rad,
                joint_velocity_radps=frame.joint_velocity_radps, dt_s=dt))
            e.append(phasesync.circular_difference_cycles(human % 1.0, out.delivered_phase_cycles))
            delivered_unwrapped += phasesync.circular_difference_cycles(
                out.delivered_phase_cycles, delivered_unwrapped % 1.0)
            history.popleft()
            history.append((delivered_unwrapped + out.playback_scale * f_nom * dt,
                            out.playback_scale))
            human += cadence * f_nom * dt
        errors[name] = np.degrees(2 * np.pi * np.array(e))
    return np.arange(steps) * dt, errors


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=30.0)
    p.add_argument("--offset", type=float, default=0.2, help="human lead at t = 0, cycles")
    p.add_argument("--cadence", type=float, default=1.0)
    p.add_argument("--cadence-step-to", type=float, default=1.15)
    p.add_argument("--cadence-step-at", type=float, default=10.0)
    p.add_argument("--delay-steps", type=int, default=6, help="robot transport delay, steps")
    p.add_argument("--steady-window", type=float, default=10.0)
    p.add_argument("--out", default="kinematic_signal_test.png")
    args = p.parse_args()
    t, errors = run(args)
    steady = t >= t[-1] - args.steady_window
    print("| rule | phase MAE, deg | steady MAE, deg |\n|---|---|---|")
    for name, e in errors.items():
        print(f"| {name} | {np.abs(e).mean():.2f} | {np.abs(e[steady]).mean():.2f} |")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, e in errors.items():
        ax.plot(t, e, label=name, lw=1.2)
    ax.axvline(args.cadence_step_at, color="0.6", ls="--", lw=0.8)
    ax.set_xlabel("time, s")
    ax.set_ylabel("human-clock phase error, deg")
    ax.set_title("Kinematic signal test (Section VI-C): human leads by "
                 f"{args.offset} cycle, cadence {args.cadence} -> {args.cadence_step_to}")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
