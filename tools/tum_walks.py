#!/usr/bin/env python3
"""Convert the TUM Aries Lab walking recordings into the project's recording CSV (docs/real-data.md).

Usage: tum_walks.py SRC_DATA_DIR OUT_DIR [--walks walk_4 walk_5 ...] [--report FILE.json]

SRC_DATA_DIR holds walk_*/ folders of the TUM-Aries-Lab/adaptive-oscillators repository (commit
313f01134ae60a9b135026a53d1995578c1aa38e, MIT licence), e.g.
../shared/data/real/tum-aries-walks/data. For every walk and leg it writes
OUT_DIR/<walk>_<leg>.csv in the recording format of docs/imu-corpus.md (the right leg mirrored
into the left-leg convention), with an IMU-derived joint-angle target and a heel-strike truth
phase from the foot IMU only, and prints the stride statistics of the detector.

Steps (each a function below, in this order):
  1. read_walk        the tab-separated files (time HH:MM:SS.ffffff; the empty header column of the
                      IMU files has no data behind it and is dropped);
  2. calibrate_frames per segment a constant rotation from the sensor frame to the project frame
                      (x forward, y to the wearer's left, z up the segment): the long axis from the
                      mount (sensor y along thigh, shank and pelvis, pointing down; foot sensor y
                      up), the sagittal axis from the principal axis of the segment's gyro while
                      walking (functional calibration), its sign from the knee-flexion check;
  3. joint_angles     hip, knee, ankle from the relative orientation of adjacent segments;
  4. heel_strikes     from the foot gyro only;
  5. to_recording     mirror (right leg), ZYX angles, causal anti-alias low-pass, decimate by 5.
Needs numpy and scipy (Debian python3-numpy, python3-scipy).
"""
import argparse
import json
import math
import os
import sys

import numpy as np
from scipy import signal

SEGMENTS = ("Pelvis", "UppLeg", "LowLeg", "Foot")
DECIMATION = 5                       # 98.8 Hz / 5 = 19.76 Hz, the paper's IMU rate
ANTI_ALIAS_HZ = 8.0                  # below the 9.88 Hz Nyquist frequency of the decimated rate
ANTI_ALIAS_ORDER = 4                 # causal Butterworth, as a device's decimation filter would be
NOMINAL_FREQUENCY_HZ = 60.0 / 62.0   # cadence_scale 1 (docs/human-phase.md)
# Heel-strike detector (docs/real-data.md): swing peaks of the sign-aligned foot sagittal gyro,
# then the most negative foot rate (the foot slapping flat) shortly after.
SWING_PEAK_MIN_DEGPS = 150.0
SWING_PEAK_MIN_SEPARATION_S = 0.5
HEEL_STRIKE_SEARCH_S = 0.35
SOURCE_RATE_HZ = 98.8                 # median sample interval 10.12 ms
TILT_CORRECTION_HZ = 0.1             # the orientation's tilt follows the accelerometer over ~10 s
# A stride this much longer or shorter than the walk's median is a detector failure.
STRIDE_OUTLIER_RATIO = 1.5

COLUMNS = (["time_s"] +
           [f"{seg}_{q}" for seg in ("thigh", "shank")
            for q in ("acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z",
                      "roll", "pitch", "yaw")] +
           ["hip_rad", "knee_rad", "ankle_rad", "phase_cycles", "cadence_scale"])


class ConversionError(Exception):
    """A source file that cannot be converted: the message names the file and the reason."""


# ---------------------------------------------------------------------------------------------
# 1. Reading

def parse_clock(cell, path, line):
    try:
        h, m, s = cell.split(":")
        return int(h) * 3600 + int(m) * 60 + float(s)
    except ValueError:
        raise ConversionError(f"{path}:{line}: field 'Time': not HH:MM:SS.ffffff ('{cell}')")


def read_table(path):
    """Returns (time_s, {column: values}) of one TUM file, without the empty header column."""
    if not os.path.isfile(path):
        raise ConversionError(f"{path}: cannot open file")
    with open(path, encoding="utf-8") as f:
        header = f.readline().rstrip("\r\n").split("\t")
        names = [h for h in header[1:] if h != ""]
        times, rows = [], []
        for line_number, line in enumerate(f, start=2):
            cells = [c for c in line.rstrip("\r\n").split("\t")]
            if len(cells) == 1 and cells[0] == "":
                continue
            values = cells[1:]
            if len(values) != len(names):
                raise ConversionError(f"{path}:{line_number}: {len(values)} values for "
                                      f"{len(names)} named columns")
            times.append(parse_clock(cells[0], path, line_number))
            try:
                rows.append([float(v) for v in values])
            except ValueError:
                raise ConversionError(f"{path}:{line_number}: not a number")
    if not rows:
        raise ConversionError(f"{path}: no data rows")
    data = np.asarray(rows)
    return np.asarray(times), {n: data[:, i] for i, n in enumerate(names)}


def read_walk(walk_dir, leg):
    """Acceleration (m/s^2), gyro (rad/s) and orientation matrices per segment of one leg."""
    tables = {}
    for kind in ("Accelerometers", "Gyroscopes", "Quaternions"):
        tables[kind] = read_table(os.path.join(walk_dir, f"{kind}_{leg}.txt"))
    t = tables["Accelerometers"][0]
    for kind, (tk, _) in tables.items():
        if len(tk) != len(t) or np.max(np.abs(tk - t)) > 1e-6:
            raise ConversionError(f"{walk_dir}/{kind}_{leg}.txt: time column differs from "
                                  "Accelerometers")
    if np.any(np.diff(t) <= 0):
        raise ConversionError(f"{walk_dir}/Accelerometers_{leg}.txt: time not increasing")
    walk = {"time_s": t - t[0]}
    for seg in SEGMENTS:
        acc = np.stack([tables["Accelerometers"][1][f"{seg}_{a}"] for a in "xyz"], 1)
        gyro = np.stack([tables["Gyroscopes"][1][f"{seg}_{a}"] for a in "xyz"], 1)
        quat = np.stack([tables["Quaternions"][1][f"{seg}_{a}"] for a in "wxyz"], 1)
        walk[seg] = {"acc": acc, "gyro": np.radians(gyro),
                     "R": correct_tilt(quat_to_matrix(quat), acc)}
    return walk


def quat_to_matrix(q):
    """Sensor-to-world rotation matrices (world z up) of unit quaternions (w, x, y, z)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    R = np.empty((len(w), 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - w * z)
    R[:, 0, 2] = 2 * (x * z + w * y)
    R[:, 1, 0] = 2 * (x * y + w * z)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - w * x)
    R[:, 2, 0] = 2 * (x * z - w * y)
    R[:, 2, 1] = 2 * (y * z + w * x)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


# ---------------------------------------------------------------------------------------------
# 2. Sensor-to-segment calibration

# Long (proximal-pointing, "up") axis of each segment in its sensor frame, from the mount: at rest
# thigh, shank and pelvis sensors read about -9.7 m/s^2 on y (y points down the segment), the foot
# sensor about +9.6 on y (PROVENANCE.md of the source).
LONG_AXIS = {"Pelvis": (0, -1, 0), "UppLeg": (0, -1, 0), "LowLeg": (0, -1, 0), "Foot": (0, 1, 0)}


def principal_axis(gyro, long_axis):
    """Unit direction, perpendicular to the segment's long axis, of the largest angular-rate
    variance: the flexion axis while walking. The rate about the long axis is removed first: the
    walks turn round every few seconds, and the turns' yaw rate would otherwise tilt the thigh's
    axis by about 30 deg towards its long axis."""
    u = np.asarray(long_axis, float) / np.linalg.norm(long_axis)
    perpendicular = gyro - np.outer(gyro @ u, u)
    centred = perpendicular - perpendicular.mean(0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    return vt[0]


def frame_from_axes(lateral, up):
    """Columns: project x (forward), y (left), z (up) in sensor coordinates; z (the mount's long
    axis) is kept, y is orthogonalised to it."""
    z = up / np.linalg.norm(up)
    y = lateral - np.dot(lateral, z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return np.stack([x, y, z], 1)


def inclination(frame):
    """Sagittal inclination of a segment (rad, + = its z axis tilted forward, the project's pitch
    sign): the angle of world up in the segment's x-z plane. It needs only the tilt, not the
    heading, so the sensors' independent yaw errors do not enter the joint angles."""
    up = frame[:, 2, :]  # world z in segment coordinates (row 2 of segment-to-world)
    return np.arctan2(-up[:, 0], up[:, 2])


def relative_pitch(R_parent, R_child):
    """Sagittal rotation of the child relative to the parent: the difference of their
    inclinations (the planar relative orientation of adjacent segments)."""
    return inclination(R_child) - inclination(R_parent)


def correct_tilt(R, acc):
    """The source quaternions' tilt drifts away from the accelerometers across the session (the
    thigh's mean up direction differs from its mean specific force by 10 deg in walk_4 and 40 deg
    in walk_mix, while the accelerometer means agree across walks), so each orientation is turned,
    in the sensor frame, by the rotation that takes the accelerometer's slow direction onto the
    orientation's slow up direction (both zero-phase low-passed at TILT_CORRECTION_HZ): the
    quaternion keeps its within-stride dynamics and heading, the accelerometer sets the tilt."""
    sos = signal.butter(2, TILT_CORRECTION_HZ, fs=SOURCE_RATE_HZ, output="sos")
    up = np.einsum("nji,j->ni", R, np.array([0.0, 0.0, 1.0]))
    u = signal.sosfiltfilt(sos, up, axis=0)
    a = signal.sosfiltfilt(sos, acc, axis=0)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    C = rotation_between(a, u)  # C a = u, so (R C)^T z = C^T u = a
    return np.einsum("nij,njk->nik", R, C)


def rotation_between(a, b):
    """Per row, the smallest rotation matrix taking unit vector a onto unit vector b."""
    v = np.cross(a, b)
    c = np.sum(a * b, axis=1)
    K = np.zeros((len(a), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    return np.eye(3) + K + np.einsum("nij,njk->nik", K, K) / (1.0 + c)[:, None, None]


def calibrate_frames(walk):
    """Adds 'M' (sensor -> project frame) per segment and 'frames' (segment-to-world) to walk.

    Thigh, shank and foot: lateral axis = principal gyro axis. The signs are made consistent along
    the leg (thigh and shank sensors strapped alike, the foot's rate correlated with the shank's), and the common sign
    is the one for which the knee's large excursion (swing) is flexion, i.e. positive: that makes
    y point to the wearer's left on either leg. The pelvis's lateral axis is the thigh's, seen from
    the pelvis sensor on average (its own gyro is dominated by yaw), orthogonalised to its long axis.
    """
    lat = {s: principal_axis(walk[s]["gyro"], LONG_AXIS[s]) for s in ("UppLeg", "LowLeg", "Foot")}
    # Thigh and shank sensors are strapped alike (x lateral, y down the segment), so their
    # axes take the sign of sensor x; the foot's rate correlates with the shank's (0.98-0.99 on
    # these walks), so it takes the sign that makes the correlation positive.
    for s in ("UppLeg", "LowLeg"):
        if lat[s][0] < 0:
            lat[s] = -lat[s]
    if np.dot(walk["Foot"]["gyro"] @ lat["Foot"], walk["LowLeg"]["gyro"] @ lat["LowLeg"]) < 0:
        lat["Foot"] = -lat["Foot"]
    for sign in (1.0, -1.0):
        M = {s: frame_from_axes(sign * lat[s], np.asarray(LONG_AXIS[s], float)) for s in lat}
        knee = relative_pitch(walk["UppLeg"]["R"] @ M["UppLeg"], walk["LowLeg"]["R"] @ M["LowLeg"])
        lo, med, hi = np.percentile(knee, [2, 50, 98])
        if hi - med > med - lo:
            break
    else:
        raise ConversionError("knee-flexion check failed for both axis signs")
    thigh_world_y = np.einsum("nij,j->ni", walk["UppLeg"]["R"], M["UppLeg"][:, 1])
    pelvis_lat = np.einsum("nji,nj->ni", walk["Pelvis"]["R"], thigh_world_y).mean(0)
    M["Pelvis"] = frame_from_axes(pelvis_lat, np.asarray(LONG_AXIS["Pelvis"], float))
    for s in SEGMENTS:
        walk[s]["M"] = M[s]
        walk[s]["frame"] = walk[s]["R"] @ M[s]
    return walk


# ---------------------------------------------------------------------------------------------
# 3. IMU-derived joint angles (project convention: hip and knee + = flexion, ankle + =
# dorsiflexion; child = parent * pitch(sign * q) with sign -1 for hip and ankle, +1 for the knee,
# exoskeleton_model.hpp)

def joint_angles(walk):
    f = {s: walk[s]["frame"] for s in SEGMENTS}
    hip = -relative_pitch(f["Pelvis"], f["UppLeg"])
    knee = relative_pitch(f["UppLeg"], f["LowLeg"])
    ankle = -relative_pitch(f["LowLeg"], f["Foot"])
    return np.stack([hip, knee, ankle], 1)


# ---------------------------------------------------------------------------------------------
# 4. Heel strikes from the foot IMU only

def foot_sagittal_rate(walk):
    """Foot angular rate about its (left-pointing) lateral axis, sign-aligned so that swing is
    positive (the foot swings forward: toes up relative to its stance, negative pitch rate)."""
    return -(walk["Foot"]["gyro"] @ walk["Foot"]["M"][:, 1])


def heel_strikes(time_s, foot_rate):
    """Heel-strike times: each swing peak of the sign-aligned foot rate above
    SWING_PEAK_MIN_DEGPS (peaks at least SWING_PEAK_MIN_SEPARATION_S apart), then the minimum of
    the rate in the HEEL_STRIKE_SEARCH_S after it (the foot rotating flat after contact)."""
    dt = float(np.median(np.diff(time_s)))
    peaks, _ = signal.find_peaks(foot_rate, height=math.radians(SWING_PEAK_MIN_DEGPS),
                                 distance=max(1, int(round(SWING_PEAK_MIN_SEPARATION_S / dt))))
    search = int(round(HEEL_STRIKE_SEARCH_S / dt))
    strikes = []
    for p in peaks:
        end = min(len(foot_rate), p + search + 1)
        if end - p < search:
            continue
        strikes.append(p + int(np.argmin(foot_rate[p:end])))
    return np.asarray(strikes, dtype=int)


def sign_checks(angles, strikes):
    """The checks that fix the axis signs, re-measured on the result (docs/real-data.md): the
    knee's large excursion is flexion (swing), and the hip is more flexed at the leg's own heel
    strike than on average (the thigh is forward at contact). A failure stops the conversion."""
    hip, knee = np.degrees(angles[:, 0]), np.degrees(angles[:, 1])
    lo, med, hi = np.percentile(knee, [2, 50, 98])
    hip_at_strike = float(np.mean(hip[strikes]) - np.mean(hip))
    checks = {"knee_p2_p50_p98_deg": [float(lo), float(med), float(hi)],
              "hip_at_heel_strike_minus_mean_deg": hip_at_strike}
    if not hi - med > med - lo:
        raise ConversionError(f"knee-flexion check failed: percentiles 2/50/98 {lo:.0f}/{med:.0f}/"
                              f"{hi:.0f} deg")
    if not hip_at_strike > 5.0:
        raise ConversionError(f"hip-flexion-at-heel-strike check failed ({hip_at_strike:.1f} deg)")
    return checks


def stride_statistics(time_s, strikes):
    strides = np.diff(time_s[strikes])
    med = float(np.median(strides))
    outliers = int(np.sum((strides > STRIDE_OUTLIER_RATIO * med) |
                          (strides < med / STRIDE_OUTLIER_RATIO)))
    return {"heel_strikes": int(len(strikes)), "strides": int(len(strides)),
            "median_stride_s": med, "mean_stride_s": float(strides.mean()),
            "sd_stride_s": float(strides.std(ddof=1)), "min_stride_s": float(strides.min()),
            "max_stride_s": float(strides.max()), "outlier_strides": outliers}


def truth_phase(time_s, strikes):
    """Phase linear from one heel strike of the recorded leg's foot to its next, shifted by half a
    cycle to the bank convention (bank phase 0 is the contralateral heel strike, the recorded leg's
    own at about 0.5); and the stride's cadence scale. Defined from the first to the last strike."""
    ts = time_s[strikes]
    k0, k1 = strikes[0], strikes[-1]
    t = time_s[k0:k1 + 1]
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
    frac = (t - ts[i]) / (ts[i + 1] - ts[i])
    phase = np.mod(i + frac + 0.5, 1.0)
    cadence = 1.0 / (ts[i + 1] - ts[i]) / NOMINAL_FREQUENCY_HZ
    return k0, k1, phase, cadence


# ---------------------------------------------------------------------------------------------
# 5. The recording: mirror, orientation angles, low-pass, decimate

MIRROR_VECTOR = np.array([1.0, -1.0, 1.0])   # reflection across the sagittal plane (y -> -y)
MIRROR_AXIAL = np.array([-1.0, 1.0, -1.0])   # an angular rate is a pseudovector


def zyx_angles(R):
    """roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll) (docs/imu-corpus.md)."""
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    pitch = -np.arcsin(np.clip(R[:, 2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    return np.stack([roll, pitch, yaw], 1)


def heading_frame(walk):
    """World frames turned with the pelvis's heading (its forward axis projected on the ground):
    the recordings turn round every few seconds, and a wearable AHRS has no absolute yaw, so the
    segments' yaw is taken relative to the walking direction."""
    fwd = walk["Pelvis"]["frame"][:, :, 0]
    psi = np.arctan2(fwd[:, 1], fwd[:, 0])
    c, s = np.cos(psi), np.sin(psi)
    H = np.zeros((len(psi), 3, 3))
    H[:, 0, 0], H[:, 0, 1], H[:, 1, 0], H[:, 1, 1], H[:, 2, 2] = c, -s, s, c, 1.0
    return H


def segment_channels(walk, seg, H, mirror):
    M = walk[seg]["M"]
    acc = walk[seg]["acc"] @ M
    gyro = walk[seg]["gyro"] @ M
    euler = zyx_angles(np.einsum("nji,njk->nik", H, walk[seg]["frame"]))
    if mirror:
        acc = acc * MIRROR_VECTOR
        gyro = gyro * MIRROR_AXIAL
        euler = euler * np.array([-1.0, 1.0, -1.0])
    return acc, gyro, euler


def low_pass(x):
    sos = signal.butter(ANTI_ALIAS_ORDER, ANTI_ALIAS_HZ, fs=SOURCE_RATE_HZ, output="sos")
    return signal.sosfilt(sos, x, axis=0)


def to_recording(walk, leg):
    """Rows of the recording CSV (COLUMNS) for one leg, and the detector's statistics."""
    t = walk["time_s"]
    H = heading_frame(walk)
    mirror = leg == "right"
    cols = []
    for seg in ("UppLeg", "LowLeg"):
        acc, gyro, euler = segment_channels(walk, seg, H, mirror)
        euler = np.unwrap(euler, axis=0)
        cols += [acc, gyro, euler]
    angles = joint_angles(walk)
    strikes = heel_strikes(t, foot_sagittal_rate(walk))
    if len(strikes) < 3:
        raise ConversionError(f"{leg} leg: only {len(strikes)} heel strikes found")
    stats = stride_statistics(t, strikes)
    stats.update(sign_checks(angles, strikes))
    channels = low_pass(np.concatenate(cols + [angles], 1))
    channels[:, 6:9] = wrap_pi(channels[:, 6:9])
    channels[:, 15:18] = wrap_pi(channels[:, 15:18])
    k0, k1, phase, cadence = truth_phase(t, strikes)
    keep = np.arange(k0, k1 + 1, DECIMATION)
    rows = np.concatenate([(t[keep] - t[k0])[:, None], channels[keep],
                           phase[keep - k0][:, None], cadence[keep - k0][:, None]], 1)
    return rows, stats, strikes


def wrap_pi(x):
    return np.mod(x + math.pi, 2 * math.pi) - math.pi


FORMATS = (["%.4f"] + ["%.4f", "%.4f", "%.4f", "%.5f", "%.5f", "%.5f", "%.5f", "%.5f", "%.5f"] * 2 +
           ["%.5f"] * 3 + ["%.5f", "%.4f"])


def write_recording(path, rows, comment):
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        for line in comment:
            f.write(f"# {line}\n")
        f.write(",".join(COLUMNS) + "\n")
        for r in rows:
            f.write(",".join(fmt % v for fmt, v in zip(FORMATS, r)) + "\n")


def convert_walk(walk_dir, name, out_dir):
    report = {}
    for leg in ("left", "right"):
        walk = calibrate_frames(read_walk(walk_dir, leg))
        rows, stats, _ = to_recording(walk, leg)
        comment = [
            f"TUM Aries Lab adaptive-oscillators, data/{name}, {leg} leg"
            + (" (mirrored into the left-leg convention)" if leg == "right" else ""),
            "source commit 313f01134ae60a9b135026a53d1995578c1aa38e, MIT licence (data/real/LICENSE)",
            "converted by tools/tum_walks.py (docs/real-data.md): 98.8 Hz -> causal 4th-order "
            "Butterworth 8 Hz -> every 5th sample (19.76 Hz)",
            "hip_rad, knee_rad, ankle_rad are IMU-DERIVED (relative orientation of adjacent segments), "
            "not motion capture",
            "phase_cycles: heel strikes from the foot IMU only, linear between strikes of this leg's "
            "foot, + 0.5 (bank convention); cadence_scale = stride rate / (60/62 Hz)",
            f"heel strikes {stats['heel_strikes']}, median stride {stats['median_stride_s']:.3f} s, "
            f"stride SD {1000 * stats['sd_stride_s']:.0f} ms",
        ]
        out = os.path.join(out_dir, f"{name}_{leg}.csv")
        write_recording(out, rows, comment)
        stats["samples"] = int(len(rows))
        stats["duration_s"] = float(rows[-1, 0])
        angles = np.degrees(rows[:, 19:22])
        stats["angle_p2_p98_deg"] = {
            j: [float(np.percentile(angles[:, i], 2)), float(np.percentile(angles[:, i], 98))]
            for i, j in enumerate(("hip", "knee", "ankle"))}
        report[f"{name}_{leg}"] = stats
    return report


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("src", help="folder with walk_*/ subfolders")
    ap.add_argument("out", help="output folder (created)")
    ap.add_argument("--walks", nargs="*", default=None, help="walk folders (default: all walk_*)")
    ap.add_argument("--report", default=None, help="write the detector statistics as JSON")
    args = ap.parse_args(argv)
    try:
        if not os.path.isdir(args.src):
            raise ConversionError(f"{args.src}: no such folder")
        walks = args.walks or sorted(d for d in os.listdir(args.src) if d.startswith("walk_"))
        if not walks:
            raise ConversionError(f"{args.src}: no walk_* folders")
        os.makedirs(args.out, exist_ok=True)
        report = {}
        for name in walks:
            report.update(convert_walk(os.path.join(args.src, name), name, args.out))
    except ConversionError as e:
        print(f"tum_walks.py: {e}", file=sys.stderr)
        return 1
    print("| recording | samples | heel strikes | median stride s | stride SD ms | outliers |")
    print("|---|---|---|---|---|---|")
    for k, s in report.items():
        print(f"| {k} | {s['samples']} | {s['heel_strikes']} | {s['median_stride_s']:.3f} | "
              f"{1000 * s['sd_stride_s']:.0f} | {s['outlier_strides']} |")
    if args.report:
        with open(args.report, "w", encoding="utf-8") as f:
            json.dump(report, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
