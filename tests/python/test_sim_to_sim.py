"""tools/sim_to_sim.py on hand-built summaries: every figure of the table comes from the right
engine's file and field, the verdicts are check_acceptance's, and the wall-time ratio is second /
first."""

import json
import subprocess
import sys

from conftest import REPO

TOOL = REPO / "tools" / "sim_to_sim.py"


def rule(trials, completed, falls=0, mae=None, hip=None, jumps=0, r02=None):
    return {"trials": trials, "completed": completed, "falls": falls, "phase_mae_deg": mae,
            "hip_rmse_to_ref_deg": hip, "trials_with_onset_jumps": jumps,
            "trials_with_backward_jumps": 0, "ref0to2s_hip_rmse_deg": r02}


def write_engine(root, engine, hip, hca_mae, wall):
    studies = {
        "grid": {"rules": {"HCA": rule(357, 352, hip=hip)}},
        "consistency": {"rules": {"FC": rule(40, 40, mae=3.0), "RRC": rule(40, 40, mae=14.0),
                                  "HCA": rule(40, 40, mae=hca_mae)}},
        "reacquisition": {"rules": {"FC": rule(80, 80, mae=72.0, r02=2.5),
                                    "FC-reset": rule(80, 80, mae=3.8, jumps=80, r02=7.0),
                                    "HCA": rule(80, 80, mae=6.9, r02=2.6)},
                          "shams": {"FC": rule(20, 20), "FC-reset": rule(20, 20),
                                    "HCA": rule(20, 20)}},
        "derating": {"rules": {}, "derating": {"HCA": {
            "trials": 5, "walking_continues": 5, "recovery_time_s_mean": 1.0,
            "during": {"hip_rmse_to_ref_deg": 6.5}}}},
        "consistency-sensed": {"rules": {"FC": rule(40, 40, mae=70.0),
                                         "RRC": rule(40, 40, mae=60.0),
                                         "HCA": rule(40, 40, mae=7.0)}},
    }
    for study, body in studies.items():
        d = root / engine / study
        d.mkdir(parents=True)
        body.update({"evaluation": study.split("-")[0], "harness": False, "wall_time_s": wall,
                     "configuration": {"engine": engine}})
        (d / "summary.json").write_text(json.dumps(body))
    return root / engine


def run(*args):
    return subprocess.run([sys.executable, str(TOOL), *map(str, args)], capture_output=True,
                          text=True, check=False)


def test_side_by_side_figures_and_verdicts(tmp_path):
    b = write_engine(tmp_path, "bullet", hip=3.6, hca_mae=3.0, wall=10.0)
    m = write_engine(tmp_path, "mujoco", hip=5.5, hca_mae=4.0, wall=4.0)
    out = run(f"bullet={b}", f"mujoco={m}", "--json", tmp_path / "r.json")
    assert out.returncode == 0, out.stderr
    assert "| Table III | grid: hip RMSE to reference (deg) | 3.60 | 5.50 |" in out.stdout
    assert "| Table IV | consistency: HCA human-clock MAE (deg) | 3.00 | 4.00 |" in out.stdout
    assert "| sensed human | sensed: HCA human-clock MAE (deg) | 7.00 | 7.00 |" in out.stdout
    # The 5.5 deg hip RMSE fails only MuJoCo's grid criterion.
    assert ("grid: bilateral hip RMSE <= 5 deg over completed trials | PASS (3.60 deg) | "
            "FAIL (5.50 deg) |") in out.stdout
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["criteria_held"] == {"bullet": 11, "mujoco": 10}
    assert report["wall_time_ratio"] == 20.0 / 50.0
    assert [e["recorded_engine"] for e in report["engines"]] == ["bullet", "mujoco"]


def test_missing_study_is_na_not_zero(tmp_path):
    b = write_engine(tmp_path, "bullet", hip=3.6, hca_mae=3.0, wall=10.0)
    m = write_engine(tmp_path, "mujoco", hip=3.6, hca_mae=3.0, wall=10.0)
    (m / "consistency-sensed" / "summary.json").unlink()
    out = run(f"bullet={b}", f"mujoco={m}", "--json", tmp_path / "r.json")
    assert out.returncode == 0, out.stderr
    assert "| sensed human | sensed: HCA human-clock MAE (deg) | 7.00 | n/a |" in out.stdout
    assert json.loads((tmp_path / "r.json").read_text())["wall_time_ratio"] is None


def test_bad_argument_is_refused(tmp_path):
    out = run("bullet", f"mujoco={tmp_path}")
    assert out.returncode == 2
    assert "expected NAME=OUT" in out.stderr
