// The source gait cycle of the motion family (Section V): one nominal human walking cycle
// (data/nominal_gait_fukuchi2018.csv, Fukuchi et al. 2018, CC BY 4.0), turned into the
// exoskeleton's six joint angles at the bank's frame count (62 frames per cycle, Section VI-A).
//
// The loader (this header) is NOT real-time: loading allocates. The loaded form, SourceGait, is in
// phasesync/source_gait.hpp, which the motion family reads without pulling in the CSV reader.
// Builds with -fno-exceptions -fno-rtti; errors are returned as false plus a message naming file,
// line, field and reason. Treatment of the data (each choice is argued in docs/motion-family.md):
//  1. Periodicity: the 0 % and 100 % rows are the same instant (heel strike); they are averaged
//     into one sample, leaving M = rows - 1 periodic samples.
//  2. Resampling: periodic Catmull-Rom (C1 cubic Hermite with central-difference tangents) on the
//     M uniform samples, evaluated at phase i / N for the N bank frames.
//  3. Bilateral symmetry: one curve per joint group, the average of the right and the left curve
//     (each is normalised to its own heel strike in the file). Bank phase 0 is right heel strike:
//     right joint = curve(phi), left joint = curve(phi - 0.5).
//  4. Pelvic tilt: the source hip angle is thigh relative to an anteriorly tilted pelvis; the
//     exoskeleton's torso reference is upright (pitch 0) and rigid with the pelvis, so
//     exo hip = source hip - source_pelvic_tilt_deg (knee and ankle are relative angles between
//     adjacent segments and need no correction).
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "phasesync/circular_phase.hpp"
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/io/detail/csv.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/source_gait.hpp"

namespace phasesync {

// The six mean-angle columns the loader needs, in file-column naming; everything else (the _sd
// columns) is ignored.
inline constexpr const char* kSourceGaitColumns[7] = {"percent_cycle", "hip_r_mean", "knee_r_mean",
                                                      "ankle_r_mean",  "hip_l_mean", "knee_l_mean",
                                                      "ankle_l_mean"};

// The parsed file, in degrees, before any treatment. Column c of mean_deg follows
// kSourceGaitColumns[c + 1].
struct SourceGaitTable {
  std::vector<double> percent_cycle;
  std::array<std::vector<double>, 6> mean_deg{};
  int rows() const { return static_cast<int>(percent_cycle.size()); }
};

namespace detail {

// Periodic Catmull-Rom on M uniform samples y[k] at phase k / M: C1, passes through the samples,
// and needs no end conditions because the cycle has no ends.
inline double periodic_catmull_rom(const std::vector<double>& y, double phase_cycles) {
  const int m = static_cast<int>(y.size());
  const double t = wrap_unit_cycles(phase_cycles) * m;
  int k = static_cast<int>(std::floor(t));
  const double u = t - k;
  k = k % m;
  const auto at = [&](int i) { return y[static_cast<std::size_t>(((i % m) + m) % m)]; };
  const double p0 = at(k - 1), p1 = at(k), p2 = at(k + 1), p3 = at(k + 2);
  const double m1 = 0.5 * (p2 - p0), m2 = 0.5 * (p3 - p1);
  const double u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * p1 + (u3 - 2 * u2 + u) * m1 + (-2 * u3 + 3 * u2) * p2 +
         (u3 - u2) * m2;
}

}  // namespace detail

// Parses the file format of data/nominal_gait_fukuchi2018.csv: '#' comment lines, one header row
// naming the columns, then one row per percent of the cycle. Checks everything the treatment
// relies on: required columns, equal column counts, finite numbers, strictly increasing percent
// on the uniform 0..100 grid, and the row count.
inline bool parse_source_gait_csv(const std::string& path, SourceGaitTable& table,
                                  std::string* error, int expected_rows = 101) {
  using detail::fail;
  using detail::located_error;
  detail::CsvLineReader reader(path);
  if (!reader.is_open()) return fail(error, located_error(path, 0, "file", reader.open_error()));
  if (expected_rows < 4) {
    return fail(error, located_error(path, 0, "rows", "expected row count must be at least 4"));
  }
  SourceGaitTable t;
  std::array<int, 7> column_of{};
  std::vector<std::string> header;
  std::vector<std::string_view> fields;
  std::string line;
  while (reader.next(line)) {
    if (detail::is_blank(line) || detail::trim(line).front() == '#') continue;
    const int ln = reader.line_number();
    detail::split_fields(line, fields);
    if (header.empty()) {
      for (const std::string_view f : fields) header.emplace_back(f);
      for (int c = 0; c < 7; ++c) {
        column_of[static_cast<std::size_t>(c)] = -1;
        for (std::size_t h = 0; h < header.size(); ++h) {
          if (header[h] == kSourceGaitColumns[c]) column_of[static_cast<std::size_t>(c)] = int(h);
        }
        if (column_of[static_cast<std::size_t>(c)] < 0) {
          return fail(error, located_error(path, ln, kSourceGaitColumns[c],
                                           "required column missing from the header row"));
        }
      }
      continue;
    }
    if (fields.size() != header.size()) {
      return fail(error, located_error(path, ln, "row",
                                       "wrong column count: " + std::to_string(fields.size()) +
                                           " cells, header has " + std::to_string(header.size())));
    }
    if (t.rows() >= expected_rows) {
      return fail(error, located_error(path, ln, "row",
                                       "wrong row count: more than the expected " +
                                           std::to_string(expected_rows) + " data rows"));
    }
    std::array<double, 7> v{};
    for (int c = 0; c < 7; ++c) {
      const std::string_view cell = fields[static_cast<std::size_t>(column_of[std::size_t(c)])];
      const detail::NumberStatus s = detail::parse_double(cell, v[std::size_t(c)]);
      if (s != detail::NumberStatus::Ok) {
        return fail(error, located_error(path, ln, kSourceGaitColumns[c],
                                         detail::number_error_reason(s, cell)));
      }
    }
    const int row = t.rows();
    if (row > 0 && !(v[0] > t.percent_cycle.back())) {
      return fail(error, located_error(path, ln, "percent_cycle",
                                       "non-monotonic: must increase strictly from row to row"));
    }
    const double expected_percent = 100.0 * row / (expected_rows - 1);
    if (std::fabs(v[0] - expected_percent) > 1e-6) {
      return fail(error, located_error(
                             path, ln, "percent_cycle",
                             "off the uniform grid: expected " + std::to_string(expected_percent)));
    }
    t.percent_cycle.push_back(v[0]);
    for (int c = 0; c < 6; ++c) t.mean_deg[std::size_t(c)].push_back(v[std::size_t(c + 1)]);
  }
  if (header.empty()) {
    return fail(error, located_error(path, reader.line_number(), "header",
                                     "no header row found (file empty or only comments)"));
  }
  if (t.rows() != expected_rows) {
    return fail(error, located_error(path, reader.line_number(), "row",
                                     "wrong row count: " + std::to_string(t.rows()) +
                                         " data rows, expected " + std::to_string(expected_rows)));
  }
  table = std::move(t);
  return true;
}

// Applies the treatment described at the top of this header to a parsed table.
template <typename S, int MaxFrames>
bool make_source_gait(const SourceGaitTable& table, const NominalGaitConfig& config,
                      SourceGait<S, MaxFrames>& out, std::string* error) {
  if (config.frames_per_cycle < 3 || config.frames_per_cycle > MaxFrames) {
    return detail::fail(error, "frames_per_cycle must be in [3, " + std::to_string(MaxFrames) +
                                   "], got " + std::to_string(config.frames_per_cycle));
  }
  if (table.rows() < 4 || !std::isfinite(config.source_pelvic_tilt_deg)) {
    return detail::fail(error, "source table needs at least 4 rows and a finite pelvic tilt");
  }
  const int m = table.rows() - 1;  // periodic samples once 0 % and 100 % are merged
  const double deg2rad = kPi<double> / 180.0;
  // Symmetric curve per group g (0 hip, 1 knee, 2 ankle): mean of right (column g) and left
  // (column g + 3), each on its own heel-strike-normalised cycle.
  std::array<std::vector<double>, 3> curve_rad;
  for (int g = 0; g < 3; ++g) {
    const std::vector<double>& r = table.mean_deg[std::size_t(g)];
    const std::vector<double>& l = table.mean_deg[std::size_t(g + 3)];
    std::vector<double>& c = curve_rad[std::size_t(g)];
    c.resize(std::size_t(m));
    for (int k = 0; k < m; ++k) {
      const std::size_t kk = std::size_t(k);
      double deg = 0.5 * (r[kk] + l[kk]);
      if (k == 0) deg = 0.25 * (r[0] + r[std::size_t(m)] + l[0] + l[std::size_t(m)]);
      if (g == 0) deg -= config.source_pelvic_tilt_deg;
      c[kk] = deg * deg2rad;
    }
  }
  out.frames_per_cycle = config.frames_per_cycle;
  out.source_pelvic_tilt_deg = config.source_pelvic_tilt_deg;
  const int n = config.frames_per_cycle;
  for (int i = 0; i < n; ++i) {
    const double phase = static_cast<double>(i) / n;
    JointVector<S>& q = out.joint_position_rad[std::size_t(i)];
    for (int g = 0; g < 3; ++g) {
      const std::vector<double>& c = curve_rad[std::size_t(g)];
      const JointGroup group = static_cast<JointGroup>(g);
      q[joint_index(group, Side::Right)] = static_cast<S>(detail::periodic_catmull_rom(c, phase));
      q[joint_index(group, Side::Left)] =
          static_cast<S>(detail::periodic_catmull_rom(c, phase - 0.5));
    }
  }
  return true;
}

// parse_source_gait_csv + make_source_gait. On failure `out` is left unchanged.
template <typename S, int MaxFrames>
bool load_nominal_gait_csv(const std::string& path, SourceGait<S, MaxFrames>& out,
                           std::string* error, const NominalGaitConfig& config = {}) {
  SourceGaitTable table;
  if (!parse_source_gait_csv(path, table, error, config.source_rows)) return false;
  SourceGait<S, MaxFrames> gait;
  if (!make_source_gait(table, config, gait, error)) {
    if (error != nullptr) *error = path + ": " + *error;
    return false;
  }
  out = gait;
  return true;
}

}  // namespace phasesync
