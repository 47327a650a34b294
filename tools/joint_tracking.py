#!/usr/bin/env python3
"""Per-joint tracking of one rollout: how far, how late and how wide the robot follows its reference.

Usage: joint_tracking.py ROLLOUT_CSV [--from-s T] [--max-lag-steps K] [--json FILE]

ROLLOUT_CSV is a time series written by `phasesync-sim rollout` (OUT/rollouts/rollout_RULE.csv).
For each joint and side, over t >= T (default: 2 s after the default 2-s warm-up):
  rmse_deg        robot vs the delivered reference;
  lag_steps       the shift of the reference, in control steps, that minimises the mean squared
                  error (positive: the robot is late), searched over [-K, K] (default 10);
  rmse_at_lag_deg the error left once that shift is removed (shape and amplitude);
  amplitude_ratio robot over reference peak-to-peak excursion;
  offset_deg      mean of robot minus reference.
It also prints the mean filtered robot-minus-delivered error of the proprioceptive estimator
(filtered_robot_error, cycles: what RRC integrates) and the mean signed observer-minus-human phase
(degrees: the offset that the human-clock phase MAE contains). docs/results.md, "Tables III-V in
free mode", uses it to explain the RRC ratio. Standard library only.
"""
import argparse
import csv
import json
import math
import sys

JOINTS = ("hip", "knee", "ankle")
SIDES = ("left", "right")


def wrap_cycles(x):
    return (x + 0.5) % 1.0 - 0.5


def mean(v):
    return sum(v) / len(v) if v else float("nan")


def analyse(rows, from_s, max_lag):
    rows = [r for r in rows if float(r["time_s"]) >= from_s]
    if len(rows) < 4 * max_lag + 10:
        raise ValueError(f"only {len(rows)} samples after t = {from_s} s; need {4 * max_lag + 10}")
    joints = {}
    for j in JOINTS:
        for s in SIDES:
            a = [float(r[f"robot_{s}_{j}_deg"]) for r in rows]
            b = [float(r[f"ref_{s}_{j}_deg"]) for r in rows]
            n = len(a)
            # Compare a[i] with b[i - L] on the indices valid for every L in [-K, K].
            idx = range(max_lag, n - max_lag)

            def mse(lag):
                return mean([(a[i] - b[i - lag]) ** 2 for i in idx])

            best = min(range(-max_lag, max_lag + 1), key=lambda lag: (mse(lag), abs(lag)))
            joints[f"{s}_{j}"] = {
                "rmse_deg": math.sqrt(mean([(x - y) ** 2 for x, y in zip(a, b)])),
                "lag_steps": best,
                "rmse_at_lag_deg": math.sqrt(mse(best)),
                "amplitude_ratio": (max(a) - min(a)) / (max(b) - min(b)) if max(b) > min(b)
                else float("nan"),
                "offset_deg": mean([x - y for x, y in zip(a, b)]),
            }
    est = [float(r["filtered_robot_error"]) for r in rows]
    obs = [wrap_cycles(float(r["robot_phase_observer"]) - float(r["human_phase"])) for r in rows
           if r["robot_phase_observer"] not in ("nan", "")]
    return {
        "from_s": from_s,
        "samples": len(rows),
        "max_lag_steps": max_lag,
        "joints": joints,
        "mean_filtered_robot_error_cycles": mean(est),
        "mean_observer_minus_human_deg": mean(obs) * 360.0,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("csv", metavar="ROLLOUT_CSV", help="a phasesync-sim rollouts/<name>.csv")
    p.add_argument("--from-s", type=float, default=4.0, metavar="SECONDS",
                   help="score from this time on (default 4)")
    p.add_argument("--max-lag-steps", type=int, default=10, metavar="STEPS",
                   help="largest lag searched, control steps (default 10)")
    p.add_argument("--json", metavar="FILE", help="also write the figures as JSON here")
    a = p.parse_args()
    try:
        with open(a.csv, encoding="utf-8", newline="") as f:
            rows = list(csv.DictReader(f))
        need = ["time_s", "filtered_robot_error", "robot_phase_observer", "human_phase"] + [
            f"{w}_{s}_{j}_deg" for w in ("robot", "ref") for s in SIDES for j in JOINTS]
        missing = [c for c in need if rows and c not in rows[0]]
        if not rows or missing:
            raise ValueError("not a phasesync-sim rollout CSV"
                             + (f" (missing column {missing[0]})" if missing else " (no rows)"))
        r = analyse(rows, a.from_s, a.max_lag_steps)
    except (OSError, ValueError, KeyError) as e:
        print(f"joint_tracking.py: {a.csv}: {e}", file=sys.stderr)
        return 2
    print(f"{a.csv}: {r['samples']} samples from t = {r['from_s']} s")
    print("| Joint | RMSE ° | Lag (steps) | RMSE at lag ° | Amplitude ratio | Offset ° |")
    print("|---|---|---|---|---|---|")
    for k, v in r["joints"].items():
        print(f"| {k.replace('_', ' ')} | {v['rmse_deg']:.2f} | {v['lag_steps']:+d} | "
              f"{v['rmse_at_lag_deg']:.2f} | {v['amplitude_ratio']:.2f} | {v['offset_deg']:+.2f} |")
    print(f"mean filtered robot-minus-delivered error: "
          f"{r['mean_filtered_robot_error_cycles']:+.4f} cycle")
    print(f"mean observer-minus-human phase: {r['mean_observer_minus_human_deg']:+.2f} deg")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(r, f, indent=1)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
