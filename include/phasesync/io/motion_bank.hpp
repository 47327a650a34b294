// CSV save and load of a motion bank (Section III library M), in the format of
// docs/motion-format.md. NOT real-time: allocates; builds with -fno-exceptions -fno-rtti.
//
// Numbers are written in the shortest form that reads back to the identical value (std::to_chars
// without precision, i.e. at most max_digits10 significant digits) and read with std::from_chars
// straight into S, so save -> load is bit-exact for float and double and independent of the C
// locale. A malformed file gives false plus "<file>:<line>: field '<name>': <reason>"; the bank is
// only written once the whole file has been read and checked.
#pragma once

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/io/detail/csv.hpp"
#include "phasesync/motion_bank.hpp"

namespace phasesync {

inline constexpr const char* kMotionBankMagic = "# phasesync motion bank v1";
// Tolerance on |‖q‖ - 1| of every stored quaternion: loose enough for hand-edited files at ~7
// significant digits, tight enough to catch a corrupted component.
inline constexpr double kMotionBankQuaternionNormTolerance = 1e-6;

namespace detail {

// The frame row's cells in column order; one definition serves the header, the writer and the
// reader, so they cannot disagree. fn(prefix, suffix, value&) names column prefix + "_" + suffix.
template <typename Frame, typename Fn>
void visit_frame_fields(Frame& f, Fn&& fn) {
  for (int j = 0; j < kNumJoints; ++j) fn("q", joint_name(j), f.joint_position_rad[j]);
  for (int j = 0; j < kNumJoints; ++j) fn("qd", joint_name(j), f.joint_velocity_radps[j]);
  auto quaternion = [&](const char* prefix, auto& q) {
    fn(prefix, "qw", q.w());
    fn(prefix, "qx", q.x());
    fn(prefix, "qy", q.y());
    fn(prefix, "qz", q.z());
  };
  quaternion("torso_orientation", f.torso_orientation);
  for (int b = 0; b < kNumBodies; ++b) {
    auto& s = f.bodies[std::size_t(b)];
    const char* name = body_name(b);
    const char* xyz[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) fn(name, std::string("p") + xyz[a], s.position_m[a]);
    quaternion(name, s.orientation);
    for (int a = 0; a < 3; ++a) fn(name, std::string("v") + xyz[a], s.linear_velocity_mps[a]);
    for (int a = 0; a < 3; ++a) fn(name, std::string("w") + xyz[a], s.angular_velocity_radps[a]);
  }
}

inline std::vector<std::string> motion_frame_columns() {
  std::vector<std::string> cols = {"variant", "frame"};
  MotionFrame<double> dummy;
  visit_frame_fields(dummy, [&](std::string_view prefix, std::string_view suffix, double&) {
    cols.push_back(std::string(prefix) + "_" + std::string(suffix));
  });
  return cols;
}

inline const std::vector<std::string>& motion_variant_columns() {
  static const std::vector<std::string> cols = {"index",      "id",          "scale_hip",
                                                "scale_knee", "scale_ankle", "stride_length_m"};
  return cols;
}

}  // namespace detail

template <typename S>
bool save_motion_bank_csv(const std::string& path, const MotionBankView<S>& bank,
                          std::string* error) {
  const Validation v = bank.validate();
  if (!v) return detail::fail(error, path + ": cannot save: " + v.message);
  std::string text = std::string(kMotionBankMagic) + "\n";
  text +=
      "# frames per cycle, frame rate and variant count; then the variant table and one row\n"
      "# per (variant, frame). Units: m, rad, m/s, rad/s; velocities at cadence scale 1.\n";
  text += "frames_per_cycle=" + std::to_string(bank.frames_per_cycle()) + "\n";
  text += "frame_rate_hz=";
  detail::append_number(text, bank.frame_rate_hz());
  text += "\nnum_variants=" + std::to_string(bank.num_variants()) + "\n[variants]\n";
  text += detail::join_columns(detail::motion_variant_columns()) + "\n";
  for (int i = 0; i < bank.num_variants(); ++i) {
    const MotionVariantInfo<S>& info = bank.variant(i);
    text += std::to_string(i) + "," + std::to_string(info.id);
    for (const S x : {info.scales.hip, info.scales.knee, info.scales.ankle, info.stride_length_m}) {
      text += ",";
      detail::append_number(text, x);
    }
    text += "\n";
  }
  text += "[frames]\n" + detail::join_columns(detail::motion_frame_columns()) + "\n";
  for (int vi = 0; vi < bank.num_variants(); ++vi) {
    for (int i = 0; i < bank.frames_per_cycle(); ++i) {
      text += std::to_string(vi) + "," + std::to_string(i);
      detail::visit_frame_fields(bank.frame(vi, i),
                                 [&](std::string_view, std::string_view, const S& x) {
                                   text += ",";
                                   detail::append_number(text, x);
                                 });
      text += "\n";
    }
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out.is_open()) return detail::fail(error, path + ": cannot open file for writing");
  out << text;
  out.flush();
  if (!out) return detail::fail(error, path + ": write failed");
  return true;
}

namespace detail {

// The metadata block between the magic line and "[variants]".
template <typename S>
struct MotionBankMetadata {
  long frames_per_cycle = -1;
  long num_variants = -1;
  S frame_rate_hz = S(-1);  // parsed straight into S: bit-exact round trip
  int variants_line = 0;    // the "[variants]" line: where missing metadata is reported
};

// Where the loader stands in a bank file: the reader, the current line and its cells, and where
// errors go. Every stage of load_motion_bank_csv reads through one cursor.
template <typename S>
struct MotionBankCursor {
  const std::string& path;
  CsvLineReader& reader;
  std::string* error;
  std::string line;
  std::vector<std::string_view> fields;

  // Reads one data row of `cols.size()` cells; checks the column count and the leading index
  // cells against their expected values (rows must come in order).
  bool read_row(const std::vector<std::string>& cols, const char* what, const long* expected_index,
                int index_cells) {
    if (!next_content_line(reader, line)) {
      return fail(error, located_error(path, reader.line_number(), cols[0],
                                       std::string("file ends early: missing ") + what + " rows"));
    }
    split_fields(line, fields);
    if (fields.size() != cols.size()) {
      return fail(error, located_error(path, reader.line_number(), what,
                                       "wrong column count: " + std::to_string(fields.size()) +
                                           " cells, expected " + std::to_string(cols.size())));
    }
    for (int c = 0; c < index_cells; ++c) {
      long idx = 0;
      if (!parse_int(fields[std::size_t(c)], idx) || idx != expected_index[c]) {
        return fail(
            error,
            located_error(path, reader.line_number(), cols[std::size_t(c)],
                          "index out of order: expected " + std::to_string(expected_index[c]) +
                              ", got '" + std::string(fields[std::size_t(c)].substr(0, 20)) + "'"));
      }
    }
    return true;
  }

  // Cell c of the current row as a finite number.
  bool read_number(const std::vector<std::string>& cols, std::size_t c, S& value) {
    const NumberStatus s = parse_real(fields[c], value);
    if (s == NumberStatus::Ok) return true;
    return fail(error, located_error(path, reader.line_number(), cols[c],
                                     number_error_reason(s, fields[c])));
  }

  // The next content line must be the header `cols`; `field` names it when the file ends first.
  bool read_header(const std::vector<std::string>& cols, std::string_view field,
                   const char* missing) {
    if (!next_content_line(reader, line)) {
      return fail(error, located_error(path, reader.line_number(), field, missing));
    }
    return check_header(path, reader.line_number(), line, cols, error);
  }
};

// One "key=value" metadata line (line ln) into meta: the key is known, given once, and in range.
template <int MaxVariants, int MaxFrames, typename S>
bool parse_motion_bank_metadata_entry(MotionBankCursor<S>& cur, int ln, std::string_view key,
                                      std::string_view value, MotionBankMetadata<S>& meta) {
  const std::string& path = cur.path;
  std::string* error = cur.error;
  if (key == "frames_per_cycle" || key == "num_variants") {
    long& target = key == "frames_per_cycle" ? meta.frames_per_cycle : meta.num_variants;
    const long capacity = key == "frames_per_cycle" ? MaxFrames : MaxVariants;
    const long minimum = key == "frames_per_cycle" ? 3 : 1;
    if (target != -1) return fail(error, located_error(path, ln, key, "given twice"));
    if (!parse_int(value, target)) {
      return fail(error,
                  located_error(path, ln, key, "not an integer: '" + std::string(value) + "'"));
    }
    if (target < minimum) {
      return fail(error,
                  located_error(path, ln, key, "must be at least " + std::to_string(minimum)));
    }
    if (target > capacity) {
      return fail(error, located_error(path, ln, key,
                                       "capacity exceeded: " + std::string(value) +
                                           " > bank capacity " + std::to_string(capacity)));
    }
  } else if (key == "frame_rate_hz") {
    if (meta.frame_rate_hz != S(-1)) {
      return fail(error, located_error(path, ln, key, "given twice"));
    }
    const NumberStatus s = parse_real(value, meta.frame_rate_hz);
    if (s != NumberStatus::Ok) {
      return fail(error, located_error(path, ln, key, number_error_reason(s, value)));
    }
    if (!(meta.frame_rate_hz > S(0))) {
      return fail(error, located_error(path, ln, key, "must be > 0"));
    }
  } else {
    return fail(error, located_error(path, ln, key, "unknown metadata key"));
  }
  return true;
}

// Stage 1: the magic line (also the version), then metadata up to "[variants]"; all three keys
// must be present.
template <int MaxVariants, int MaxFrames, typename S>
bool read_motion_bank_metadata(MotionBankCursor<S>& cur, MotionBankMetadata<S>& meta) {
  const std::string& path = cur.path;
  std::string* error = cur.error;
  if (!cur.reader.next(cur.line) || trim(cur.line) != kMotionBankMagic) {
    return fail(error, located_error(path, 1, "magic",
                                     std::string("first line must be '") + kMotionBankMagic + "'"));
  }
  for (;;) {
    if (!next_content_line(cur.reader, cur.line)) {
      return fail(error, located_error(path, cur.reader.line_number(), "[variants]",
                                       "file ends before the variant table"));
    }
    const std::string_view t = trim(cur.line);
    const int ln = cur.reader.line_number();
    if (t == "[variants]") break;
    const std::size_t eq = t.find('=');
    if (eq == std::string_view::npos) {
      return fail(error, located_error(path, ln, t.substr(0, 40), "expected key=value metadata"));
    }
    if (!parse_motion_bank_metadata_entry<MaxVariants, MaxFrames>(cur, ln, trim(t.substr(0, eq)),
                                                                  trim(t.substr(eq + 1)), meta)) {
      return false;
    }
  }
  meta.variants_line = cur.reader.line_number();
  if (meta.frames_per_cycle < 0) {
    return fail(error,
                located_error(path, meta.variants_line, "frames_per_cycle", "missing metadata"));
  }
  if (meta.frame_rate_hz < S(0)) {
    return fail(error,
                located_error(path, meta.variants_line, "frame_rate_hz", "missing metadata"));
  }
  if (meta.num_variants < 0) {
    return fail(error, located_error(path, meta.variants_line, "num_variants", "missing metadata"));
  }
  return true;
}

// Stage 2: the variant table's header and its nv rows, in index order; scales must be > 0.
template <typename S>
bool read_motion_bank_variants(MotionBankCursor<S>& cur, int nv,
                               std::vector<MotionVariantInfo<S>>& infos) {
  const std::vector<std::string>& vcols = motion_variant_columns();
  if (!cur.read_header(vcols, "index", "missing variant header")) return false;
  infos.assign(static_cast<std::size_t>(nv), MotionVariantInfo<S>{});
  for (int v = 0; v < nv; ++v) {
    const long expected[1] = {v};
    if (!cur.read_row(vcols, "variant", expected, 1)) return false;
    MotionVariantInfo<S>& info = infos[std::size_t(v)];
    long id = 0;
    if (!parse_int(cur.fields[1], id) || id < 0 || id > 1000000) {
      return fail(cur.error, located_error(cur.path, cur.reader.line_number(), "id",
                                           "not a non-negative integer: '" +
                                               std::string(cur.fields[1].substr(0, 20)) + "'"));
    }
    info.id = int(id);
    S* targets[4] = {&info.scales.hip, &info.scales.knee, &info.scales.ankle,
                     &info.stride_length_m};
    for (std::size_t c = 2; c < 6; ++c) {
      if (!cur.read_number(vcols, c, *targets[c - 2])) return false;
      if (c < 5 && !(*targets[c - 2] > S(0))) {
        return fail(cur.error, located_error(cur.path, cur.reader.line_number(), vcols[c],
                                             "scale must be > 0"));
      }
    }
  }
  return true;
}

// The frame's quaternion columns (R* and each body's orientation) must be unit within
// kMotionBankQuaternionNormTolerance.
template <typename S>
bool check_motion_frame_quaternions(MotionBankCursor<S>& cur, const MotionFrame<S>& f) {
  const auto check_unit = [&](const Quat<S>& q, const std::string& field) {
    const double norm = std::sqrt(double(q.w()) * double(q.w()) + double(q.x()) * double(q.x()) +
                                  double(q.y()) * double(q.y()) + double(q.z()) * double(q.z()));
    if (std::fabs(norm - 1.0) <= kMotionBankQuaternionNormTolerance) return true;
    return fail(cur.error,
                located_error(cur.path, cur.reader.line_number(), field,
                              "non-unit quaternion (norm " + std::to_string(norm) + ")"));
  };
  if (!check_unit(f.torso_orientation, "torso_orientation_qw")) return false;
  for (int b = 0; b < kNumBodies; ++b) {
    if (!check_unit(f.bodies[std::size_t(b)].orientation, std::string(body_name(b)) + "_qw")) {
      return false;
    }
  }
  return true;
}

// Stage 3: "[frames]", the frame header and nv x n rows in (variant, frame) order, then nothing.
template <typename S>
bool read_motion_bank_frames(MotionBankCursor<S>& cur, int nv, int n,
                             std::vector<MotionFrame<S>>& frames) {
  if (!next_content_line(cur.reader, cur.line) || trim(cur.line) != "[frames]") {
    return fail(cur.error, located_error(cur.path, cur.reader.line_number(), "[frames]",
                                         "expected the [frames] section after " +
                                             std::to_string(nv) + " variant rows"));
  }
  const std::vector<std::string> fcols = motion_frame_columns();
  if (!cur.read_header(fcols, "variant", "missing frame header")) return false;
  frames.assign(static_cast<std::size_t>(nv) * static_cast<std::size_t>(n), MotionFrame<S>{});
  for (int v = 0; v < nv; ++v) {
    for (int i = 0; i < n; ++i) {
      const long expected[2] = {v, i};
      if (!cur.read_row(fcols, "frame", expected, 2)) return false;
      MotionFrame<S>& f = frames[std::size_t(v) * std::size_t(n) + std::size_t(i)];
      std::size_t c = 2;
      bool ok = true;
      visit_frame_fields(f, [&](std::string_view, std::string_view, S& x) {
        ok = ok && cur.read_number(fcols, c, x);
        ++c;
      });
      if (!ok || !check_motion_frame_quaternions(cur, f)) return false;
    }
  }
  if (next_content_line(cur.reader, cur.line)) {
    return fail(cur.error, located_error(cur.path, cur.reader.line_number(), "frame",
                                         "unexpected row after the last frame (num_variants x "
                                         "frames_per_cycle rows expected)"));
  }
  return true;
}

}  // namespace detail

// Reads in three checked stages (metadata, variant table, frame rows) into temporaries and
// writes the bank only once the whole file has passed.
template <typename S, int MaxVariants, int MaxFrames>
bool load_motion_bank_csv(const std::string& path, MotionBank<S, MaxVariants, MaxFrames>& bank,
                          std::string* error) {
  using detail::fail;
  using detail::located_error;
  detail::CsvLineReader reader(path);
  if (!reader.is_open()) return fail(error, located_error(path, 0, "file", reader.open_error()));
  detail::MotionBankCursor<S> cur{path, reader, error, {}, {}};
  detail::MotionBankMetadata<S> meta;
  if (!detail::read_motion_bank_metadata<MaxVariants, MaxFrames>(cur, meta)) return false;
  const int n = int(meta.frames_per_cycle), nv = int(meta.num_variants);
  std::vector<MotionVariantInfo<S>> infos;
  if (!detail::read_motion_bank_variants(cur, nv, infos)) return false;
  std::vector<MotionFrame<S>> frames;
  if (!detail::read_motion_bank_frames(cur, nv, n, frames)) return false;
  // Commit.
  if (is_error(bank.reset(n, meta.frame_rate_hz))) {
    return fail(error,
                located_error(path, meta.variants_line, "frame_rate_hz", "rejected by the bank"));
  }
  for (int v = 0; v < nv; ++v) {
    bank.add_variant(infos[std::size_t(v)], &frames[std::size_t(v) * std::size_t(n)]);
  }
  return true;
}

}  // namespace phasesync
