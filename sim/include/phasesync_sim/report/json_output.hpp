// The one JSON path of the simulator and its tools: nlohmann/json (Debian nlohmann-json3-dev).
// The library headers in include/phasesync/ never include it, so firmware builds get no JSON
// dependency. Objects keep their keys in insertion order (ordered_json), so files read in the
// order they are documented (docs/summary-schema.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace phasesync_sim {

using Json = nlohmann::ordered_json;

// A measured figure as written into summaries: 10 significant digits (the precision the
// summaries have always carried, so a re-run compares equal), null for NaN or Inf.
Json json_number(double v);

// Writes `j` indented by two spaces with a final newline; throws std::runtime_error naming the
// file when it cannot be written.
void write_json_file(const std::string& path, const Json& j);
// The text write_json_file writes.
std::string json_text(const Json& j);

// Parses the JSON file at `path`; throws std::runtime_error naming the file and the parser's
// reason on a missing or malformed file.
Json read_json_file(const std::string& path);

}  // namespace phasesync_sim
