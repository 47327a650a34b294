#!/usr/bin/env python3
"""Checks phasesync-sim free-mode outputs against the acceptance criteria for a walking policy
(docs/results.md, "Tables III-V in free mode").

Usage: check_acceptance.py OUT [--json FILE]

OUT holds the outputs of one policy (docs/results.md, "Tables III-V in free mode"):
  OUT/grid/summary.json            phasesync-sim grid          --policy P --out OUT/grid
  OUT/consistency/summary.json     phasesync-sim consistency   --policy P --out OUT/consistency
  OUT/reacquisition/summary.json   phasesync-sim reacquisition --policy P --out OUT/reacquisition
  OUT/derating/summary.json        phasesync-sim derating      --policy P --out OUT/derating
(`phasesync-sim paper --policy P --out OUT` writes the first three.) A missing study is reported
as missing. Prints one line per criterion and exits 0 only if every criterion holds; --json writes
the same as machine-readable JSON. Standard library only.
"""
import argparse
import json
import os
import sys


def load(out, study):
    path = os.path.join(out, study, "summary.json")
    try:
        with open(path, encoding="utf-8") as f:
            d = json.load(f)
    except FileNotFoundError:
        return None, f"{path}: missing"
    except (OSError, json.JSONDecodeError) as e:
        return None, f"{path}: unreadable ({e})"
    if d.get("evaluation") != study:
        return None, f"{path}: evaluation is {d.get('evaluation')!r}, expected {study!r}"
    if d.get("harness"):
        return None, f"{path}: run in harness mode; the acceptance is for free mode"
    return d, None


def rule(d, name, key="rules"):
    try:
        return d[key][name]
    except (KeyError, TypeError):
        raise KeyError(f"no {key}.{name} in the {d.get('evaluation')} summary")


def grid_checks(grid):
    g = rule(grid, next(iter(grid["rules"])))
    yield ("grid", ">= 350/357 trials complete", f"{g['completed']}/{g['trials']}",
           g["completed"] >= 350 and g["trials"] == 357)
    yield ("grid", "bilateral hip RMSE <= 5 deg over completed trials",
           f"{g['hip_rmse_to_ref_deg']:.2f} deg", g["hip_rmse_to_ref_deg"] <= 5.0)


def consistency_checks(cons):
    falls = {n: r["falls"] for n, r in cons["rules"].items()}
    done = {n: f"{r['completed']}/{r['trials']}" for n, r in cons["rules"].items()}
    total = sum(r["trials"] for r in cons["rules"].values())
    yield ("consistency", "all 120 rollouts complete without a fall",
           ", ".join(f"{n} {done[n]}" for n in done), total == 120
           and all(v == 0 for v in falls.values())
           and all(r["completed"] == r["trials"] for r in cons["rules"].values()))
    hca = rule(cons, "HCA")["phase_mae_deg"]
    rrc = rule(cons, "RRC")["phase_mae_deg"]
    yield ("consistency", "HCA human-clock phase MAE <= 15 deg", f"{hca:.2f} deg", hca <= 15.0)
    yield ("consistency", "RRC phase MAE >= 3x HCA's", f"{rrc:.2f} deg = {rrc / hca:.2f}x"
           if hca > 0 else f"{rrc:.2f} deg", hca > 0 and rrc >= 3.0 * hca)


def reacquisition_checks(re):
    groups = list(re["rules"].values()) + list(re.get("shams", {}).values())
    total = sum(r["trials"] for r in groups)
    yield ("reacquisition", "all 300 rollouts (240 + 60 shams) complete without a fall",
           ", ".join(f"{n} {r['completed']}/{r['trials']}" for n, r in re["rules"].items())
           + "; shams " + ", ".join(f"{n} {r['completed']}/{r['trials']}"
                                    for n, r in re.get("shams", {}).items()),
           total == 300 and all(r["falls"] == 0 and r["completed"] == r["trials"]
                                for r in groups))
    hca = rule(re, "HCA")
    fc = rule(re, "FC")
    reset = rule(re, "FC-reset")
    yield ("reacquisition", "HCA phase MAE <= 20 deg (FC continuation for reference)",
           f"{hca['phase_mae_deg']:.2f} deg (FC {fc['phase_mae_deg']:.2f})",
           hca["phase_mae_deg"] <= 20.0)
    yield ("reacquisition", "FC reset jumps in every nonzero-offset trial",
           f"{reset['trials_with_onset_jumps']}/{reset['trials']}",
           reset["trials_with_onset_jumps"] == reset["trials"])
    yield ("reacquisition", "HCA never jumps",
           f"{hca['trials_with_onset_jumps']} onset, {hca['trials_with_backward_jumps']} "
           "backward", hca["trials_with_onset_jumps"] == 0
           and hca["trials_with_backward_jumps"] == 0)
    a, b = hca["ref0to2s_hip_rmse_deg"], reset["ref0to2s_hip_rmse_deg"]
    yield ("reacquisition", "HCA 0-2 s reference hip RMSE below FC reset's",
           f"{a:.2f} vs {b:.2f} deg ({100 * (a - b) / b:+.1f} %)" if b > 0 else f"{a:.2f}",
           a < b)


def derating_checks(der):
    per_rule = der.get("derating", {})
    walking = sum(r["walking_continues"] for r in per_rule.values())
    total = sum(r["trials"] for r in per_rule.values())
    yield ("derating", "the policy keeps walking through every derating rollout",
           f"{walking}/{total}", total > 0 and walking == total)


STUDIES = [("grid", grid_checks), ("consistency", consistency_checks),
           ("reacquisition", reacquisition_checks), ("derating", derating_checks)]


def checks(out):
    """Yields (study, criterion, measured text, passed or None when it could not be evaluated)."""
    for study, fn in STUDIES:
        summary, err = load(out, study)
        if err:
            yield study, "summary", err, None
            continue
        rows = []
        try:
            for row in fn(summary):
                rows.append(row)
        except KeyError as e:
            rows.append((study, "summary", f"incomplete: {e}", None))
        yield from rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="directory holding grid/, consistency/, reacquisition/, derating/")
    ap.add_argument("--json", help="also write the results as JSON to this file")
    a = ap.parse_args()
    rows = [{"study": study, "criterion": criterion, "measured": measured, "passed": ok}
            for study, criterion, measured, ok in checks(a.out)]
    for r in rows:
        mark = {True: "PASS", False: "FAIL", None: "MISSING"}[r["passed"]]
        print(f"{mark:8s}{r['study']:15s}{r['criterion']}: {r['measured']}")
    passed = all(r["passed"] is True for r in rows)
    print(f"{sum(r['passed'] is True for r in rows)}/{len(rows)} criteria hold")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump({"out": a.out, "all_passed": passed, "criteria": rows}, f, indent=2)
            f.write("\n")
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
