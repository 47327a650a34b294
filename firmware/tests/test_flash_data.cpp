// Data in flash (docs/decisions.md, "Firmware path"): the bank, the actor and the reconstructor
// written by phasesync-flash-header and bound through phasesync/flash_data.hpp give bit-identical
// results to the same data loaded from the files, and binding and stepping them never allocates.
#include "support/allocation_guard.hpp"

#include <catch2/catch.hpp>
#include <cstring>
#include <memory>
#include <string>

#include "flash_test_double.hpp"
#include "flash_test_float.hpp"
#include "phasesync/io/joint_angle_reconstructor.hpp"
#include "phasesync/io/motion_family.hpp"
#include "phasesync/phasesync.hpp"
#include "support/property.hpp"

using namespace phasesync;

namespace {

const std::string kGait = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";

template <typename S>
bool same_bits(const S& a, const S& b) {
  return std::memcmp(&a, &b, sizeof(S)) == 0;
}
template <typename M>
bool same_bits_matrix(const M& a, const M& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (!same_bits(a.data()[i], b.data()[i])) return false;
  }
  return true;
}

// The same synthetic closed loop on two controllers; every output must match bit for bit.
template <typename S, typename ActorA, typename ActorB>
void run_both(const MotionBankView<S>& bank_a, ActorA& actor_a, const MotionBankView<S>& bank_b,
              ActorB& actor_b, int steps) {
  GaitControllerConfig<S> cfg;
  cfg.joint_targets = JointTargetMap<S>::from_model(ExoskeletonModel<S>{});
  auto a = std::make_unique<GaitController<S, ActorA>>();
  auto b = std::make_unique<GaitController<S, ActorB>>();
  REQUIRE(a->init(bank_a, cfg, &actor_a) == Result::Ok);
  REQUIRE(b->init(bank_b, cfg, &actor_b) == Result::Ok);
  auto rng = phasesync_test::seeded_rng(1414);
  GaitControllerInput<S> in;
  GaitControllerOutput<S> oa, ob;
  for (int k = 0; k < steps; ++k) {
    in.variant = k / 97 % bank_a.num_variants();
    in.human.phase_cycles = phasesync_test::uniform<S>(rng, S(0), S(1));
    in.human.cadence_scale = phasesync_test::uniform<S>(rng, S(0.7), S(1.4));
    in.human.valid = k % 50 < 45;
    for (int j = 0; j < kNumJoints; ++j) {
      in.sensors.joint_position_rad[j] = phasesync_test::uniform<S>(rng, S(-0.5), S(0.8));
      in.sensors.joint_velocity_radps[j] = phasesync_test::uniform<S>(rng, S(-3), S(3));
    }
    const Result ra = a->step(in, oa);
    const Result rb = b->step(in, ob);
    REQUIRE(ra == rb);
    REQUIRE_FALSE(is_error(ra));
    REQUIRE(same_bits_matrix(oa.observation, ob.observation));
    REQUIRE(same_bits_matrix(oa.action, ob.action));
    REQUIRE(same_bits_matrix(oa.joint_target_rad, ob.joint_target_rad));
    REQUIRE(same_bits(oa.reference.delta, ob.reference.delta));
  }
}

}  // namespace

TEST_CASE("flash bank, float subset: frames bit-identical to the loaded bank", "[flash]") {
  auto loaded = std::make_unique<PaperMotionBank<float>>();
  std::string error;
  REQUIRE(load_paper_motion_bank(kGait, *loaded, &error));
  const MotionBankView<float> flash = flash_test_float::bank();
  REQUIRE(flash.validate());
  REQUIRE(flash.num_variants() == 3);
  const int chosen[3] = {0, 5, 16};
  for (int v = 0; v < 3; ++v) {
    CHECK(flash.variant(v).id == loaded->variant(chosen[v]).id);
    CHECK(same_bits(flash.variant(v).stride_length_m, loaded->variant(chosen[v]).stride_length_m));
    for (int i = 0; i < flash.frames_per_cycle(); ++i) {
      const MotionFrame<float>& f = flash.frame(v, i);
      const MotionFrame<float>& g = loaded->frame(chosen[v], i);
      REQUIRE(same_bits_matrix(f.joint_position_rad, g.joint_position_rad));
      REQUIRE(same_bits_matrix(f.joint_velocity_radps, g.joint_velocity_radps));
      REQUIRE(same_bits_matrix(f.torso_orientation.coeffs(), g.torso_orientation.coeffs()));
      for (std::size_t b = 0; b < f.bodies.size(); ++b) {
        REQUIRE(same_bits_matrix(f.bodies[b].position_m, g.bodies[b].position_m));
        REQUIRE(
            same_bits_matrix(f.bodies[b].orientation.coeffs(), g.bodies[b].orientation.coeffs()));
        REQUIRE(same_bits_matrix(f.bodies[b].linear_velocity_mps, g.bodies[b].linear_velocity_mps));
      }
    }
  }
}

TEST_CASE("flash data, float: the whole control step matches the file-loaded one bit for bit",
          "[flash]") {
  auto loaded = std::make_unique<PaperMotionBank<float>>();
  std::string error;
  REQUIRE(load_paper_motion_bank(kGait, *loaded, &error));
  // The loaded bank restricted to the same three variants, as the generator wrote them.
  auto subset = std::make_unique<MotionBank<float, 3, paper::kFramesPerCycle>>();
  REQUIRE(subset->reset(loaded->frames_per_cycle(), loaded->frame_rate_hz()) == Result::Ok);
  for (int v : {0, 5, 16}) {
    REQUIRE(subset->add_variant(loaded->variant(v), &loaded->frame(v, 0)) == Result::Ok);
  }
  RecurrentActor<float> file_actor;
  REQUIRE(file_actor.load(PHASESYNC_TEST_POLICY, &error));
  auto flash_actor = std::make_unique<FixedRecurrentActor<float>>();
  {
    phasesync_test::NoAllocationScope guard;
    REQUIRE(flash_actor->bind(flash_test_float::actor()) == Result::Ok);
    CHECK(guard.allocations() == 0);
  }
  run_both<float>(subset->view(), file_actor, flash_test_float::bank(), *flash_actor, 2000);
}

TEST_CASE("flash data, double: the whole control step matches the file-loaded one bit for bit",
          "[flash]") {
  auto loaded = std::make_unique<PaperMotionBank<double>>();
  std::string error;
  REQUIRE(load_paper_motion_bank(kGait, *loaded, &error));
  RecurrentActor<double> file_actor;
  REQUIRE(file_actor.load(PHASESYNC_TEST_POLICY, &error));
  auto flash_actor = std::make_unique<FixedRecurrentActor<double>>();
  REQUIRE(flash_actor->bind(flash_test_double::actor()) == Result::Ok);
  REQUIRE(flash_test_double::bank().num_variants() == paper::kNumAmplitudeVariants);
  run_both<double>(loaded->view(), file_actor, flash_test_double::bank(), *flash_actor, 2000);
}

TEST_CASE("flash actor steps without allocating and rejects bad input unchanged", "[flash]") {
  auto actor = std::make_unique<FixedRecurrentActor<float>>();
  REQUIRE(actor->bind(flash_test_float::actor()) == Result::Ok);
  ActorObservation<float> obs = ActorObservation<float>::Constant(0.1f);
  JointVector<float> action;
  {
    phasesync_test::NoAllocationScope guard;
    for (int k = 0; k < 10; ++k) REQUIRE(actor->act(obs, action) == Result::Ok);
    CHECK(guard.allocations() == 0);
  }
  const JointVector<float> before = action;
  auto copy = std::make_unique<FixedRecurrentActor<float>>(*actor);
  obs[3] = std::numeric_limits<float>::quiet_NaN();
  CHECK(actor->act(obs, action) == Result::ErrorNonFinite);
  CHECK(same_bits_matrix(action, before));
  // The hidden state is untouched: the next good step matches a copy that never saw the NaN.
  obs[3] = 0.1f;
  JointVector<float> a1, a2;
  REQUIRE(actor->act(obs, a1) == Result::Ok);
  REQUIRE(copy->act(obs, a2) == Result::Ok);
  CHECK(same_bits_matrix(a1, a2));
  RecurrentActorView<float> broken = flash_test_float::actor();
  broken.weight_hh = nullptr;
  CHECK(actor->bind(broken) == Result::ErrorInvalidConfig);
}

TEST_CASE("flash reconstructor: bit-identical angles to the file-loaded one, no heap", "[flash]") {
  JointAngleReconstructor<float> file_rec;
  std::string error;
  REQUIRE(file_rec.load(PHASESYNC_TEST_RECONSTRUCTOR, &error));
  auto scratch = std::make_unique<JointAngleReconstructorView<float>::Scratch>();
  JointAngleReconstructorView<float> flash_rec;
  {
    phasesync_test::NoAllocationScope guard;
    REQUIRE(flash_rec.bind(flash_test_float::reconstructor_weights(), *scratch) == Result::Ok);
    CHECK(guard.allocations() == 0);
  }
  auto rng = phasesync_test::seeded_rng(77);
  ReconstructorInput<float> in;
  ReconstructorOutput<float> a, b;
  for (int k = 0; k < 200; ++k) {
    for (int c = 0; c < 18; ++c) in.imu[c] = phasesync_test::uniform<float>(rng, -3.f, 3.f);
    phasesync_test::NoAllocationScope guard;
    REQUIRE(file_rec.step(in, a) == Result::Ok);
    REQUIRE(flash_rec.step(in, b) == Result::Ok);
    CHECK(guard.allocations() == 0);
    REQUIRE(a.valid == b.valid);
    REQUIRE(same_bits_matrix(a.angles_rad, b.angles_rad));
  }
}
