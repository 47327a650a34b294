#!/usr/bin/env python3
"""Tests of tools/phase_error_breakdown.py (docs/changing-gait.md) on series CSVs whose error is
known: all of it in the fallback, all of it after a cadence step, all of it a line in the cadence.
"""
import json
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
HEADER = ("t_s,true_phase,estimator_phase,estimator_valid,time_based_phase,time_based_valid,"
          "true_hip_deg,reconstructed_hip_deg,estimator_mode,estimator_frequency_hz,"
          "true_frequency_hz\n")


def series(path, f_of_t, err_of, mode_of):
    phase = 0.0
    with open(path, "w") as f:
        f.write(HEADER)
        for k in range(60 * 50):
            t = k / 50.0
            fr = f_of_t(t)
            e = err_of(t, fr)
            f.write(f"{t:.4f},{phase % 1:.6f},{(phase + e) % 1:.6f},1,{phase % 1:.6f},1,0,0,"
                    f"{mode_of(t)},{fr:.5f},{fr:.5f}\n")
            phase += fr / 50.0


def run(path):
    out = path + ".json"
    subprocess.run([sys.executable, os.path.join(HERE, "phase_error_breakdown.py"), path,
                    "--skip-s", "5", "--json", out], check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        return next(iter(json.load(f)["recordings"].values()))


def main():
    d = tempfile.mkdtemp()
    fails = []

    def check(name, cond):
        print(("ok   " if cond else "FAIL ") + name)
        if not cond:
            fails.append(name)

    # A 2 % error only while in PhasePortrait mode (20-30 s), steady cadence.
    p = os.path.join(d, "fallback.csv")
    series(p, lambda t: 1.0, lambda t, f: 0.02 if 20 <= t < 30 else 0.0,
           lambda t: 2 if 20 <= t < 30 else 1)
    r = run(p)
    check("fallback share 100 %", abs(r["fallback"]["share_of_squared_error_pct"] - 100) < 1e-6)
    check("fallback RMSE 2 %", abs(r["fallback"]["rmse_pct"] - 2.0) < 1e-3)

    # A step 1.0 -> 1.3 Hz at 30 s and an error only in the 2 s after it: all "after change".
    p = os.path.join(d, "step.csv")
    series(p, lambda t: 1.0 if t < 30 else 1.3, lambda t, f: 0.03 if 30 <= t < 32 else 0.0,
           lambda t: 1)
    r = run(p)
    check("after-change share 100 %",
          abs(r["after_change"]["share_of_squared_error_pct"] - 100) < 1e-6)

    # A slow sinusoidal cadence (never a 5 % change within 2 s) and an error linear in it.
    p = os.path.join(d, "cadence.csv")
    series(p, lambda t: 1.0 + 0.1 * math.sin(2 * math.pi * t / 60),
           lambda t, f: 0.2 * (f - 1.0), lambda t: 1)
    r = run(p)
    check("with-cadence share > 99 %", r["with_cadence"]["share_of_squared_error_pct"] > 99)
    check("with-cadence slope 0.2 cycle/Hz",
          abs(r["with_cadence"]["slope_cycles_per_hz"] - 0.2) < 1e-3)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
