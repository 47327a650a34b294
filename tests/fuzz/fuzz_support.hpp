// Shared checks of the loader fuzz harnesses (docs/fuzzing.md). Besides the sanitizers' own
// findings (ASan, UBSan, libFuzzer's timeout and RSS limits), a harness aborts when a loader
//  - rejects an input without a message, or with a message that does not start with the file's
//    label or spans more than one line ("<file>: <where>: <reason>" is the contract), or
//  - changes its output object on failure (each harness states what "unchanged" means for its
//    loader: the CSV loaders leave the output as it was, the weight loaders leave the object empty
//    or unloaded, as documented in their headers).
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <unistd.h>

#include "phasesync/io/safetensors.hpp"

namespace phasesync_fuzz {

[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz harness check failed: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// The loader's verdict on one input: a rejection must carry a one-line message naming `label`.
inline void check_message(bool ok, const std::string& error, const std::string& label) {
  if (ok) return;
  if (error.empty()) fail("rejected without a message");
  if (error.rfind(label, 0) != 0) fail("message does not start with '" + label + "': " + error);
  if (error.find('\n') != std::string::npos) fail("message spans several lines: " + error);
}

// A per-process scratch file for loaders that read from a path (in /dev/shm when it exists, so
// 10^6 executions do not touch a disk).
inline const std::string& scratch_path(const char* suffix) {
  static const std::string path = [&] {
    const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    return std::string(dir) + "/phasesync_fuzz_" + std::to_string(::getpid()) + suffix;
  }();
  return path;
}

inline const std::string& write_scratch(const std::uint8_t* data, std::size_t size,
                                        const char* suffix) {
  const std::string& path = scratch_path(suffix);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) fail("cannot write the scratch file " + path);
  return path;
}

// The weight harnesses' first stage: the bytes as a safetensors image labelled `label`. A
// rejection is checked here (and ends the input: false).
inline bool parse_safetensors(const std::uint8_t* data, std::size_t size, const std::string& label,
                              phasesync::SafetensorsFile& f) {
  std::string error;
  const bool ok = f.parse(std::string(reinterpret_cast<const char*>(data), size), label, &error);
  check_message(ok, error, label);
  return ok;
}

}  // namespace phasesync_fuzz
