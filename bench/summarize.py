#!/usr/bin/env python3
"""Prints a Markdown summary of a bench_step JSON file (Google Benchmark --benchmark_format=json).

Usage: python3 bench/summarize.py [bench/results/step.json]

Per part and scalar type: the median and the max over repetitions of the mean time per call (wall
and CPU), and, from the single-call latency benchmark, p50 / p99 / p99.9 / max of individual calls.
Then the float/double ratio of the medians, the old/new ratio of the synchronizer step (StepPreIssue17,
the pre-optimisation reference, against Step, both from this run), the physical floor (flops and bytes
per step from the context, the core clock measured by bench_step, the fraction of the core's peak
reached), and the sizeof figures from the context. Standard library only.
"""
import json
import re
import sys

NAME = re.compile(r"^BM_(?P<part>[A-Za-z0-9]+?)(?P<latency>Latency)?<(?P<scalar>float|double)>")


def ns(value, unit):
    scale = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[unit]
    return value * scale


def main(path):
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    rows = {}
    for b in data["benchmarks"]:
        m = NAME.match(b.get("run_name", b["name"]))
        if not m:
            continue
        key = (m.group("part").replace("Part", ""), m.group("scalar"))
        row = rows.setdefault(key, {})
        unit = b.get("time_unit", "ns")
        if m.group("latency"):
            for c in ("p50_ns", "p99_ns", "p999_ns", "max_ns", "clock_ns"):
                row[c] = b.get(c, float("nan"))
        elif b.get("run_type") == "aggregate":
            agg = b.get("aggregate_name")
            if agg in ("median", "max"):
                row[agg + "_real"] = ns(b["real_time"], unit)
                row[agg + "_cpu"] = ns(b["cpu_time"], unit)

    ctx = data.get("context", {})
    print(f"host: {ctx.get('host_name', '?')}, {ctx.get('num_cpus', '?')} CPUs at "
          f"{ctx.get('mhz_per_cpu', '?')} MHz, load average {ctx.get('load_avg', '?')}, "
          f"library build {ctx.get('library_build_type', '?')}")
    print()
    print("| part | scalar | median wall ns | median CPU ns | max-of-reps wall ns | "
          "single call p50 ns | p99 ns | p99.9 ns | max ns |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    order = ["Estimator", "EstimatorAllCandidates", "RuleUpdate", "FrameQuery", "Step", "StepPreIssue17"]
    for part in order:
        for scalar in ("double", "float"):
            r = rows.get((part, scalar))
            if r is None:
                continue
            print(f"| {part} | {scalar} | {r.get('median_real', float('nan')):.0f} | "
                  f"{r.get('median_cpu', float('nan')):.0f} | "
                  f"{r.get('max_real', float('nan')):.0f} | {r.get('p50_ns', float('nan')):.0f} | "
                  f"{r.get('p99_ns', float('nan')):.0f} | {r.get('p999_ns', float('nan')):.0f} | "
                  f"{r.get('max_ns', float('nan')):.0f} |")
    busy = [k for k, r in rows.items()
            if r.get("median_cpu") and r.get("median_real", 0) > 1.2 * r["median_cpu"]]
    if busy:
        print("\nWall time exceeds CPU time by > 20 % for "
              f"{len(busy)} of {len(rows)} rows: the machine was busy (see the load average); "
              "read the CPU and single-call p50 columns.")
    clock = [r["clock_ns"] for r in rows.values() if "clock_ns" in r]
    if clock:
        print(f"\nSingle-call figures include one steady_clock read (~{min(clock):.0f} ns).")
    print()
    for part in order:
        d, f_ = rows.get((part, "double")), rows.get((part, "float"))
        if d and f_ and d.get("median_cpu"):
            print(f"- {part}: float/double median CPU time ratio "
                  f"{f_['median_cpu'] / d['median_cpu']:.2f}")
    print()
    for scalar in ("double", "float"):
        new_, old_ = rows.get(("Step", scalar)), rows.get(("StepPreIssue17", scalar))
        if new_ and old_ and new_.get("median_cpu"):
            print(f"- Step, {scalar}: old/new (pre-issue-17 / now, same run) median CPU "
                  f"{old_['median_cpu'] / new_['median_cpu']:.2f}, median wall "
                  f"{old_['median_real'] / new_['median_real']:.2f}, single-call p50 "
                  f"{old_['p50_ns'] / new_['p50_ns']:.2f}, p99.9 "
                  f"{old_['p999_ns'] / new_['p999_ns']:.2f}")
    floor_table(rows, ctx)
    sizes = {k: v for k, v in ctx.items() if k.startswith("sizeof(")}
    if sizes:
        print()
        for k, v in sizes.items():
            print(f"- {k} = {int(v):,} bytes")


# Peak of one core of this VM (AMD EPYC, family 26 = Zen 5; Zen 4 has the same FP pipes): two
# floating-point multiply/FMA pipes and two add pipes. The library is built without -march, so it
# uses SSE2: 128-bit vectors and no FMA, at most 2 mul + 2 add of 2 doubles (4 floats) a cycle.
# The core's own peak is AVX-512 FMA on both FMA pipes: 2 x 8 doubles x 2 flops a cycle.
PEAK_FLOPS_PER_CYCLE = {
    "double": {"SSE2 (as built)": 8, "AVX-512 FMA (the core)": 32},
    "float": {"SSE2 (as built)": 16, "AVX-512 FMA (the core)": 64},
}
L1_LOAD_BYTES_PER_CYCLE_SSE2 = 3 * 16  # three 128-bit loads a cycle


def floor_table(rows, ctx):
    flops = float(ctx.get("flops_per_step", "nan"))
    ghz = float(ctx.get("core_clock_ghz", "nan"))
    if not ghz > 0:
        return
    print()
    print(f"Floor of one step: {flops:.0f} flops (counted from the code, bench_step.cpp), "
          f"core clock {ghz:.2f} GHz (measured by bench_step: dependent additions per second of "
          f"thread CPU time).")
    print()
    print("| step | scalar | median CPU ns | cycles | flops/cycle | % of SSE2 peak | "
          "% of AVX-512 FMA peak | bytes/step | bytes at 48 B/cycle, ns |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for part in ("Step", "StepPreIssue17"):
        for scalar in ("double", "float"):
            r = rows.get((part, scalar))
            if not r or not r.get("median_cpu"):
                continue
            nsec = r["median_cpu"]
            cycles = nsec * ghz
            per_cycle = flops / cycles
            peaks = PEAK_FLOPS_PER_CYCLE[scalar]
            nbytes = float(ctx.get(f"bytes_per_step<{scalar}>", "nan"))
            print(f"| {part} | {scalar} | {nsec:.0f} | {cycles:.0f} | {per_cycle:.2f} | "
                  f"{100 * per_cycle / peaks['SSE2 (as built)']:.0f} % | "
                  f"{100 * per_cycle / peaks['AVX-512 FMA (the core)']:.1f} % | {nbytes:.0f} | "
                  f"{nbytes / L1_LOAD_BYTES_PER_CYCLE_SSE2 / ghz:.0f} |")
    for scalar in ("double", "float"):
        peak = PEAK_FLOPS_PER_CYCLE[scalar]["SSE2 (as built)"]
        print(f"\n- {scalar}: the flops alone at the SSE2 peak take {flops / peak / ghz:.0f} ns; "
              f"at the AVX-512 FMA peak {flops / PEAK_FLOPS_PER_CYCLE[scalar]['AVX-512 FMA (the core)'] / ghz:.0f} ns.")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "bench/results/step.json")
