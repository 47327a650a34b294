// The check every file loader runs before it reads an untrusted path: the path names an existing
// regular file (not a directory, FIFO or device, whose "size" would be meaningless or whose read
// could block forever), its size is known and at most the loader's limit, and it can be opened.
// Not real-time. Builds with -fno-exceptions -fno-rtti (std::filesystem's error_code overloads).
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace phasesync::detail {

// A loader's message stays one line whatever the file holds: control characters taken from it (a
// tensor name with an escaped "\n", a '\r' inside a CSV cell) are written as \xNN.
inline std::string one_line(std::string message) {
  std::string out;
  out.reserve(message.size());
  static const char* hex = "0123456789abcdef";
  for (const char c : message) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  return out;
}

// True when `path` is a readable regular file of at most `max_bytes`; then `size` holds its length.
// Otherwise `reason` is one short clause for "<file>: <reason>" ("is a directory, expected a
// file", "cannot open file: No such file or directory", "file is N bytes, more than the limit
// of M").
inline bool check_input_file(const std::string& path, std::uint64_t max_bytes, std::uint64_t& size,
                             std::string& reason) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(fs::path(path), ec);
  if (ec || !fs::exists(st)) {
    const std::error_code why =
        ec ? ec : std::make_error_code(std::errc::no_such_file_or_directory);
    reason = "cannot open file: " + why.message();
    return false;
  }
  if (fs::is_directory(st)) {
    reason = "is a directory, expected a file";
    return false;
  }
  if (!fs::is_regular_file(st)) {
    reason = "is not a regular file (a FIFO, socket or device?)";
    return false;
  }
  const std::uintmax_t n = fs::file_size(fs::path(path), ec);
  if (ec) {
    reason = "cannot determine the file size: " + ec.message();
    return false;
  }
  if (n > max_bytes) {
    reason = "file is " + std::to_string(n) + " bytes, more than the limit of " +
             std::to_string(max_bytes);
    return false;
  }
  // Opening is the only portable test of read permission.
  errno = 0;
  std::ifstream probe(path, std::ios::binary);
  if (!probe.is_open()) {
    const int e = errno;
    reason = std::string("cannot open file: ") +
             (e != 0 ? std::strerror(e) : "permission denied or I/O error");
    return false;
  }
  size = static_cast<std::uint64_t>(n);
  return true;
}

}  // namespace phasesync::detail
