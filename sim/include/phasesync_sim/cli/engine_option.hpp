// --engine bullet|mujoco, declared the same way by every program that runs the simulator
// (phasesync-sim's studies, phasesync-train; docs/engines.md). A wrong name, or an engine this
// build lacks, is refused by name before anything runs.
#pragma once

#include <CLI/CLI.hpp>
#include <array>
#include <optional>
#include <string>

#include "phasesync_sim/common/strict_number.hpp"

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

// The numbers of a comma list "a,b[,c]", exactly `ranges.size()` of them, each in its range;
// throws CLI::ValidationError(name, reason) otherwise.
template <std::size_t N>
std::array<double, N> parse_number_list(const std::string& name, const std::string& text,
                                        const std::array<std::array<double, 2>, N>& ranges) {
  std::array<double, N> out{};
  std::size_t begin = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const std::size_t end = i + 1 < N ? text.find(',', begin) : text.size();
    if (end == std::string::npos || (i + 1 == N && text.find(',', begin) != std::string::npos)) {
      throw CLI::ValidationError(name, "expected " + std::to_string(N) +
                                           " comma-separated numbers, got '" + text.substr(0, 64) +
                                           "'");
    }
    const std::string item = text.substr(begin, end - begin);
    if (!parse_number(std::string_view(item), out[i]) || out[i] < ranges[i][0] ||
        out[i] > ranges[i][1]) {
      throw CLI::ValidationError(name, "item " + std::to_string(i + 1) + ": expected " +
                                           range_text(ranges[i][0], ranges[i][1]) + ", got '" +
                                           item.substr(0, 64) + "'");
    }
    begin = end + 1;
  }
  return out;
}

// --ground-friction MU (both engines), --mujoco-solref T,D and --mujoco-solimp D0,DMAX,W (MuJoCo;
// docs/engines.md, "Contact parameters"). The time constant is at least two 1/240 s steps, which
// MuJoCo needs for a stable soft contact; d0 <= dmax < 1 is MuJoCo's own constraint.
inline void add_contact_options(CLI::App& app, std::optional<double>& ground_friction,
                                std::optional<MujocoContact>& contact) {
  add_number_option(app, "--ground-friction", ground_friction, 0.05, 3.0,
                    "pad-ground Coulomb friction (default 1.0)")
      ->type_name("MU");
  app.add_option(
         "--mujoco-solref",
         [&contact](const CLI::results_t& values) {
           const auto v = parse_number_list<2>("--mujoco-solref", values.front(),
                                               {{{2.0 / 240.0, 1.0}, {0.1, 10.0}}});
           MujocoContact c = contact.value_or(MujocoContact{});
           c.solref_timeconst_s = v[0];
           c.solref_dampratio = v[1];
           contact = c;
           return true;
         },
         "MuJoCo contact solref: time constant in s, damping ratio (default 0.02,1)")
      ->type_name("T,D");
  app.add_option(
         "--mujoco-solimp",
         [&contact](const CLI::results_t& values) {
           const auto v = parse_number_list<3>("--mujoco-solimp", values.front(),
                                               {{{0.0, 0.9999}, {0.0, 0.9999}, {1e-6, 0.1}}});
           if (v[0] > v[1])
             throw CLI::ValidationError("--mujoco-solimp", "d0 must not exceed dmax");
           MujocoContact c = contact.value_or(MujocoContact{});
           c.solimp_d0 = v[0];
           c.solimp_dmax = v[1];
           c.solimp_width_m = v[2];
           contact = c;
           return true;
         },
         "MuJoCo contact solimp: d0, dmax, width in m (default 0.9,0.95,0.001)")
      ->type_name("D0,DMAX,W");
}

}  // namespace phasesync_sim
