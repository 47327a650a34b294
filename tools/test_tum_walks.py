#!/usr/bin/env python3
"""Tests of tools/tum_walks.py (the TUM walk converter, docs/real-data.md). Standard unittest.

Usage: test_tum_walks.py [SRC_DATA_DIR]
With SRC_DATA_DIR (../shared/data/real/tum-aries-walks/data) present, it also converts walk_4
and checks that the result is byte-identical to the committed data/real/walk_4_*.csv. Without it,
or without numpy/scipy, it exits 77 after the tests it could run (CTest: skipped, not passed), so
that a missing precondition never reads as a pass; ./scripts/test.sh fails on that skip.
"""
import math
import os
import sys
import tempfile
import unittest

try:
    import numpy as np
    import scipy  # noqa: F401  (tum_walks needs it)
except ImportError as e:  # CTest treats 77 as skipped (SKIP_RETURN_CODE)
    print(f"test_tum_walks.py: skipped: {e} (install python3-numpy and python3-scipy)")
    sys.exit(77)

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import tum_walks as tw  # noqa: E402

ROOT = os.path.dirname(HERE)
SRC = None


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


class Geometry(unittest.TestCase):
    def test_quaternion_matrix(self):
        half = math.radians(30) / 2
        q = np.array([[1, 0, 0, 0], [math.cos(half), 0, math.sin(half), 0]], float)
        R = tw.quat_to_matrix(q)
        np.testing.assert_allclose(R[0], np.eye(3), atol=1e-12)
        np.testing.assert_allclose(R[1], rot_y(math.radians(30)), atol=1e-12)

    def test_zyx_round_trip(self):
        R = (rot_z(0.4) @ rot_y(-0.3))[None]
        roll, pitch, yaw = tw.zyx_angles(R)[0]
        self.assertAlmostEqual(roll, 0.0, places=12)
        self.assertAlmostEqual(pitch, -0.3, places=12)
        self.assertAlmostEqual(yaw, 0.4, places=12)

    def test_rotation_between(self):
        a = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
        b = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        C = tw.rotation_between(a, b)
        np.testing.assert_allclose(np.einsum("nij,nj->ni", C, a), b, atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(C), [1.0, 1.0], atol=1e-12)

    def test_inclination_sign_is_the_projects_pitch(self):
        # Positive pitch about y tilts the segment's z forward (exoskeleton_model.hpp).
        self.assertAlmostEqual(tw.inclination(rot_y(0.2)[None])[0], 0.2, places=12)
        # Heading does not enter.
        self.assertAlmostEqual(tw.inclination((rot_z(2.0) @ rot_y(0.2))[None])[0], 0.2, places=12)

    def test_knee_is_child_minus_parent(self):
        thigh, shank = rot_y(-0.3)[None], rot_y(0.5)[None]
        self.assertAlmostEqual(tw.relative_pitch(thigh, shank)[0], 0.8, places=12)

    def test_mirror_flips_lateral_vector_and_axial_rates(self):
        np.testing.assert_array_equal(tw.MIRROR_VECTOR, [1, -1, 1])
        np.testing.assert_array_equal(tw.MIRROR_AXIAL, [-1, 1, -1])

    def test_frame_keeps_long_axis_and_is_right_handed(self):
        M = tw.frame_from_axes(np.array([1.0, 0.2, 0.1]), np.array([0.0, -1.0, 0.0]))
        np.testing.assert_allclose(M[:, 2], [0, -1, 0], atol=1e-12)
        np.testing.assert_allclose(M.T @ M, np.eye(3), atol=1e-12)
        self.assertAlmostEqual(np.linalg.det(M), 1.0, places=12)


class HeelStrikes(unittest.TestCase):
    def test_detector_finds_the_dip_after_each_swing_peak(self):
        fs, stride = 98.8, 1.1
        t = np.arange(0, 20, 1 / fs)
        rate = np.zeros_like(t)
        truth = []
        for k in range(1, 17):
            peak = k * stride
            rate += math.radians(300) * np.exp(-0.5 * ((t - peak) / 0.06) ** 2)
            rate -= math.radians(200) * np.exp(-0.5 * ((t - peak - 0.19) / 0.02) ** 2)
            truth.append(peak + 0.19)
        strikes = tw.heel_strikes(t, rate)
        self.assertEqual(len(strikes), 16)
        np.testing.assert_allclose(t[strikes], truth, atol=1.5 / fs)
        stats = tw.stride_statistics(t, strikes)
        self.assertAlmostEqual(stats["median_stride_s"], stride, delta=0.011)
        self.assertEqual(stats["outlier_strides"], 0)

    def test_truth_phase_is_linear_and_in_bank_convention(self):
        t = np.arange(0, 3.01, 0.01)
        strikes = np.array([0, 100, 300])
        k0, k1, phase, cadence = tw.truth_phase(t, strikes)
        self.assertEqual((k0, k1), (0, 300))
        self.assertAlmostEqual(phase[0], 0.5)           # own heel strike = bank phase 0.5
        self.assertAlmostEqual(phase[50], 0.0)          # half-way through the first stride
        self.assertAlmostEqual(phase[200], 0.0)         # half-way through the 2-s stride
        self.assertAlmostEqual(cadence[10], 62 / 60)    # 1-s stride at f_nom = 60/62 Hz
        self.assertAlmostEqual(cadence[150], 62 / 120)


class Reading(unittest.TestCase):
    def write(self, d, name, text):
        p = os.path.join(d, name)
        with open(p, "w") as f:
            f.write(text)
        return p

    def test_empty_header_column_has_no_data(self):
        with tempfile.TemporaryDirectory() as d:
            p = self.write(d, "a.txt", "Time\tA_x\t\tB_x\n00:00:01.5\t1.0\t2.0\n00:00:01.6\t3\t4\n")
            t, cols = tw.read_table(p)
            np.testing.assert_allclose(t, [1.5, 1.6])
            self.assertEqual(sorted(cols), ["A_x", "B_x"])
            np.testing.assert_allclose(cols["B_x"], [2.0, 4.0])

    def test_errors_name_file_and_line(self):
        with tempfile.TemporaryDirectory() as d:
            p = self.write(d, "b.txt", "Time\tA_x\n00:00:01.5\tabc\n")
            with self.assertRaisesRegex(tw.ConversionError, r"b.txt:2: not a number"):
                tw.read_table(p)
            p = self.write(d, "c.txt", "Time\tA_x\nnoon\t1\n")
            with self.assertRaisesRegex(tw.ConversionError, r"c.txt:2: field 'Time'"):
                tw.read_table(p)
            p = self.write(d, "e.txt", "Time\tA_x\n")
            with self.assertRaisesRegex(tw.ConversionError, r"e.txt: no data rows"):
                tw.read_table(p)
            with self.assertRaisesRegex(tw.ConversionError, r"missing.txt: cannot open"):
                tw.read_table(os.path.join(d, "missing.txt"))

    def test_missing_source_folder_fails_cleanly(self):
        with tempfile.TemporaryDirectory() as d:
            self.assertEqual(tw.main([os.path.join(d, "nope"), os.path.join(d, "out")]), 1)


class EndToEnd(unittest.TestCase):
    def test_converter_on_the_committed_excerpt(self):
        """tests/data/tum_excerpt: 6 s of walk_6, both legs, through every stage."""
        src = os.path.join(ROOT, "tests", "data", "tum_excerpt")
        with tempfile.TemporaryDirectory() as d:
            report = os.path.join(d, "report.json")
            self.assertEqual(tw.main([src, d, "--report", report]), 0)
            import json
            with open(report) as f:
                stats = json.load(f)
            for leg in ("left", "right"):
                s = stats[f"walk_6_{leg}"]
                self.assertEqual(s["heel_strikes"], 6)
                self.assertAlmostEqual(s["median_stride_s"], 0.99, delta=0.02)
                self.assertEqual(s["outlier_strides"], 0)
                self.assertGreater(s["hip_at_heel_strike_minus_mean_deg"], 5.0)
                with open(os.path.join(d, f"walk_6_{leg}.csv")) as f:
                    lines = [ln for ln in f if not ln.startswith("#")]
                self.assertEqual(lines[0].strip().split(","), tw.COLUMNS)
                rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
                # 19.76 Hz, truth in [0, 1), cadence near the walk's (0.99 s strides).
                self.assertAlmostEqual(np.median(np.diff(rows[:, 0])), 5 / 98.8, delta=0.002)
                self.assertTrue(np.all((rows[:, -2] >= 0) & (rows[:, -2] < 1)))
                self.assertAlmostEqual(np.median(rows[:, -1]), 1 / 0.99 / (60 / 62), delta=0.03)


class CommittedData(unittest.TestCase):
    def test_committed_recordings_have_the_format_header(self):
        for name in ("walk_4", "walk_5", "walk_6", "walk_mix"):
            for leg in ("left", "right"):
                path = os.path.join(ROOT, "data", "real", f"{name}_{leg}.csv")
                with open(path) as f:
                    lines = [ln for ln in f if not ln.startswith("#")]
                self.assertEqual(lines[0].strip().split(","), tw.COLUMNS)
                self.assertGreater(len(lines), 1000)

    def test_converter_reproduces_committed_walk(self):
        if SRC is None or not os.path.isdir(os.path.join(SRC, "walk_4")):
            self.skipTest("source recordings not present (../shared/data/real/tum-aries-walks/"
                          "data): conversion check skipped")
        with tempfile.TemporaryDirectory() as d:
            self.assertEqual(tw.main([SRC, d, "--walks", "walk_4"]), 0)
            for leg in ("left", "right"):
                with open(os.path.join(d, f"walk_4_{leg}.csv")) as a, \
                        open(os.path.join(ROOT, "data", "real", f"walk_4_{leg}.csv")) as b:
                    self.assertEqual(a.read(), b.read(), f"walk_4_{leg}.csv differs")


if __name__ == "__main__":
    if len(sys.argv) > 1 and not sys.argv[1].startswith("-"):
        SRC = sys.argv.pop(1)
    result = unittest.main(verbosity=1, exit=False).result
    if not result.wasSuccessful():
        sys.exit(1)
    sys.exit(77 if result.skipped else 0)  # 77: CTest's SKIP_RETURN_CODE
