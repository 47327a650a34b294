// The physics engine behind ExoSim (docs/engines.md): Bullet, the reference the shipped policy was
// trained in and the default, or MuJoCo, loaded from the MJCF exported from the same model. Only
// the names are public; neither engine's headers leave sim/src/physics/<engine>/.
#pragma once

#include <array>
#include <optional>
#include <string_view>

namespace phasesync_sim {

enum class Engine : int { Bullet = 0, Mujoco };

inline constexpr std::array<Engine, 2> kEngines{Engine::Bullet, Engine::Mujoco};

// "bullet" / "mujoco": the spelling of --engine, summary.json and WalkEnv(engine=...).
constexpr const char* engine_name(Engine engine) noexcept {
  return engine == Engine::Mujoco ? "mujoco" : "bullet";
}

// The engine of a name, or nothing for a name that is none of engine_name()'s.
constexpr std::optional<Engine> parse_engine(std::string_view name) noexcept {
  for (Engine e : kEngines)
    if (name == engine_name(e)) return e;
  return std::nullopt;
}

// MuJoCo's soft contact, the same for every geom so that a pair's mix is these values exactly
// (docs/engines.md, "Contact parameters"): solref = (time constant, damping ratio), solimp = (d0,
// dmax, width); the defaults are MuJoCo's own, which the exported MJCF leaves in place. Bullet's
// contacts are hard and read none of them.
struct MujocoContact {
  double solref_timeconst_s = 0.02;
  double solref_dampratio = 1.0;
  double solimp_d0 = 0.9;
  double solimp_dmax = 0.95;
  double solimp_width_m = 0.001;
};

// Whether this build has the engine (MuJoCo needs the CMake option PHASESYNC_WITH_MUJOCO).
bool engine_available(Engine engine) noexcept;

}  // namespace phasesync_sim
