// File helpers for loader tests: read a text file, edit its lines or bytes, and write the result
// into a per-process temporary directory, so malformed-input cases are generated from the real
// data files instead of being hand-maintained fixtures.
#pragma once

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace phasesync_test {

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string cur;
  for (const char c : text) {
    if (c == sep) {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

inline std::string join(const std::vector<std::string>& parts, char sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) out += sep;
    out += parts[i];
  }
  return out;
}

// Lines without terminators; a final newline does not produce an empty last line.
inline std::vector<std::string> read_lines(const std::string& path) {
  std::string text = read_text(path);
  if (!text.empty() && text.back() == '\n') text.pop_back();
  return split(text, '\n');
}

// Copy of `lines` with cell `col` (comma-separated) of line `index` replaced by `text`.
inline std::vector<std::string> with_cell(const std::vector<std::string>& lines, int index,
                                          std::size_t col, const std::string& text) {
  std::vector<std::string> out = lines;
  std::vector<std::string> cells = split(out[std::size_t(index)], ',');
  cells[col] = text;
  out[std::size_t(index)] = join(cells, ',');
  return out;
}

inline int first_line_starting_with(const std::vector<std::string>& lines,
                                    const std::string& prefix) {
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].compare(0, prefix.size(), prefix) == 0) return static_cast<int>(i);
  }
  return -1;
}

inline std::string temp_dir() {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("phasesync_tests_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir.string();
}

// Writes `content` (bytes as given) to <temp_dir>/<name> and returns the path.
inline std::string write_temp_file(const std::string& name, const std::string& content) {
  const std::string path = temp_dir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  return path;
}

}  // namespace phasesync_test
