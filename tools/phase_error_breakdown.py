#!/usr/bin/env python3
"""Where the human-phase error comes from on changing gait (docs/changing-gait.md).

Reads the per-sample output of either
  * phasesync-real-eval (samples.csv: one block per recording, truth from heel strikes), or
  * phasesync-sim human (series_repeat0.csv: the kinematic human's own clock),
and splits the estimator's squared phase error (valid scored samples) into disjoint parts:

  fallback      samples where the estimator reports PhasePortrait mode (the portrait fallback,
                or the blend towards it);
  after change  oscillator samples from a cadence change until settle_s after it; a change is
                where the true stride frequency differs by more than change_ratio from its value
                lookback_s earlier (ramps, steps, speed changes of a recording);
  with cadence  on the remaining (steady) oscillator samples, the part of the error a straight
                line in the true cadence explains: the offset moving with cadence;
  residual      what is left (stride-to-stride variation, reconstruction, harmonics).

The shares add up to 100 % of the squared error. The true stride frequency is the slope of the
unwrapped truth phase (piecewise constant between heel strikes on a recording) or, for the
simulator, the walk's commanded cadence.

  python3 tools/phase_error_breakdown.py out/real/samples.csv
  python3 tools/phase_error_breakdown.py out/ramp/series_repeat0.csv --skip-s 5 --json b.json
"""
import argparse
import csv
import json
import math
import sys

PORTRAIT = 2  # HumanPhaseMode::PhasePortrait


def wrap_signed(x):
    return (x + 0.5) % 1.0 - 0.5


def circular_mean(xs):
    if not xs:
        return 0.0
    s = sum(math.sin(2 * math.pi * x) for x in xs)
    c = sum(math.cos(2 * math.pi * x) for x in xs)
    return math.atan2(s, c) / (2 * math.pi)


def read_blocks(path):
    """One dict of columns per recording (samples.csv) or one for a series CSV."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no rows")
    blocks = {}
    if "recording" in rows[0]:
        for r in rows:
            b = blocks.setdefault(r["recording"], [])
            if r["truth_phase_cycles"] == "":
                continue
            b.append({
                "t": float(r["time_s"]),
                "truth": float(r["truth_phase_cycles"]),
                "est": float(r["recorded_phase_cycles"]),
                "valid": r["recorded_valid"] == "1",
                "mode": int(r["recorded_mode"]),
                "f_est": float(r["recorded_frequency_hz"]),
                "tb": float(r["time_based_phase_cycles"]),
                "tb_valid": r["time_based_valid"] == "1",
                "f_true": None,
            })
        return blocks, True
    b = []
    for r in rows:
        b.append({
            "t": float(r["t_s"]),
            "truth": float(r["true_phase"]),
            "est": float(r["estimator_phase"]),
            "valid": r["estimator_valid"] == "1",
            "mode": int(r["estimator_mode"]),
            "f_est": float(r["estimator_frequency_hz"]),
            "tb": float(r["time_based_phase"]),
            "tb_valid": r["time_based_valid"] == "1",
            "f_true": float(r["true_frequency_hz"]),
        })
    return {path: b}, False


def true_frequency(b):
    """Slope of the unwrapped truth phase (constant within a stride for heel-strike truth)."""
    if b and b[0]["f_true"] is not None:
        return [s["f_true"] for s in b]
    un = [b[0]["truth"]]
    for s in b[1:]:
        un.append(un[-1] + wrap_signed(s["truth"] - un[-1]))
    f = []
    for k in range(len(b)):
        i, j = max(0, k - 1), min(len(b) - 1, k + 1)
        dt = b[j]["t"] - b[i]["t"]
        f.append((un[j] - un[i]) / dt if dt > 0 else 0.0)
    return f


def value_at(ts, vs, t):
    """The value of the series at the last sample not after t (the first one before it)."""
    lo, hi = 0, len(ts) - 1
    if t <= ts[0]:
        return vs[0]
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid - 1
    return vs[lo]


def change_flags(ts, f, args):
    """True from a cadence change until settle_s after it."""
    changing = [
        abs(f[k] - value_at(ts, f, ts[k] - args.lookback_s)) > args.change_ratio * max(f[k], 1e-9)
        for k in range(len(ts))
    ]
    flags, last = [], -1e9
    for k, t in enumerate(ts):
        if changing[k]:
            last = t
        flags.append(t - last <= args.settle_s)
    return flags


def breakdown(b, fit_offset, args):
    t0 = b[0]["t"]
    ts = [s["t"] for s in b]
    f = true_frequency(b)
    flags = change_flags(ts, f, args)
    # Walking samples only: a standstill's stop and start (true frequency near 0) are left out.
    scored = [k for k, s in enumerate(b) if s["t"] - t0 >= args.skip_s and f[k] > args.min_hz]
    est_k = [k for k in scored if b[k]["valid"]]
    if not est_k:
        return None
    off = circular_mean([b[k]["est"] - b[k]["truth"] for k in est_k]) if fit_offset else 0.0
    e = {k: wrap_signed(b[k]["est"] - b[k]["truth"] - off) for k in est_k}
    fall = [k for k in est_k if b[k]["mode"] == PORTRAIT]
    change = [k for k in est_k if b[k]["mode"] != PORTRAIT and flags[k]]
    steady = [k for k in est_k if b[k]["mode"] != PORTRAIT and not flags[k]]
    # Offset moving with cadence: least-squares line e = a + c (f - mean f) on the steady samples.
    explained = 0.0
    slope = 0.0
    if len(steady) > 2:
        fm = sum(f[k] for k in steady) / len(steady)
        em = sum(e[k] for k in steady) / len(steady)
        sff = sum((f[k] - fm) ** 2 for k in steady)
        if sff > 0:
            slope = sum((f[k] - fm) * (e[k] - em) for k in steady) / sff
            explained = slope * slope * sff
    total = sum(v * v for v in e.values())
    sq = lambda ks: sum(e[k] ** 2 for k in ks)
    tb_k = [k for k in scored if b[k]["tb_valid"]]
    tb_off = circular_mean([b[k]["tb"] - b[k]["truth"] for k in tb_k]) if fit_offset else 0.0
    tb_sq = sum(wrap_signed(b[k]["tb"] - b[k]["truth"] - tb_off) ** 2 for k in tb_k)
    f_err = [(b[k]["f_est"] - f[k]) / f[k] for k in est_k]

    def part(ks, s):
        return {
            "samples": len(ks),
            "share_of_squared_error_pct": 100.0 * s / total if total > 0 else 0.0,
            "rmse_pct": 100.0 * math.sqrt(s / len(ks)) if ks else None,
        }

    return {
        "scored_samples": len(scored),
        "valid_pct": 100.0 * len(est_k) / len(scored),
        "offset_cycles": off,
        "rmse_pct": 100.0 * math.sqrt(total / len(est_k)),
        "time_based_rmse_pct": 100.0 * math.sqrt(tb_sq / len(tb_k)) if tb_k else None,
        "frequency_error_rms_pct": 100.0 * math.sqrt(sum(x * x for x in f_err) / len(f_err)),
        "fallback": part(fall, sq(fall)),
        "after_change": part(change, sq(change)),
        "with_cadence": {
            "slope_cycles_per_hz": slope,
            "share_of_squared_error_pct": 100.0 * explained / total if total > 0 else 0.0,
        },
        "residual": part(steady, sq(steady) - explained),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv", help="samples.csv (phasesync-real-eval) or series_repeat0.csv (sim)")
    ap.add_argument("--skip-s", type=float, default=15.0, help="score from this time on")
    ap.add_argument("--change-ratio", type=float, default=0.05,
                    help="a cadence change: the stride frequency moved by this ratio ...")
    ap.add_argument("--lookback-s", type=float, default=2.0, help="... within this long")
    ap.add_argument("--settle-s", type=float, default=3.0,
                    help="samples this long after a change count as 'after change'")
    ap.add_argument("--min-hz", type=float, default=0.25,
                    help="score only samples whose true stride frequency is above this")
    ap.add_argument("--fit-offset", choices=["auto", "yes", "no"], default="auto",
                    help="fit a constant offset per recording (auto: yes for samples.csv)")
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()
    blocks, is_real = read_blocks(args.csv)
    fit = is_real if args.fit_offset == "auto" else args.fit_offset == "yes"
    out = {}
    print("| recording | RMSE % | time-based % | valid % | freq. err. RMS % | fallback share % "
          "(RMSE) | after change share % (RMSE) | with cadence share % | residual share % "
          "(RMSE) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, b in blocks.items():
        r = breakdown(b, fit, args) if b else None
        if r is None:
            print(f"| {name} | — | | | | | | | |")
            continue
        out[name] = r

        def cell(p):
            rm = "—" if p["rmse_pct"] is None else f"{p['rmse_pct']:.2f}"
            return f"{p['share_of_squared_error_pct']:.0f} ({rm})"

        tb = "—" if r["time_based_rmse_pct"] is None else f"{r['time_based_rmse_pct']:.2f}"
        print(f"| {name} | {r['rmse_pct']:.2f} | {tb} | {r['valid_pct']:.1f} | "
              f"{r['frequency_error_rms_pct']:.1f} | {cell(r['fallback'])} | "
              f"{cell(r['after_change'])} | "
              f"{r['with_cadence']['share_of_squared_error_pct']:.0f} | {cell(r['residual'])} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"input": args.csv, "settings": vars(args), "recordings": out}, f, indent=2)
    return 0 if out else 1


if __name__ == "__main__":
    sys.exit(main())
