// Helpers for the weight-file tests (recurrent actor, joint-angle reconstructor): read the numbers
// of a JSON array of expected values, read every tensor of a shipped safetensors file so that
// broken variants of it can be written, find a tensor by name, and save tensors with metadata.
// Include after Catch2.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "phasesync/io/safetensors.hpp"

namespace phasesync_test {

inline std::vector<double> json_numbers(const phasesync::detail::JsonValue* v) {
  REQUIRE(v != nullptr);
  REQUIRE(v->kind == phasesync::detail::JsonValue::Kind::Array);
  std::vector<double> out;
  for (const phasesync::detail::JsonValue& e : v->items) {
    double x = 0;
    REQUIRE(e.as_real(x));
    out.push_back(x);
  }
  return out;
}

inline std::vector<phasesync::TensorToSave> read_all_tensors(const std::string& path) {
  phasesync::SafetensorsFile f;
  std::string error;
  REQUIRE(f.load(path, &error));
  std::vector<phasesync::TensorToSave> out;
  for (const phasesync::TensorInfo& t : f.tensors()) {
    phasesync::TensorToSave s{t.name, t.shape, {}, phasesync::TensorDType::F32};
    REQUIRE(f.read_tensor(t.name, s.values, &error));
    out.push_back(std::move(s));
  }
  return out;
}

inline phasesync::TensorToSave* find_tensor(std::vector<phasesync::TensorToSave>& t,
                                            const std::string& name) {
  for (phasesync::TensorToSave& s : t) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

// Saves `tensors` with `metadata` as dir/name (the test fails if it cannot) and returns the path.
inline std::string save_tensors_with_metadata(
    const std::string& dir, const std::string& name,
    const std::vector<phasesync::TensorToSave>& tensors,
    const std::vector<std::pair<std::string, std::string>>& metadata) {
  const std::string path = dir + "/" + name;
  std::string error;
  INFO(path << ": " << error);
  REQUIRE(phasesync::save_safetensors(path, tensors, &error, metadata));
  return path;
}

}  // namespace phasesync_test
