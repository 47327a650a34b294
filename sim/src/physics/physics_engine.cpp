// The engine SimConfig::engine names (physics_engine.hpp); MuJoCo only in builds with
// PHASESYNC_WITH_MUJOCO.
#include "physics_engine.hpp"

#include <stdexcept>
#include <string>

namespace phasesync_sim {

bool engine_available(Engine engine) noexcept {
#ifdef PHASESYNC_WITH_MUJOCO
  (void)engine;
  return true;
#else
  return engine == Engine::Bullet;
#endif
}

namespace exo_detail {

std::unique_ptr<PhysicsEngine> make_physics_engine(const SimConfig& config) {
  if (!engine_available(config.engine))
    throw std::invalid_argument(
        std::string("engine ") + engine_name(config.engine) +
        " is not in this build (configure with -DPHASESYNC_WITH_MUJOCO=ON)");
#ifdef PHASESYNC_WITH_MUJOCO
  if (config.engine == Engine::Mujoco) return make_mujoco_engine(config);
#endif
  return make_bullet_engine(config);
}

}  // namespace exo_detail
}  // namespace phasesync_sim
