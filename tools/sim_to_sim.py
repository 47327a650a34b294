#!/usr/bin/env python3
"""The sim-to-sim table: one policy's free-mode evaluations in two physics engines, side by side
(docs/engines.md).

Usage: sim_to_sim.py NAME=OUT NAME=OUT [--json FILE] [--md FILE]

Each OUT is laid out as tools/check_acceptance.py expects (grid/, consistency/, reacquisition/,
derating/, each with its summary.json), plus an optional consistency-sensed/ (the consistency
study with --sensed-human). The first NAME is the reference engine; ratios are "second / first".
Prints one Markdown table: Table III (done trials, hip RMSE), Table IV (human-clock MAE and falls
per rule), Table V (MAE, jumps, 0-2 s hip RMSE per rule), the derating, the sensed-human
consistency, each study's wall time, and the 11 acceptance criteria with each engine's verdict.
Exits 0 when both folders could be read (whatever the verdicts), 2 on bad arguments.
Standard library only.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_acceptance  # noqa: E402  (the same criteria, read the same way)

STUDIES = ["grid", "consistency", "reacquisition", "derating", "consistency-sensed"]


def load_summaries(out):
    """{study: summary dict or None} for the studies present under out."""
    found = {}
    for study in STUDIES:
        path = os.path.join(out, study, "summary.json")
        try:
            with open(path, encoding="utf-8") as f:
                found[study] = json.load(f)
        except (OSError, json.JSONDecodeError):
            found[study] = None
    return found


def num(value, digits=2):
    return "n/a" if value is None else f"{value:.{digits}f}"


def get(d, *keys):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def grid_rows(s):
    rule = next(iter(s["rules"].values())) if s and s.get("rules") else None
    yield "Table III", "grid: done trials", (
        f"{rule['completed']}/{rule['trials']}" if rule else "n/a")
    yield "Table III", "grid: hip RMSE to reference (deg)", num(get(rule, "hip_rmse_to_ref_deg"))


def consistency_rows(s, table, label):
    for name in ("FC", "RRC", "HCA"):
        r = get(s, "rules", name)
        yield table, f"{label}: {name} human-clock MAE (deg)", num(get(r, "phase_mae_deg"))
        yield table, f"{label}: {name} falls", "n/a" if r is None else str(r["falls"])


def reacquisition_rows(s):
    for name in ("FC", "FC-reset", "HCA"):
        r = get(s, "rules", name)
        yield "Table V", f"reacquisition: {name} MAE (deg)", num(get(r, "phase_mae_deg"))
        yield "Table V", f"reacquisition: {name} trials with onset jumps", (
            "n/a" if r is None else f"{r['trials_with_onset_jumps']}/{r['trials']}")
        yield "Table V", f"reacquisition: {name} 0-2 s hip RMSE (deg)", num(
            get(r, "ref0to2s_hip_rmse_deg"))


def derating_rows(s):
    r = get(s, "derating", "HCA")
    yield "derating", "derating: HCA rollouts walking on", (
        "n/a" if r is None else f"{r['walking_continues']}/{r['trials']}")
    yield "derating", "derating: HCA hip RMSE during (deg)", num(
        get(r, "during", "hip_rmse_to_ref_deg"))
    yield "derating", "derating: HCA recovery time (s)", num(get(r, "recovery_time_s_mean"))


def rows_of(summaries):
    """[(section, quantity, text)] for one engine's outputs, in the table's order."""
    rows = []
    rows += grid_rows(summaries["grid"])
    rows += consistency_rows(summaries["consistency"], "Table IV", "consistency")
    rows += reacquisition_rows(summaries["reacquisition"])
    rows += derating_rows(summaries["derating"])
    rows += consistency_rows(summaries["consistency-sensed"], "sensed human", "sensed")
    for study in STUDIES:
        rows.append(("wall time", f"{study} (s)", num(get(summaries[study], "wall_time_s"), 1)))
    rows.append(("wall time", "all studies (s)", num(total_wall_time_s(summaries), 1)))
    return rows


def total_wall_time_s(summaries):
    """Summed wall time of the studies, or None if any is missing (no partial sums)."""
    times = [get(summaries[s], "wall_time_s") for s in STUDIES]
    return None if any(t is None for t in times) else sum(times)


def engine_of(summaries):
    """The engine the summaries record (configuration.engine), or None if they do not say."""
    engines = {get(s, "configuration", "engine") for s in summaries.values() if s}
    engines.discard(None)
    return ",".join(sorted(engines)) if engines else None


def compare(named_outs):
    names = [n for n, _ in named_outs]
    per_engine = {n: load_summaries(out) for n, out in named_outs}
    table = {n: rows_of(per_engine[n]) for n in names}
    quantities = [(sec, q) for sec, q, _ in table[names[0]]]
    values = {n: {(sec, q): t for sec, q, t in table[n]} for n in names}
    criteria = {n: [dict(study=st, criterion=c, measured=m, passed=ok)
                    for st, c, m, ok in check_acceptance.checks(out)]
                for n, out in named_outs}
    return {
        "engines": [{"name": n, "out": out, "recorded_engine": engine_of(per_engine[n])}
                    for n, out in named_outs],
        "rows": [{"section": sec, "quantity": q, **{n: values[n].get((sec, q)) for n in names}}
                 for sec, q in quantities],
        "acceptance": [{"study": row["study"], "criterion": row["criterion"],
                        **{n: {"measured": criteria[n][i]["measured"],
                               "passed": criteria[n][i]["passed"]} for n in names}}
                       for i, row in enumerate(criteria[names[0]])],
        "criteria_held": {n: sum(c["passed"] is True for c in criteria[n]) for n in names},
        "criteria_total": len(criteria[names[0]]),
        "wall_time_ratio": ratio(total_wall_time_s(per_engine[names[1]]),
                                 total_wall_time_s(per_engine[names[0]])),
    }


def ratio(a, b):
    return None if a is None or b is None or b <= 0 else a / b


def markdown(report):
    names = [e["name"] for e in report["engines"]]
    lines = ["| section | quantity | " + " | ".join(names) + " |",
             "|---|---|" + "---:|" * len(names)]
    for r in report["rows"]:
        lines.append(f"| {r['section']} | {r['quantity']} | "
                     + " | ".join(str(r[n]) for n in names) + " |")
    verdict = {True: "PASS", False: "FAIL", None: "MISSING"}
    for a in report["acceptance"]:
        lines.append(f"| acceptance | {a['study']}: {a['criterion']} | "
                     + " | ".join(f"{verdict[a[n]['passed']]} ({a[n]['measured']})"
                                  for n in names) + " |")
    lines.append("| acceptance | criteria held | " + " | ".join(
        f"{report['criteria_held'][n]}/{report['criteria_total']}" for n in names) + " |")
    if report["wall_time_ratio"] is not None:
        lines.append("")
        lines.append(f"Wall time of all studies, {names[1]} / {names[0]}: "
                     f"{report['wall_time_ratio']:.2f} (same machine only if run together).")
    return "\n".join(lines) + "\n"


def parse_named(text):
    name, sep, out = text.partition("=")
    if not sep or not name or not out:
        raise argparse.ArgumentTypeError(f"expected NAME=OUT, got {text!r}")
    if not os.path.isdir(out):
        raise argparse.ArgumentTypeError(f"{out}: not a directory")
    return name, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outs", nargs=2, type=parse_named, metavar="NAME=OUT",
                    help="an engine's name and its output folder (two of them)")
    ap.add_argument("--json", help="also write the comparison as JSON to this file")
    ap.add_argument("--md", help="also write the Markdown table to this file")
    a = ap.parse_args()
    report = compare(a.outs)
    text = markdown(report)
    sys.stdout.write(text)
    if a.md:
        with open(a.md, "w", encoding="utf-8") as f:
            f.write(text)
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(report, f, indent=2)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
