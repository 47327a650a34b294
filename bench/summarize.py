#!/usr/bin/env python3
"""Prints a Markdown summary of a bench_step JSON file (Google Benchmark --benchmark_format=json).

Usage: python3 bench/summarize.py [bench/results/step.json]

Per part and scalar type: the median and the max over repetitions of the mean time per call (wall
and CPU), and, from the single-call latency benchmark, p50 / p99 / p99.9 / max of individual calls.
Then the float/double ratio of the medians, and the sizeof figures from the context.
Standard library only.
"""
import json
import re
import sys

NAME = re.compile(r"^BM_(?P<part>[A-Za-z]+?)(?P<latency>Latency)?<(?P<scalar>float|double)>")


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
    order = ["Estimator", "RuleUpdate", "FrameQuery", "Step"]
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
    sizes = {k: v for k, v in ctx.items() if k.startswith("sizeof(")}
    if sizes:
        print()
        for k, v in sizes.items():
            print(f"- {k} = {int(v):,} bytes")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "bench/results/step.json")
