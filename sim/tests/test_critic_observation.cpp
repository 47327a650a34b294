// The 139-D critic observation: size, order, and the privileged terms' meaning.
#include <catch2/catch.hpp>
#include <cmath>

#include "phasesync/actor_observation.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/training/critic_observation.hpp"

using namespace phasesync_sim;

TEST_CASE("critic observation: layout and privileged terms", "[critic_observation]") {
  static_assert(critic_obs::kSize == 139, "139-D");
  static_assert(critic_obs::kTorsoHeight == phasesync::paper::kActorObservationDim,
                "privileged state follows the actor observation");
  const auto bank = build_paper_bank();
  const auto view = bank->view();

  // A reference output exactly on frame 18 (so the bodies are FK of the joints, not an
  // interpolation) and a robot reset onto that reference frame.
  phasesync::PhaseSynchronizer<double> sync;
  phasesync::SynchronizerConfig<double> cfg;
  cfg.initial_phase_cycles = 18.0 / 62.0;
  REQUIRE(sync.init(view, cfg) == phasesync::Result::Ok);
  phasesync::SynchronizerInput<double> in;
  in.human_phase_cycles = 18.0 / 62.0;
  phasesync::SynchronizerOutput<double> out;
  REQUIRE(sync.step(in, out) == phasesync::Result::Ok);
  ExoSim sim;
  sim.reset(initial_state_from_reference(sim.model(), out.current, /*put_on_ground=*/false));

  ActorObservation actor;
  actor.setLinSpaced(0.0, 69.0);  // distinct values: they must land at [0, 70) unchanged
  CriticObservation critic;
  critic.setConstant(std::nan(""));
  build_critic_observation(actor, sim, out, critic);
  REQUIRE(critic.allFinite());  // every entry written
  CHECK(critic.head<70>() == actor);

  // The robot is on the reference: every reference-minus-actual term vanishes.
  CHECK(critic.segment<18>(critic_obs::kLimbPositionError).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(std::fabs(critic[critic_obs::kTorsoHeightError]) < 1e-9);
  CHECK(std::fabs(critic[critic_obs::kTorsoForwardVelocityError]) < 1e-9);
  CHECK(std::fabs(critic[critic_obs::kTorsoPitchError]) < 1e-9);
  // Torso height and gravity in an upright torso frame.
  CHECK(critic[critic_obs::kTorsoHeight] ==
        Approx(out.current.bodies[0].position_m.z()).margin(1e-9));
  CHECK(critic[critic_obs::kGravity + 2] == Approx(-1.0).margin(1e-6));
  // Limb positions relative to the torso: the left thigh frame sits at the left hip joint.
  CHECK(critic[critic_obs::kLimbPositions + 1] == Approx(sim.model().hip_half_width_m));
  CHECK(critic[critic_obs::kFriction] == Approx(1.0));
  // Foot terms are flags and weight-normalized forces.
  for (int side = 0; side < 2; ++side) {
    const double flag = critic[critic_obs::kFootContact + side];
    CHECK((flag == 0.0 || flag == 1.0));
    CHECK(critic[critic_obs::kFootForce + side] >= 0.0);
  }

  // A robot displaced from the reference shows up in the error terms with the right sign.
  RootState root = root_state_from_torso(out.current.bodies[0]);
  root.z_m -= 0.05;
  sim.reset(root, out.current.joint_position_rad, out.current.joint_velocity_radps);
  build_critic_observation(actor, sim, out, critic);
  CHECK(critic[critic_obs::kTorsoHeightError] == Approx(0.05).margin(1e-9));
}
