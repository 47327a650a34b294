#!/usr/bin/env python3
"""The TUM Aries Lab adaptive oscillator, unmodified, on the same recordings, signal, truth and
offset handling as `phasesync-real-eval`, printed beside the project's estimator (docs/real-data.md).

Usage: tum_oscillator_baseline.py RECORDING.csv... [--summary OUT/summary.json] [--tum-src DIR]
                                   [--skip-s 15] [--json FILE]

It imports `adaptive_oscillator.oscillator` from DIR (default: $PHASESYNC_TUM_SRC, else
../shared/data/real/tum-aries-walks/src next to the repository, else
/work/shared/data/real/tum-aries-walks/src): the authors' code as published at commit
313f01134ae60a9b135026a53d1995578c1aa38e (MIT). Their `loguru` import is satisfied by a do-nothing
stand-in module (logging only). The oscillator is `AdaptiveOscillator(AOParameters(), omega_init=2 pi)`
(their defaults, 1 Hz start), stepped once per sample with the recording's hip_rad (radians) at its
own time stamps; its phase is phi[0] / 2 pi. Scoring as in real_eval.hpp: from skip_s on, phase
error against phase_cycles with the offset fitted per recording (circular mean) and calibrated
leave-one-out on the other recordings; it has no validity flag, so every sample counts.

When the oscillator's source or numpy/scipy is missing it prints why and exits 77 (CTest's
SKIP_RETURN_CODE: a skip, never a pass). --max-rmse-pct R fails (exit 1) when the oscillator's
pooled RMSE is not below R, or phasesync's (from --summary) is missing or not below R.
"""
import argparse
import cmath
import csv
import json
import math
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def find_source(explicit):
    candidates = [explicit] if explicit else [
        os.environ.get("PHASESYNC_TUM_SRC"),
        os.path.join(ROOT, "..", "shared", "data", "real", "tum-aries-walks", "src"),
        "/work/shared/data/real/tum-aries-walks/src"]
    for c in candidates:
        if c and os.path.isfile(os.path.join(c, "adaptive_oscillator", "oscillator.py")):
            return os.path.abspath(c)
    return None


def import_oscillator(src):
    """The authors' module, with a stand-in for loguru (its only non-Debian import)."""
    stub_dir = tempfile.mkdtemp(prefix="loguru_stand_in_")
    with open(os.path.join(stub_dir, "loguru.py"), "w") as f:
        f.write('"""Stand-in for loguru: the oscillator only logs."""\n'
                "class _Logger:\n"
                "    def __getattr__(self, name):\n"
                "        return lambda *args, **kwargs: None\n"
                "logger = _Logger()\n")
    sys.path.insert(0, stub_dir)
    sys.path.insert(0, src)
    from adaptive_oscillator.oscillator import AdaptiveOscillator, AOParameters
    return AdaptiveOscillator, AOParameters


def read_recording(path):
    rows = []
    with open(path, encoding="utf-8") as f:
        reader = csv.DictReader(line for line in f if not line.startswith("#"))
        for r in reader:
            rows.append(r)
    if not rows or "hip_rad" not in rows[0] or "phase_cycles" not in rows[0]:
        raise ValueError(f"{path}: needs time_s, hip_rad and phase_cycles columns")
    t = [float(r["time_s"]) for r in rows]
    hip = [float(r["hip_rad"]) for r in rows]
    truth = [float(r["phase_cycles"]) for r in rows]
    return t, hip, truth


def run_oscillator(AdaptiveOscillator, AOParameters, t, hip):
    ao = AdaptiveOscillator(AOParameters(), omega_init=2.0 * math.pi)
    ao.last_t = t[0]
    phase = []
    for tk, th in zip(t, hip):
        if tk > ao.last_t:
            ao.update(tk, th)
        phase.append((ao.phi[0] % (2.0 * math.pi)) / (2.0 * math.pi))
    return phase, float(ao.omega)


def wrap(x):
    return (x + 0.5) % 1.0 - 0.5


def circular_mean(values):
    s = sum(cmath.exp(2j * math.pi * v) for v in values)
    return cmath.phase(s) / (2.0 * math.pi)


def score(t, truth, phase, skip_s, offset=None):
    raw = [p - q for tk, p, q in zip(t, phase, truth) if tk - t[0] >= skip_s]
    fitted = circular_mean(raw)
    off = fitted if offset is None else offset
    e = [wrap(v - off) for v in raw]
    rmse = 100.0 * math.sqrt(sum(v * v for v in e) / len(e))
    mae = 100.0 * sum(abs(v) for v in e) / len(e)
    return fitted, rmse, mae, e


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("recordings", nargs="+", metavar="CSV", help="recording CSVs (data/real/)")
    ap.add_argument("--summary", help="phasesync-real-eval summary.json to print beside")
    ap.add_argument("--tum-src", help="folder holding adaptive_oscillator/")
    ap.add_argument("--skip-s", type=float, default=15.0, metavar="SECONDS",
                    help="unscored start of every recording (default 15, as phasesync-real-eval)")
    ap.add_argument("--json", help="write the oscillator's figures here")
    ap.add_argument("--max-rmse-pct", type=float,
                    help="fail unless both pooled RMSEs (oscillator, phasesync) are below this")
    args = ap.parse_args(argv)
    src = find_source(args.tum_src)
    if src is None:
        print("tum_oscillator_baseline: SKIPPED: the TUM oscillator source "
              "(tum-aries-walks/src/adaptive_oscillator) was not found; set PHASESYNC_TUM_SRC")
        return 77
    try:
        AdaptiveOscillator, AOParameters = import_oscillator(src)
    except ImportError as e:
        print(f"tum_oscillator_baseline: SKIPPED: cannot import the oscillator ({e}); "
              "it needs python3-numpy and python3-scipy")
        return 77
    missing = [r for r in args.recordings if not os.path.isfile(r)]
    if missing:
        print(f"tum_oscillator_baseline: recordings not found: {', '.join(missing)}")
        return 1

    runs = {}
    for path in args.recordings:
        t, hip, truth = read_recording(path)
        phase, omega = run_oscillator(AdaptiveOscillator, AOParameters, t, hip)
        name = os.path.splitext(os.path.basename(path))[0]
        runs[name] = (t, truth, phase, omega)
    fitted = {n: score(t, q, p, args.skip_s)[0] for n, (t, q, p, _) in runs.items()}
    results, pooled_f, pooled_c = {}, [], []
    for n, (t, q, p, omega) in runs.items():
        off, rmse, mae, ef = score(t, q, p, args.skip_s)
        others = [fitted[m] for m in runs if m != n]
        r = {"fitted_offset_cycles": off, "phase_rmse_pct": rmse, "phase_mae_pct": mae,
             "final_frequency_hz": omega / (2 * math.pi)}
        pooled_f += ef
        if others:
            coff = circular_mean(others)
            _, crmse, cmae, ec = score(t, q, p, args.skip_s, coff)
            r.update(calibrated_offset_cycles=coff, calibrated_phase_rmse_pct=crmse,
                     calibrated_phase_mae_pct=cmae)
            pooled_c += ec
        results[n] = r
    pooled = {"phase_rmse_pct": 100 * math.sqrt(sum(v * v for v in pooled_f) / len(pooled_f))}
    if len(pooled_c) == len(pooled_f):
        pooled["calibrated_phase_rmse_pct"] = 100 * math.sqrt(
            sum(v * v for v in pooled_c) / len(pooled_c))

    ours = {}
    if args.summary and os.path.isfile(args.summary):
        with open(args.summary) as f:
            ours = json.load(f)
    print(f"## The TUM adaptive oscillator beside phasesync (recorded hip, after {args.skip_s:g} s)")
    print()
    print(f"Oscillator: {src}/adaptive_oscillator (unmodified; AOParameters() defaults, 1 Hz "
          "start). RMSE in % of a cycle; fitted = offset per recording, calibrated = "
          "leave-one-out.")
    print()
    print("| recording | phasesync RMSE % | oscillator RMSE % | phasesync calibrated % | "
          "oscillator calibrated % | oscillator final f Hz |")
    print("|---|---|---|---|---|---|")

    def ours_of(n, key):
        rec = ours.get("recordings", {}).get(n, {}).get("recorded", {})
        return f"{rec[key]:.2f}" if rec.get(key) is not None else "—"  # null: not measured

    for n, r in results.items():
        cal = f"{r['calibrated_phase_rmse_pct']:.2f}" if "calibrated_phase_rmse_pct" in r else "—"
        print(f"| {n} | {ours_of(n, 'phase_rmse_pct')} | {r['phase_rmse_pct']:.2f} | "
              f"{ours_of(n, 'calibrated_phase_rmse_pct')} | {cal} | "
              f"{r['final_frequency_hz']:.3f} |")
    op = ours.get("pooled", {}).get("recorded", {})
    print(f"| **pooled** | {op.get('phase_rmse_pct', float('nan')):.2f} | "
          f"{pooled['phase_rmse_pct']:.2f} | {op.get('calibrated_phase_rmse_pct', float('nan')):.2f} | "
          f"{pooled.get('calibrated_phase_rmse_pct', float('nan')):.2f} | |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"source": src, "skip_s": args.skip_s, "recordings": results,
                       "pooled": pooled}, f, indent=2)
    if args.max_rmse_pct is not None:
        figures = {"oscillator": pooled["phase_rmse_pct"],
                   "phasesync": op.get("phase_rmse_pct", float("nan"))}
        bad = {k: v for k, v in figures.items() if not v < args.max_rmse_pct}
        if bad:
            print(f"tum_oscillator_baseline: FAIL: pooled RMSE not below {args.max_rmse_pct:g} %: "
                  + ", ".join(f"{k} {v:.2f} %" for k, v in bad.items()))
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
