// --engine bullet|mujoco, declared the same way by every program that runs the simulator
// (phasesync-sim's studies, phasesync-train; docs/engines.md). A wrong name, or an engine this
// build lacks, is refused by name before anything runs.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "phasesync_sim/physics/engine.hpp"

namespace phasesync_sim {

// The engine named by text; throws CLI::ValidationError("--engine", reason) otherwise.
inline Engine parse_engine_option(const std::string& text) {
  const auto engine = parse_engine(text);
  if (!engine) {
    throw CLI::ValidationError("--engine",
                               "expected bullet or mujoco, got '" + text.substr(0, 64) + "'");
  }
  if (!engine_available(*engine)) {
    throw CLI::ValidationError("--engine", std::string("engine ") + engine_name(*engine) +
                                               " is not in this build (configure with "
                                               "-DPHASESYNC_WITH_MUJOCO=ON)");
  }
  return *engine;
}

inline CLI::Option* add_engine_option(CLI::App& app, Engine& engine) {
  return app
      .add_option(
          "--engine",
          [&engine](const CLI::results_t& values) {
            engine = parse_engine_option(values.front());
            return true;
          },
          std::string("physics engine: bullet (the shipped policy's) or mujoco (the exported "
                      "MJCF; docs/engines.md); default ") +
              engine_name(engine))
      ->type_name("ENGINE");
}

}  // namespace phasesync_sim
