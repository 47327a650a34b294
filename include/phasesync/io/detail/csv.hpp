// Small, strict CSV reading and writing helpers shared by the file loaders (io/source_gait.hpp,
// io/motion_bank.hpp, io/imu_recording.hpp). Not real-time: they allocate. They build with
// -fno-exceptions -fno-rtti: numbers go through std::from_chars (locale-independent, no exceptions,
// rejects trailing junk), and every failure is reported as "<file>:<line>: field '<name>':
// <reason>" so a user can go straight to the offending cell.
//
// Bounds on untrusted files: the path must be a regular file of at most kCsvMaxFileBytes (checked
// before the first read, so a directory, FIFO or device is refused with its own message instead of
// reading as an empty file or blocking), which bounds every line, the line count and what a loader
// keeps (each loader stores a small multiple of the text it reads: at most ~10 x the file size).
#pragma once

#include <charconv>
#include <cmath>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "phasesync/io/detail/input_file.hpp"

namespace phasesync {
// Largest CSV file a loader reads (a 24-column IMU recording at 100 Hz: ~2 h). 64 MiB.
inline constexpr std::uint64_t kCsvMaxFileBytes = std::uint64_t(64) << 20;
}  // namespace phasesync

namespace phasesync::detail {

// Reads a text file line by line and keeps the 1-based line number for error messages.
class CsvLineReader {
 public:
  explicit CsvLineReader(const std::string& path, std::uint64_t max_bytes = kCsvMaxFileBytes)
      : path_(path) {
    std::uint64_t size = 0;
    if (check_input_file(path, max_bytes, size, open_error_)) in_.open(path, std::ios::binary);
    if (open_error_.empty() && !in_.is_open()) open_error_ = "cannot open file";
  }
  bool is_open() const { return in_.is_open(); }
  // Why the file could not be opened ("cannot open file: ...", "is a directory, expected a file",
  // "file is N bytes, more than the limit of M"); empty when it is open.
  const std::string& open_error() const { return open_error_; }
  const std::string& path() const { return path_; }
  int line_number() const { return line_number_; }

  // Next line without its terminator ('\n' or "\r\n"); false at end of file.
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }

 private:
  std::string path_;
  std::ifstream in_;
  std::string open_error_;
  int line_number_ = 0;
};

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

inline bool is_blank(std::string_view s) {
  return trim(s).empty();
}

// Most cells split_fields() returns; the rest of a longer line stays in the last cell, so a line
// of a million commas costs one small vector (every format has far fewer columns, so the row is
// then refused for its column count).
inline constexpr std::size_t kCsvMaxFields = 4096;

// Splits on ',' (no quoting: none of the project's formats has text cells that need it).
inline void split_fields(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos || fields.size() + 1 >= kCsvMaxFields) {
      fields.push_back(trim(line.substr(start)));
      return;
    }
    fields.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

enum class NumberStatus { Ok, NotANumber, NonFinite };

// Whole-cell parse straight into T (float or double, so a float written in its shortest
// round-trip form reads back bit-exact): "1.5x", "", "1e999" (out of range) are all rejected.
template <typename T>
NumberStatus parse_real(std::string_view cell, T& value) {
  cell = trim(cell);
  if (!cell.empty() && cell.front() == '+') cell.remove_prefix(1);  // from_chars refuses '+'
  if (cell.empty()) return NumberStatus::NotANumber;
  const char* end = cell.data() + cell.size();
  const std::from_chars_result r = std::from_chars(cell.data(), end, value);
  if (r.ec == std::errc::result_out_of_range) return NumberStatus::NonFinite;
  if (r.ec != std::errc() || r.ptr != end) return NumberStatus::NotANumber;
  return std::isfinite(value) ? NumberStatus::Ok : NumberStatus::NonFinite;
}

inline NumberStatus parse_double(std::string_view cell, double& value) {
  return parse_real(cell, value);
}

inline bool parse_int(std::string_view cell, long& value) {
  cell = trim(cell);
  if (cell.empty()) return false;
  const char* end = cell.data() + cell.size();
  const std::from_chars_result r = std::from_chars(cell.data(), end, value);
  return r.ec == std::errc() && r.ptr == end;
}

// "<file>:<line>: field '<field>': <reason>" (line 0 = the file as a whole).
inline std::string located_error(const std::string& path, int line, std::string_view field,
                                 std::string_view reason) {
  std::string msg = path;
  if (line > 0) msg += ":" + std::to_string(line);
  msg += ": field '";
  msg += field;
  msg += "': ";
  msg += reason;
  return msg;
}

inline std::string number_error_reason(NumberStatus s, std::string_view cell) {
  std::string reason =
      s == NumberStatus::NonFinite ? "value is NaN, Inf or out of range: '" : "not a number: '";
  reason += cell.substr(0, 40);
  reason += "'";
  return reason;
}

// Writes an error message if the caller asked for one; always returns false so loaders can
// `return fail(...)`.
inline bool fail(std::string* error, std::string message) {
  if (error != nullptr) *error = one_line(std::move(message));
  return false;
}

// Shortest form that reads back to the identical value (std::to_chars without precision), so
// save -> load is bit-exact and independent of the C locale.
template <typename T>
void append_number(std::string& out, T value) {
  char buf[64];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, r.ptr);
}

inline std::string join_columns(const std::vector<std::string>& cols) {
  std::string line;
  for (std::size_t c = 0; c < cols.size(); ++c) line += (c ? "," : "") + cols[c];
  return line;
}

// Header row check: the exact column names, in order.
inline bool check_header(const std::string& path, int line_number, const std::string& line,
                         const std::vector<std::string>& expected, std::string* error) {
  std::vector<std::string_view> fields;
  split_fields(line, fields);
  for (std::size_t c = 0; c < expected.size() || c < fields.size(); ++c) {
    if (c >= expected.size()) {
      return fail(error, located_error(path, line_number, fields[c], "unexpected extra column"));
    }
    if (c >= fields.size() || fields[c] != expected[c]) {
      return fail(
          error,
          located_error(path, line_number, expected[c],
                        "header column " + std::to_string(c + 1) + " should be '" + expected[c] +
                            "', got '" + (c < fields.size() ? std::string(fields[c]) : "") + "'"));
    }
  }
  return true;
}

// Next line that is neither blank nor a '#' comment; false at end of file.
inline bool next_content_line(CsvLineReader& reader, std::string& line) {
  while (reader.next(line)) {
    const std::string_view t = trim(line);
    if (!t.empty() && t.front() != '#') return true;
  }
  return false;
}

}  // namespace phasesync::detail
