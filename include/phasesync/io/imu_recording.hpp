// IMU recordings for the human gait kinematics reconstruction (Section IV): two IMUs (left thigh,
// left shank) with 18 channels, paired with the left hip, knee and ankle angle targets, and the
// CSV format of one recording (docs/imu-corpus.md). NOT real-time: loading allocates. Builds with
// -fno-exceptions -fno-rtti.
//
// One file is one recording: '#' comment lines, one header row, then one row per IMU sample in
// time order. Numbers are written in the shortest form that reads back to the identical double
// (std::to_chars), so save -> load is bit-exact. A malformed file gives false plus
// "<file>:<line>: field '<name>': <reason>", and the output recording is left unchanged.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "phasesync/io/detail/csv.hpp"

namespace phasesync {

inline constexpr int kImuChannels = 18;         // 2 IMUs x (acc 3, gyro 3, orientation 3)
inline constexpr int kReconstructedJoints = 3;  // left hip, knee, ankle

// One recording in double precision: row k is the IMU sample at time_s[k].
struct ImuRecording {
  std::string path;  // the file it was loaded from (set by the loader)
  std::vector<double> time_s;
  std::vector<std::array<double, kImuChannels>> imu;  // model input order, imu_channel_name()
  std::vector<std::array<double, kReconstructedJoints>> angles_rad;  // left hip, knee, ankle
  bool has_truth = false;  // phase_cycles and cadence_scale present (simulated recordings)
  std::vector<double> phase_cycles, cadence_scale;
  std::size_t size() const { return time_s.size(); }
};

namespace detail {

inline constexpr const char* kImuChannelNames[kImuChannels] = {
    "thigh_acc_x",  "thigh_acc_y",  "thigh_acc_z",  "thigh_gyro_x", "thigh_gyro_y", "thigh_gyro_z",
    "thigh_roll",   "thigh_pitch",  "thigh_yaw",    "shank_acc_x",  "shank_acc_y",  "shank_acc_z",
    "shank_gyro_x", "shank_gyro_y", "shank_gyro_z", "shank_roll",   "shank_pitch",  "shank_yaw"};
inline constexpr const char* kReconstructedJointNames[kReconstructedJoints] = {
    "hip_rad", "knee_rad", "ankle_rad"};
inline constexpr const char* kImuTruthNames[2] = {"phase_cycles", "cadence_scale"};

// Header columns: time_s, the 18 channels, the 3 angles, and the two truth columns if asked.
inline std::vector<std::string> imu_recording_columns(bool with_truth) {
  std::vector<std::string> cols = {"time_s"};
  for (const char* c : kImuChannelNames) cols.emplace_back(c);
  for (const char* c : kReconstructedJointNames) cols.emplace_back(c);
  if (with_truth) {
    for (const char* c : kImuTruthNames) cols.emplace_back(c);
  }
  return cols;
}

// The numbers of row k in column order (the writer's single source of the layout).
inline std::vector<double> imu_recording_row(const ImuRecording& rec, std::size_t k) {
  std::vector<double> row = {rec.time_s[k]};
  row.insert(row.end(), rec.imu[k].begin(), rec.imu[k].end());
  row.insert(row.end(), rec.angles_rad[k].begin(), rec.angles_rad[k].end());
  if (rec.has_truth) {
    row.push_back(rec.phase_cycles[k]);
    row.push_back(rec.cadence_scale[k]);
  }
  return row;
}

// Header row: the 22 required columns, optionally followed by exactly the two truth columns.
inline bool check_imu_header(const std::string& path, int line_number, const std::string& line,
                             bool& with_truth, std::string* error) {
  std::vector<std::string_view> fields;
  split_fields(line, fields);
  const std::vector<std::string> base = imu_recording_columns(false);
  with_truth = fields.size() > base.size();
  const std::vector<std::string> expected = imu_recording_columns(with_truth);
  for (std::size_t c = 0; c < fields.size() && c < expected.size(); ++c) {
    if (fields[c] != expected[c]) break;
    if (c + 1 == fields.size() && fields.size() < expected.size()) {
      return fail(error,
                  located_error(path, line_number, expected[c + 1],
                                "missing header column (" + std::to_string(fields.size()) +
                                    " columns, expected " + std::to_string(expected.size()) + ")"));
    }
  }
  return check_header(path, line_number, line, expected, error);
}

}  // namespace detail

// "thigh_acc_x" ... "shank_yaw" for channels 0..17, "invalid" otherwise.
inline const char* imu_channel_name(int channel) {
  return channel >= 0 && channel < kImuChannels ? detail::kImuChannelNames[channel] : "invalid";
}

// Loads one recording. On failure returns false, writes the located reason to *error (if given)
// and leaves `out` unchanged.
inline bool load_imu_recording(const std::string& path, ImuRecording& out, std::string* error) {
  using detail::fail;
  using detail::located_error;
  detail::CsvLineReader reader(path);
  if (!reader.is_open()) return fail(error, located_error(path, 0, "file", reader.open_error()));
  std::string line;
  if (!detail::next_content_line(reader, line)) {
    return fail(error,
                located_error(path, reader.line_number(), "time_s", "empty file: no header row"));
  }
  bool with_truth = false;
  if (!detail::check_imu_header(path, reader.line_number(), line, with_truth, error)) return false;
  const std::vector<std::string> cols = detail::imu_recording_columns(with_truth);

  ImuRecording rec;
  rec.path = path;
  rec.has_truth = with_truth;
  std::vector<std::string_view> fields;
  std::vector<double> values(cols.size());
  std::string previous_time_cell;
  while (detail::next_content_line(reader, line)) {
    const int ln = reader.line_number();
    detail::split_fields(line, fields);
    if (fields.size() < cols.size()) {
      return fail(error, located_error(path, ln, cols[fields.size()],
                                       "too few cells: " + std::to_string(fields.size()) +
                                           ", expected " + std::to_string(cols.size())));
    }
    if (fields.size() > cols.size()) {
      return fail(error, located_error(path, ln, "row",
                                       "too many cells: " + std::to_string(fields.size()) +
                                           ", expected " + std::to_string(cols.size())));
    }
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const detail::NumberStatus s = detail::parse_real(fields[c], values[c]);
      if (s != detail::NumberStatus::Ok) {
        const std::string cell(fields[c].substr(0, 40));
        return fail(error,
                    located_error(path, ln, cols[c],
                                  (s == detail::NumberStatus::NonFinite ? "not finite ('"
                                                                        : "not a number ('") +
                                      cell + "')"));
      }
    }
    if (!rec.time_s.empty() && !(values[0] > rec.time_s.back())) {
      return fail(error, located_error(path, ln, "time_s",
                                       "not strictly increasing (" + std::string(fields[0]) +
                                           " after " + previous_time_cell + ")"));
    }
    previous_time_cell = std::string(fields[0].substr(0, 40));
    rec.time_s.push_back(values[0]);
    std::array<double, kImuChannels> imu{};
    for (int c = 0; c < kImuChannels; ++c) imu[std::size_t(c)] = values[std::size_t(1 + c)];
    rec.imu.push_back(imu);
    std::array<double, kReconstructedJoints> angles{};
    for (int j = 0; j < kReconstructedJoints; ++j) {
      angles[std::size_t(j)] = values[std::size_t(1 + kImuChannels + j)];
    }
    rec.angles_rad.push_back(angles);
    if (with_truth) {
      rec.phase_cycles.push_back(values[cols.size() - 2]);
      rec.cadence_scale.push_back(values[cols.size() - 1]);
    }
  }
  if (rec.time_s.empty()) {
    return fail(error, located_error(path, reader.line_number(), "time_s", "no data rows"));
  }
  out = std::move(rec);
  return true;
}

// Saves `rec` with optional '#' comment lines (`comment` may hold several lines, each gets a
// "# " prefix) before the header. Refuses (false, nothing written) a recording the loader would
// reject: inconsistent sizes, a non-finite value or non-increasing time.
inline bool save_imu_recording(const std::string& path, const ImuRecording& rec,
                               const std::string& comment, std::string* error) {
  using detail::fail;
  const std::size_t n = rec.size();
  const bool truth_sizes_ok =
      !rec.has_truth || (rec.phase_cycles.size() == n && rec.cadence_scale.size() == n);
  if (n == 0 || rec.imu.size() != n || rec.angles_rad.size() != n || !truth_sizes_ok) {
    return fail(error, path + ": cannot save: empty recording or columns of different lengths");
  }
  std::string text;
  if (!comment.empty()) {
    std::size_t start = 0;
    while (start <= comment.size()) {
      const std::size_t end = std::min(comment.find('\n', start), comment.size());
      text += "# " + comment.substr(start, end - start) + "\n";
      start = end + 1;
    }
  }
  text += detail::join_columns(detail::imu_recording_columns(rec.has_truth)) + "\n";
  const std::vector<std::string> cols = detail::imu_recording_columns(rec.has_truth);
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0 && !(rec.time_s[k] > rec.time_s[k - 1])) {
      return fail(error, path + ": cannot save: time_s not strictly increasing at sample " +
                             std::to_string(k));
    }
    const std::vector<double> row = detail::imu_recording_row(rec, k);
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (!std::isfinite(row[c])) {
        return fail(error, path + ": cannot save: field '" + cols[c] + "' of sample " +
                               std::to_string(k) + " is not finite");
      }
      if (c > 0) text += ",";
      detail::append_number(text, row[c]);
    }
    text += "\n";
  }
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file.is_open()) return fail(error, path + ": cannot open file for writing");
  file << text;
  file.flush();
  if (!file) return fail(error, path + ": write failed");
  return true;
}

inline bool save_imu_recording(const std::string& path, const ImuRecording& rec,
                               std::string* error) {
  return save_imu_recording(path, rec, std::string(), error);
}

}  // namespace phasesync
