// Actor observation (Section VI-E): size and every offset (distinct values fed in and found where
// docs/observations.md says), the orientation block, the phase and speed entries, rejection of
// NaN/Inf with the output untouched, and one allocation-free control step from the synchronizer
// through the observation to the recurrent actor.
#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC before Eigen

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>

#include "phasesync/actor_observation.hpp"
#include "phasesync/io/recurrent_actor.hpp"
#include "phasesync/phase_synchronizer.hpp"
#include "support/synthetic_bank.hpp"

using namespace phasesync;
using phasesync_test::NoAllocationScope;

namespace {

// Every input entry gets its own value, so each output entry says where it came from.
template <typename S>
void distinct_inputs(SynchronizerOutput<S>& ref, ActorObservationInput<S>& in) {
  for (int j = 0; j < 6; ++j) {
    ref.current.joint_position_rad[j] = S(100 + j);
    ref.current.joint_velocity_radps[j] = S(110 + j);
    ref.previews[0].joint_position_rad[j] = S(200 + j);
    ref.previews[0].joint_velocity_radps[j] = S(210 + j);
    ref.previews[1].joint_position_rad[j] = S(300 + j);
    ref.previews[1].joint_velocity_radps[j] = S(310 + j);
    in.joint_position_rad[j] = S(400 + j);
    in.joint_velocity_radps[j] = S(410 + j);
    in.previous_action[j] = S(-0.1 * (j + 1));
    in.neutral_pose_rad[j] = S(0.5 * j);
  }
  in.torso_angular_velocity_radps = Vec3<S>(S(501), S(502), S(503));
  ref.delivered_phase_cycles = S(0.125);
  ref.playback_scale = S(1.1);
  ref.descriptor.cadence_scale = S(1.25);
  ref.descriptor.amplitude = {S(0.85), S(1.2), S(0.9)};
  in.stride_length_m = S(1.2);
  in.nominal_cycle_frequency_hz = S(60.0 / 62.0);
  in.reference = &ref;
}

// Distinct inputs, ready to build from.
template <typename S>
struct Fixture {
  SynchronizerOutput<S> ref;
  ActorObservationInput<S> in;
  ActorObservation<S> out = ActorObservation<S>::Constant(S(-999));
  Fixture() { distinct_inputs(ref, in); }
};

}  // namespace

TEMPLATE_TEST_CASE("actor observation: size and every offset", "[actor_observation]", float,
                   double) {
  using S = TestType;
  namespace o = actor_obs;
  STATIC_REQUIRE(ActorObservation<S>::RowsAtCompileTime == 70);
  STATIC_REQUIRE(o::kSize == paper::kActorObservationDim);
  STATIC_REQUIRE(o::kBaseSize == 39);

  Fixture<S> f;
  ActorObservation<S>& out = f.out;
  REQUIRE(build_actor_observation(f.in, out) == Result::Ok);

  for (int j = 0; j < 6; ++j) {
    INFO("joint " << j);
    const S q0 = S(0.5 * j);
    CHECK(out[0 + j] == S(100 + j) - q0);     // reference q - q0
    CHECK(out[6 + j] == S(110 + j));          // reference q_dot
    CHECK(out[21 + j] == S(400 + j) - q0);    // encoder q - q0
    CHECK(out[27 + j] == S(410 + j));         // encoder q_dot
    CHECK(out[33 + j] == S(-0.1 * (j + 1)));  // previous action
    CHECK(out[39 + j] == S(200 + j) - q0);    // preview +2: q - q0
    CHECK(out[45 + j] == S(210 + j));         //             q_dot
    CHECK(out[51 + j] == S(300 + j) - q0);    // preview +5: q - q0
    CHECK(out[57 + j] == S(310 + j));         //             q_dot
  }
  // Identity orientations: the first two columns of the identity.
  const S identity6[6] = {1, 0, 0, 0, 1, 0};
  for (int k = 0; k < 6; ++k) CHECK(out[12 + k] == identity6[k]);
  CHECK(out[18] == S(501));
  CHECK(out[19] == S(502));
  CHECK(out[20] == S(503));
  CHECK(out[63] == Approx(std::sqrt(0.5)).epsilon(1e-6));  // sin(2 pi / 8)
  CHECK(out[64] == Approx(std::sqrt(0.5)).epsilon(1e-6));
  CHECK(out[65] == S(1.25));
  CHECK(out[66] == S(0.85));
  CHECK(out[67] == S(1.2));
  CHECK(out[68] == S(0.9));
  CHECK(out[69] == Approx(1.2 * (60.0 / 62.0) * 1.1).epsilon(1e-6));
  // Nothing left unwritten.
  CHECK((out.array() != S(-999)).all());

  // The named offsets are the ones checked above.
  CHECK(o::kReferenceJointPosition == 0);
  CHECK(o::kReferenceJointVelocity == 6);
  CHECK(o::kReferenceToTorsoOrientation == 12);
  CHECK(o::kTorsoAngularVelocity == 18);
  CHECK(o::kEncoderPosition == 21);
  CHECK(o::kEncoderVelocity == 27);
  CHECK(o::kPreviousAction == 33);
  CHECK(o::kPreview[0] == 39);
  CHECK(o::kPreview[1] == 51);
  CHECK(o::kPhaseSin == 63);
  CHECK(o::kPhaseCos == 64);
  CHECK(o::kCadenceScale == 65);
  CHECK(o::kAmplitudeScales == 66);
  CHECK(o::kDesiredSpeed == 69);
}

TEMPLATE_TEST_CASE("actor observation: orientation block is R_ref^T R_torso, columns 0 and 1",
                   "[actor_observation]", float, double) {
  using S = TestType;
  Fixture<S> f;
  SynchronizerOutput<S>& ref = f.ref;
  ActorObservationInput<S>& in = f.in;
  ActorObservation<S>& out = f.out;

  // Sagittal case: reference pitched by 0.3 rad, torso by 0.5 rad -> relative pitch 0.2 about y.
  ref.current.torso_orientation = Quat<S>(Eigen::AngleAxis<S>(S(0.3), Vec3<S>::UnitY()));
  in.torso_orientation = Quat<S>(Eigen::AngleAxis<S>(S(0.5), Vec3<S>::UnitY()));
  REQUIRE(build_actor_observation(in, out) == Result::Ok);
  const S c = std::cos(S(0.2)), s = std::sin(S(0.2));
  const S expected[6] = {c, 0, -s, 0, 1, 0};  // R_y(0.2) columns 0 and 1
  for (int k = 0; k < 6; ++k) {
    CHECK(double(out[12 + k]) == Approx(double(expected[k])).margin(1e-6));
  }

  // General rotations, and quaternions that are not unit length (they are normalized).
  const Quat<S> qr = Quat<S>(S(0.9), S(0.1), S(-0.3), S(0.2)).normalized();
  const Quat<S> qt = Quat<S>(S(0.4), S(-0.5), S(0.6), S(0.1)).normalized();
  ref.current.torso_orientation = qr;
  in.torso_orientation.coeffs() = S(3) * qt.coeffs();
  REQUIRE(build_actor_observation(in, out) == Result::Ok);
  const Eigen::Matrix<S, 3, 3> m = qr.toRotationMatrix().transpose() * qt.toRotationMatrix();
  for (int k = 0; k < 3; ++k) {
    CHECK(double(out[12 + k]) == Approx(double(m(k, 0))).margin(1e-6));
    CHECK(double(out[15 + k]) == Approx(double(m(k, 1))).margin(1e-6));
  }
}

TEMPLATE_TEST_CASE("actor observation: phase is wrapped, speed follows the playback scale",
                   "[actor_observation]", float, double) {
  using S = TestType;
  Fixture<S> f;
  SynchronizerOutput<S>& ref = f.ref;
  ActorObservation<S>& out = f.out;
  ref.delivered_phase_cycles = S(1000.25);  // unwrapped input: same as 0.25
  REQUIRE(build_actor_observation(f.in, out) == Result::Ok);
  CHECK(double(out[actor_obs::kPhaseSin]) == Approx(1.0).margin(1e-6));
  CHECK(double(out[actor_obs::kPhaseCos]) == Approx(0.0).margin(1e-6));
  ref.delivered_phase_cycles = S(0.5);
  ref.playback_scale = S(0.5);
  REQUIRE(build_actor_observation(f.in, out) == Result::Ok);
  CHECK(double(out[actor_obs::kPhaseCos]) == Approx(-1.0).margin(1e-6));
  CHECK(double(out[actor_obs::kDesiredSpeed]) == Approx(1.2 * 60.0 / 62.0 * 0.5).epsilon(1e-6));
}

TEMPLATE_TEST_CASE("actor observation: NaN/Inf or a null reference are rejected, out untouched",
                   "[actor_observation]", float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  const ActorObservation<S> sentinel = ActorObservation<S>::Constant(S(7));

  auto rejected = [&](auto&& corrupt) {
    Fixture<S> f;
    corrupt(f.ref, f.in);
    f.out = sentinel;
    const Result r = build_actor_observation(f.in, f.out);
    return r == Result::ErrorNonFinite && f.out == sentinel;
  };
  using R = SynchronizerOutput<S>;
  using I = ActorObservationInput<S>;
  CHECK(rejected([&](R& r, I&) { r.current.joint_position_rad[2] = nan; }));
  CHECK(rejected([&](R& r, I&) { r.current.joint_velocity_radps[5] = inf; }));
  CHECK(rejected([&](R& r, I&) { r.previews[0].joint_position_rad[0] = nan; }));
  CHECK(rejected([&](R& r, I&) { r.previews[1].joint_velocity_radps[4] = -inf; }));
  CHECK(rejected([&](R& r, I&) { r.current.torso_orientation.coeffs()[3] = nan; }));
  CHECK(rejected([&](R& r, I&) { r.current.torso_orientation.coeffs().setZero(); }));
  CHECK(rejected([&](R& r, I&) { r.delivered_phase_cycles = nan; }));
  CHECK(rejected([&](R& r, I&) { r.playback_scale = inf; }));
  CHECK(rejected([&](R& r, I&) { r.descriptor.cadence_scale = nan; }));
  CHECK(rejected([&](R& r, I&) { r.descriptor.amplitude.knee = nan; }));
  CHECK(rejected([&](R&, I& i) { i.torso_orientation.coeffs()[0] = inf; }));
  CHECK(rejected([&](R&, I& i) { i.torso_orientation.coeffs().setZero(); }));
  CHECK(rejected([&](R&, I& i) { i.torso_angular_velocity_radps[1] = nan; }));
  CHECK(rejected([&](R&, I& i) { i.joint_position_rad[3] = nan; }));
  CHECK(rejected([&](R&, I& i) { i.joint_velocity_radps[0] = inf; }));
  CHECK(rejected([&](R&, I& i) { i.previous_action[5] = nan; }));
  CHECK(rejected([&](R&, I& i) { i.neutral_pose_rad[1] = nan; }));
  CHECK(rejected([&](R&, I& i) { i.stride_length_m = nan; }));
  CHECK(rejected([&](R&, I& i) { i.nominal_cycle_frequency_hz = inf; }));
  // Finite factors whose product overflows.
  CHECK(rejected([&](R&, I& i) { i.stride_length_m = std::numeric_limits<S>::max(); }));

  ActorObservationInput<S> in;
  ActorObservation<S> out = sentinel;
  CHECK(build_actor_observation(in, out) == Result::ErrorNotInitialized);
  CHECK(out == sentinel);
}

TEMPLATE_TEST_CASE(
    "actor observation: one control step, synchronizer -> observation -> actor, "
    "without allocation",
    "[actor_observation][recurrent_actor]", float, double) {
  using S = TestType;
  auto bank = phasesync_test::make_synthetic_bank<S>();
  PhaseSynchronizer<S> sync;
  REQUIRE(sync.init(bank->view(), SynchronizerConfig<S>{}) == Result::Ok);
  RecurrentActor<S> actor;
  std::string error;
  REQUIRE(actor.load(
      std::string(PHASESYNC_TEST_DATA_DIR) + "/../../data/models/test_policy.safetensors", &error));
  const ExoskeletonModel<S> model;

  SynchronizerInput<S> sin;
  SynchronizerOutput<S> sout;
  ActorObservationInput<S> oin;
  ActorObservation<S> obs;
  JointVector<S> action = JointVector<S>::Zero();
  oin.reference = &sout;
  oin.neutral_pose_rad = model.neutral_pose_rad;
  oin.stride_length_m = bank->view().variant(0).stride_length_m;
  oin.nominal_cycle_frequency_hz = bank->view().nominal_cycle_frequency_hz();
  long allocations = 0;
  bool ok = true;
  {
    NoAllocationScope guard;
    for (int t = 0; t < 30; ++t) {
      sin.human_phase_cycles = S(t) / S(62);
      ok = ok && !is_error(sync.step(sin, sout));
      oin.previous_action = action;
      oin.joint_position_rad = sout.current.joint_position_rad;
      oin.joint_velocity_radps = sout.current.joint_velocity_radps;
      oin.torso_orientation = sout.current.torso_orientation;
      ok = ok && build_actor_observation(oin, obs) == Result::Ok;
      ok = ok && actor.act(obs, action) == Result::Ok;
    }
    allocations = guard.allocations();
  }
  CHECK(ok);
  CHECK(allocations == 0);
  // Tracking the reference exactly: encoder and reference blocks agree, orientation is identity.
  CHECK(obs.template segment<6>(actor_obs::kEncoderPosition) ==
        obs.template segment<6>(actor_obs::kReferenceJointPosition));
  CHECK(double(obs[actor_obs::kReferenceToTorsoOrientation]) == Approx(1.0).margin(1e-6));
  CHECK(double(obs[actor_obs::kDesiredSpeed]) ==
        Approx(1.1 * 60.0 / 62.0 * double(sout.playback_scale)).epsilon(1e-5));
  CHECK(action.cwiseAbs().maxCoeff() <= S(1));
}
