#include "phasesync_sim/human/gait_signal.hpp"

#include <algorithm>
#include <utility>

#include "phasesync/detail/csv_reader.hpp"
#include "phasesync/exoskeleton_model.hpp"

namespace phasesync_sim {

namespace {

using phasesync::detail::fail;
using phasesync::detail::located_error;

// Column of the thigh IMU's sagittal (y, left-pointing) gyro axis in the recording layout.
constexpr int kThighGyroY = 4;

// Thigh pitch = pelvis pitch + sign * hip (exoskeleton_model.hpp), so d(hip)/dt ~ sign * thigh
// pitch rate (the pelvis's own pitch rate is small while walking).
double hip_rate_sign() {
  return double(phasesync::joint_axis_sign(phasesync::index(phasesync::Joint::LeftHip)));
}

struct MinimalLayout {
  int angle = -1, rate = -1, truth = -1, heel = -1;
  std::string angle_name;
};

bool parse_minimal_header(const std::string& path, int line_number,
                          const std::vector<std::string_view>& fields, MinimalLayout& layout,
                          std::string* error) {
  if (fields.empty() || fields[0] != kGaitSignalTime) {
    // A header cut by another separator ("time_s;hip_rad") is one field; say which one it used.
    std::string hint;
    const std::string_view first = fields.empty() ? std::string_view() : fields[0];
    for (const char sep : {';', '\t', ' ', '|'}) {
      if (fields.size() == 1 && first.find(sep) != std::string_view::npos) {
        hint = std::string("; the separator is ',' but this header uses ") +
               (sep == '\t'  ? "tabs"
                : sep == ' ' ? "spaces"
                             : "'" + std::string(1, sep) + "'");
        break;
      }
    }
    return fail(error,
                located_error(path, line_number, kGaitSignalTime,
                              "missing header column: the first column must be time_s" + hint));
  }
  for (std::size_t c = 1; c < fields.size(); ++c) {
    const std::string_view f = fields[c];
    int* slot = nullptr;
    if (f == kGaitSignalHip || f == kGaitSignalThigh) {
      if (layout.angle >= 0) {
        return fail(error, located_error(path, line_number, std::string(f),
                                         "give one angle column, hip_rad or thigh_rad"));
      }
      layout.angle_name = std::string(f);
      slot = &layout.angle;
    } else if (f == kGaitSignalRate) {
      slot = &layout.rate;
    } else if (f == kGaitSignalTruth) {
      slot = &layout.truth;
    } else if (f == kGaitSignalHeelContact) {
      slot = &layout.heel;
    } else {
      return fail(error, located_error(path, line_number, std::string(f.substr(0, 40)),
                                       "unknown column (expected hip_rad or thigh_rad, "
                                       "thigh_gyro_radps, phase_cycles, heel_contact)"));
    }
    if (*slot >= 0) {
      return fail(error, located_error(path, line_number, std::string(f), "duplicate column"));
    }
    *slot = int(c);
  }
  if (layout.angle < 0) {
    return fail(error, located_error(path, line_number, kGaitSignalHip,
                                     "missing header column: hip_rad or thigh_rad"));
  }
  return true;
}

bool load_minimal(const std::string& path, phasesync::detail::CsvLineReader& reader,
                  const std::string& header, GaitSignal& out, std::string* error) {
  std::vector<std::string_view> fields;
  phasesync::detail::split_fields(header, fields);
  MinimalLayout layout;
  if (!parse_minimal_header(path, reader.line_number(), fields, layout, error)) return false;
  std::vector<std::string> names(fields.begin(), fields.end());

  GaitSignal sig;
  sig.path = path;
  sig.angle_name = layout.angle_name;
  sig.has_rate = layout.rate >= 0;
  sig.has_truth = layout.truth >= 0;
  sig.has_heel_contact = layout.heel >= 0;
  std::string line, previous_time;
  std::vector<double> values(names.size());
  while (phasesync::detail::next_content_line(reader, line)) {
    const int ln = reader.line_number();
    phasesync::detail::split_fields(line, fields);
    if (fields.size() != names.size()) {
      const std::string field = fields.size() < names.size() ? names[fields.size()] : "row";
      return fail(error,
                  located_error(path, ln, field,
                                std::string(fields.size() < names.size() ? "too few" : "too many") +
                                    " cells: " + std::to_string(fields.size()) + ", expected " +
                                    std::to_string(names.size())));
    }
    for (std::size_t c = 0; c < names.size(); ++c) {
      const auto s = phasesync::detail::parse_real(fields[c], values[c]);
      if (s != phasesync::detail::NumberStatus::Ok) {
        return fail(error, located_error(path, ln, names[c],
                                         phasesync::detail::number_error_reason(s, fields[c])));
      }
    }
    if (!sig.time_s.empty() && !(values[0] > sig.time_s.back())) {
      return fail(error, located_error(path, ln, kGaitSignalTime,
                                       "not strictly increasing (" + std::string(fields[0]) +
                                           " after " + previous_time + ")"));
    }
    if (sig.has_truth) {
      const double p = values[std::size_t(layout.truth)];
      if (!(p >= 0.0 && p < 1.0)) {
        return fail(error, located_error(path, ln, kGaitSignalTruth,
                                         "out of range [0, 1): '" +
                                             std::string(fields[std::size_t(layout.truth)]) + "'"));
      }
      sig.truth_phase_cycles.push_back(p);
    }
    if (sig.has_heel_contact) {
      // A contact is a row flag, so contacts are in the rows' (strictly increasing) time order.
      const double h = values[std::size_t(layout.heel)];
      if (h != 0.0 && h != 1.0) {
        return fail(error, located_error(path, ln, kGaitSignalHeelContact,
                                         "not 0 or 1: '" +
                                             std::string(fields[std::size_t(layout.heel)]) + "'"));
      }
      sig.heel_contact.push_back(h == 1.0 ? 1 : 0);
    }
    previous_time = std::string(fields[0].substr(0, 40));
    sig.time_s.push_back(values[0]);
    sig.angle_rad.push_back(values[std::size_t(layout.angle)]);
    if (sig.has_rate) sig.thigh_rate_radps.push_back(values[std::size_t(layout.rate)]);
  }
  if (sig.time_s.empty()) {
    return fail(error, located_error(path, reader.line_number(), kGaitSignalTime, "no data rows"));
  }
  out = std::move(sig);
  return true;
}

}  // namespace

GaitSignal gait_signal_from_recording(const phasesync::ImuRecording& rec) {
  GaitSignal sig;
  sig.path = rec.path;
  sig.time_s = rec.time_s;
  sig.angle_name = kGaitSignalHip;
  sig.has_rate = true;
  sig.has_truth = rec.has_truth;
  sig.has_imu = true;
  sig.imu = rec;
  const double sign = hip_rate_sign();
  for (std::size_t k = 0; k < rec.size(); ++k) {
    sig.angle_rad.push_back(rec.angles_rad[k][0]);
    sig.thigh_rate_radps.push_back(sign * rec.imu[k][kThighGyroY]);
    if (rec.has_truth) sig.truth_phase_cycles.push_back(rec.phase_cycles[k]);
  }
  return sig;
}

bool load_gait_signal(const std::string& path, GaitSignal& out, std::string* error) {
  phasesync::detail::CsvLineReader reader(path);
  // open_error() carries the system's reason ("cannot open file: No such file or directory").
  if (!reader.is_open()) return fail(error, located_error(path, 0, "file", reader.open_error()));
  std::string header;
  if (!phasesync::detail::next_content_line(reader, header)) {
    // Line 1 is where the header should have been.
    return fail(error, located_error(path, std::max(1, reader.line_number()), kGaitSignalTime,
                                     "empty file: no header row"));
  }
  if (header.rfind("time_s,thigh_acc_x", 0) == 0) {
    phasesync::ImuRecording rec;
    if (!phasesync::load_imu_recording(path, rec, error)) return false;
    out = gait_signal_from_recording(rec);
    return true;
  }
  return load_minimal(path, reader, header, out, error);
}

}  // namespace phasesync_sim
