#!/usr/bin/env python3
"""Markdown table of bench_actor's JSON: per actor step, median and max over repetitions, the
achieved multiply-add rate, the fraction of this core's measured peak (BM_PeakMulAdd from the same
run) and the ratio to the pre-optimisation Eigen path of the same scalar.

usage: bench/actor_report.py bench/results/actor.json
"""
import json
import re
import statistics
import sys


def main():
    data = json.load(open(sys.argv[1]))
    reps = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "iteration":
            reps.setdefault(re.sub(r"/repeats:\d+$", "", b["run_name"]), []).append(b)
    med = lambda v: statistics.median(v)
    peak = {s: med([r["gmacs"] for r in reps[f"BM_PeakMulAdd<{s}>"]])
            for s in ("float", "double") if f"BM_PeakMulAdd<{s}>" in reps}
    ctx = data["context"]
    print(f"host: {ctx.get('host_name')}, {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz, "
          f"load {ctx.get('load_avg')}, {len(next(iter(reps.values())))} repetitions")
    print(f"measured peak (12 chains of packet mul + add): float {peak.get('float', 0):.1f}, "
          f"double {peak.get('double', 0):.1f} G multiply-adds/s\n")
    print("| path | scalar | µs per actor step, median | worst repetition | G multiply-adds/s | "
          "of peak | speed-up vs Eigen gemv |")
    print("|---|---|---|---|---|---|---|")
    per_step = {name: [1e6 / r["items_per_second"] for r in rs] for name, rs in reps.items()
                if not name.startswith("BM_PeakMulAdd")}
    for name, us in per_step.items():
        scalar = "float" if "<float>" in name else "double"
        gmacs = med([r["gmacs"] for r in reps[name]])
        base = per_step.get(f"BM_EigenGemv<{scalar}>")
        ratio = med(base) / med(us) if base else float("nan")
        label = name.replace("BM_", "").replace(f"<{scalar}>", "")
        print(f"| {label} | {scalar} | {med(us):.1f} | {max(us):.1f} | {gmacs:.2f} | "
              f"{gmacs / peak.get(scalar, float('nan')):.0%} | {ratio:.2f}× |")


if __name__ == "__main__":
    main()
