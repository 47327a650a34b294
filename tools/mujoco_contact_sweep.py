#!/usr/bin/env python3
"""How far the sim-to-sim result holds: the shipped policy in MuJoCo over a sweep of its contact
parameters, one at a time from the exported defaults (docs/engines.md, "Contact parameters").

Usage: mujoco_contact_sweep.py --sim build/sim/phasesync-sim --out out/contact-sweep
           [--quick] [--threads N] [--seed S]

For each setting it runs, with --engine mujoco and the setting's --ground-friction /
--mujoco-solref / --mujoco-solimp, the free-mode grid (Table III), the consistency study (Table
IV) and the derating at 20 start phases (the protocol's 50 % for 4 s), and reports the figures the
acceptance reads: grid trials done and hip RMSE, falls in the 120 timing rollouts, HCA's
human-clock MAE and RRC's multiple of it, and the derating rollouts that keep walking. --quick
cuts every study to a few trials of 2 s (the CI smoke test; its figures mean nothing).
Writes OUT/summary.json and OUT/table.md, with each run's own outputs under OUT/runs/; OUT is
complete or absent (written in OUT.incomplete, renamed at the end). Standard library only.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

# One parameter at a time around MuJoCo's defaults (solref 0.02,1; solimp 0.9,0.95,0.001) and the
# nominal friction 1.0: the ranges engineers try first when a contact looks too soft or too hard.
SETTINGS = [
    ("nominal", []),
    ("friction 0.6", ["--ground-friction", "0.6"]),
    ("friction 1.4", ["--ground-friction", "1.4"]),
    ("solref 0.01,1 (stiffer)", ["--mujoco-solref", "0.01,1"]),
    ("solref 0.04,1 (softer)", ["--mujoco-solref", "0.04,1"]),
    ("solref 0.02,0.5 (underdamped)", ["--mujoco-solref", "0.02,0.5"]),
    ("solimp 0.95,0.99,0.001 (harder)", ["--mujoco-solimp", "0.95,0.99,0.001"]),
    ("solimp 0.5,0.95,0.01 (softer onset)", ["--mujoco-solimp", "0.5,0.95,0.01"]),
]

STUDIES = {  # study -> its arguments beyond the common ones
    "grid": [],
    "consistency": [],
    "derating": ["--starts", "20"],
}
QUICK = {"grid": ["--trials-limit", "2", "--duration", "2"],
         "consistency": ["--trials-limit", "3", "--duration", "2"],
         "derating": ["--starts", "1", "--duration", "3", "--derate-start", "2.5",
                      "--derate-end", "3.5"]}


def run_study(sim, study, setting_args, out, common, quick):
    args = QUICK[study] if quick else STUDIES[study]
    cmd = [sim, study, "--engine", "mujoco", "--quiet", "--no-csv", "--out", out,
           *common, *setting_args, *args]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        return json.load(f)


def figures(grid, cons, der):
    g = next(iter(grid["rules"].values()))
    rules = cons["rules"]
    hca, rrc = rules["HCA"]["phase_mae_deg"], rules["RRC"]["phase_mae_deg"]
    d = der["derating"]["HCA"]
    return {
        "grid_completed": g["completed"], "grid_trials": g["trials"],
        "grid_hip_rmse_deg": g["hip_rmse_to_ref_deg"],
        "timing_falls": sum(r["falls"] for r in rules.values()),
        "timing_trials": sum(r["trials"] for r in rules.values()),
        "hca_mae_deg": hca, "rrc_mae_deg": rrc,
        "rrc_over_hca": rrc / hca if hca and rrc is not None else None,
        "derating_walking": d["walking_continues"], "derating_trials": d["trials"],
        "wall_time_s": grid["wall_time_s"] + cons["wall_time_s"] + der["wall_time_s"],
    }


def fmt(v, digits=2):
    return "—" if v is None else f"{v:.{digits}f}"


def table(rows):
    lines = ["| setting | grid done | grid hip RMSE ° | timing falls | HCA MAE ° | RRC / HCA | "
             "derating walking | wall s |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        f = r["figures"]
        lines.append(
            f"| {r['setting']} | {f['grid_completed']}/{f['grid_trials']} | "
            f"{fmt(f['grid_hip_rmse_deg'])} | {f['timing_falls']}/{f['timing_trials']} | "
            f"{fmt(f['hca_mae_deg'])} | {fmt(f['rrc_over_hca'])} | "
            f"{f['derating_walking']}/{f['derating_trials']} | {fmt(f['wall_time_s'], 1)} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", required=True, help="the phasesync-sim program")
    ap.add_argument("--out", required=True, help="output folder (must not exist)")
    ap.add_argument("--quick", action="store_true", help="a few short trials per study (CI)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    if os.path.exists(a.out):
        print(f"mujoco_contact_sweep: {a.out} exists; remove it or choose another --out",
              file=sys.stderr)
        return 2
    staging = a.out + ".incomplete"
    shutil.rmtree(staging, ignore_errors=True)
    common = ["--threads", str(a.threads), "--seed", str(a.seed)]
    settings = SETTINGS[:2] if a.quick else SETTINGS
    rows = []
    for i, (name, setting_args) in enumerate(settings):
        runs = {study: run_study(a.sim, study, setting_args,
                                 os.path.join(staging, "runs", f"{i}", study), common, a.quick)
                for study in STUDIES}
        rows.append({"setting": name, "arguments": setting_args,
                     "figures": figures(runs["grid"], runs["consistency"], runs["derating"])})
    text = table(rows)
    with open(os.path.join(staging, "table.md"), "w", encoding="utf-8") as f:
        f.write(text)
    with open(os.path.join(staging, "summary.json"), "w", encoding="utf-8") as f:
        json.dump({"schema": "phasesync-contact-sweep/1", "engine": "mujoco", "seed": a.seed,
                   "quick": a.quick, "settings": rows}, f, indent=2)
        f.write("\n")
    os.rename(staging, a.out)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
