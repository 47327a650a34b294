// 04_end_to_end: the whole human side of PhaseSync-Exo in one control loop.
//
//   kinematic human (walking, never jumps)
//     -> two IMUs on its left thigh and shank, 19.75 Hz, noise/bias/drift/jitter (sim imu_model)
//     -> JointAngleReconstructor: causal CNN-Transformer, 18 channels -> hip/knee/ankle (library)
//     -> HumanPhaseEstimator: phi_h, cadence, validity from the hip angle + thigh gyro (library)
//     -> PhaseSynchronizer with HCA (library)
//     -> 70-D actor observation -> policy -> Eq. 7 -> PD in Bullet (sim)
//
// By default the exoskeleton walks on its own (free mode) with the shipped WFC policy
// (data/models/wfc_policy.safetensors); --harness puts it on the test rig with the reference
// feed-through policy, and --policy picks any other actor.
//
// Scenario: the human walks at cadence 1.0, 0.2 cycle ahead of the exoskeleton, and steps to
// `--cadence-step-to` halfway. The robot starts in the reference pose at phase 0 with HCA running.
// The IMU samples arrive at their own (jittered) times; between samples phi_h is carried forward
// at the estimated cadence. Each line shows the true and estimated human phase, the delivered
// phase and the reconstructed vs true hip angle. The program checks that the delivered reference
// converged to the true human phase (|error| over the last third below --max-final-error-deg),
// that it never jumped, and that the estimate was valid for most of the run; it exits non-zero
// otherwise.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "phasesync/gait_controller.hpp"
#include "phasesync/human_phase_estimator.hpp"
#include "phasesync/io/joint_angle_reconstructor.hpp"
#include "phasesync/phase_synchronizer.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/human/human_sensing.hpp"
#include "phasesync_sim/physics/actuator.hpp"
#include "phasesync_sim/physics/exo_sim.hpp"

namespace {
constexpr double kRadToDeg = 180.0 / 3.141592653589793;
}

int main(int argc, char** argv) {
  CLI::App app{"04_end_to_end: IMU -> reconstruction -> phi_h -> HCA -> policy -> exoskeleton"};
  std::string reconstructor_path = phasesync_sim::default_reconstructor_path();
  std::string policy_spec = "auto";
  bool harness = false;
  double duration_s = 30.0, offset_cycles = 0.2, cadence = 1.0, cadence_step_to = 1.1;
  double max_final_error_deg = 20.0;
  unsigned seed = 1;
  app.add_option("--reconstructor", reconstructor_path, "reconstructor weights (safetensors)")
      ->type_name("FILE")
      ->capture_default_str();
  app.add_option("--policy", policy_spec,
                 "auto (the shipped walking policy, or feed-through with --harness), wfc, "
                 "feed-through or an actor .safetensors")
      ->type_name("POLICY")
      ->capture_default_str();
  app.add_flag("--harness", harness, "the test rig (default: free mode, walking on its own)");
  // At least 20 s: HCA needs about 10 s to pull the reference 0.2 cycle onto the human clock and
  // through the cadence step at duration / 2, and the check scores the last third (at 12 s the
  // final error is 21 deg, over --max-final-error-deg's 20).
  app.add_option("--duration", duration_s,
                 "length of the run, s (the cadence steps at half of it; the check scores the "
                 "last third)")
      ->type_name("SECONDS")
      ->capture_default_str()
      ->check(CLI::Range(20.0, 300.0));
  app.add_option("--offset", offset_cycles, "human lead over the robot at t = 0, cycles")
      ->capture_default_str();
  app.add_option("--cadence", cadence, "human cadence scale")->capture_default_str();
  app.add_option("--cadence-step-to", cadence_step_to, "cadence after duration / 2")
      ->capture_default_str();
  app.add_option("--max-final-error-deg", max_final_error_deg,
                 "check: mean |delivered - true human| over the last third")
      ->capture_default_str();
  app.add_option("--seed", seed, "IMU placement and noise seed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  // --- Set-up (allocates; once) ------------------------------------------------------------------
  const auto bank_storage = phasesync_sim::build_paper_bank();
  const phasesync::MotionBankView<double> bank = bank_storage->view();
  const int n = bank.frames_per_cycle();
  const double f_nom = bank.nominal_cycle_frequency_hz();

  phasesync_sim::HumanSensingConfig sensing;
  sensing.enabled = true;
  try {
    sensing.models = phasesync_sim::load_human_sensing_models(bank, reconstructor_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  // The human's IMU stream (walking 12 s before t = 0, as in the simulator's --sensed-human).
  const phasesync_sim::SensedHuman human(sensing, 0, offset_cycles, cadence, cadence_step_to,
                                         0.5 * duration_s, duration_s + 1.0, seed);
  const phasesync::ImuRecording& imu = human.recording();

  phasesync::JointAngleReconstructor<double> reconstructor = *sensing.models.reconstructor;
  phasesync::HumanPhaseEstimatorConfig<double> est_cfg;
  est_cfg.reference_fundamental_phase_cycles =
      phasesync::reference_fundamental_phase_cycles(bank, 0);
  phasesync::HumanPhaseEstimator<double> estimator;
  if (phasesync::is_error(estimator.configure(est_cfg))) return 1;

  phasesync::SynchronizerConfig<double> sync_cfg;
  sync_cfg.rate.rule = phasesync::RateRule::HumanClockAnchored;
  sync_cfg.initial_phase_cycles = 0.0;
  sync_cfg.initial_cadence_scale = cadence;
  if (const phasesync::Validation v =
          phasesync::PhaseSynchronizer<double>::validate(bank, sync_cfg);
      !v) {
    std::fprintf(stderr, "synchronizer: %s\n", v.message);
    return 1;
  }

  phasesync_sim::SimConfig sim_cfg;
  sim_cfg.harness.enabled = harness;
  phasesync_sim::ExoSim exo(sim_cfg);
  {
    phasesync::ReferenceFrame<double> f0;
    phasesync::query_frame(bank, 0, phasesync::PhaseCursor<double>::from_phase(0.0, n), cadence,
                           f0);
    exo.reset(phasesync_sim::initial_state_from_reference(exo.model(), f0, true));
  }
  std::unique_ptr<phasesync_sim::Policy> policy;
  try {
    policy_spec = phasesync_sim::resolve_policy_spec(policy_spec, harness);
    policy = phasesync_sim::make_policy_factory(policy_spec)();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  // The library's whole control step: synchronizer -> observation -> policy -> Eq. 7.
  phasesync_sim::PolicyActor actor(*policy);
  phasesync::GaitController<double, phasesync_sim::PolicyActor> control;
  phasesync::GaitControllerConfig<double> control_cfg;
  control_cfg.synchronizer = sync_cfg;
  control_cfg.joint_targets = phasesync::JointTargetMap<double>::from_model(exo.model());
  if (const phasesync::Result r = control.init(bank, control_cfg, &actor); phasesync::is_error(r)) {
    std::fprintf(stderr, "control step: %s\n", phasesync::to_string(r));
    return 1;
  }

  // Pre-roll: the wearer was walking before the exoskeleton started.
  const double preroll_s = human.preroll_s();
  std::size_t next = 0;
  double last_sample_t = 0.0;
  bool have_sample = false;
  phasesync::HumanPhaseEstimatorOutput<double> est{};
  double hip_hat = 0.0, hip_true = 0.0;
  const auto feed_until = [&](double walk_t) {
    while (next < imu.size() && imu.time_s[next] <= walk_t) {
      const std::size_t k = next++;
      phasesync::ReconstructorInput<double> rin;
      for (int c = 0; c < phasesync::kImuChannels; ++c) rin.imu[c] = imu.imu[k][std::size_t(c)];
      phasesync::ReconstructorOutput<double> rout;
      if (phasesync::is_error(reconstructor.step(rin, rout)) || !rout.valid) continue;
      phasesync::HumanPhaseEstimatorInput<double> ein;
      ein.hip_angle_rad = rout.hip_rad();
      ein.has_thigh_angular_velocity = true;
      ein.thigh_angular_velocity_radps = human.thigh_gyro_sign() * imu.imu[k][4];  // thigh gyro y
      ein.dt_s = have_sample ? imu.time_s[k] - last_sample_t : 1.0 / sensing.imu.sample_rate_hz;
      if (!(ein.dt_s > 0) || phasesync::is_error(estimator.step(ein, est))) continue;
      last_sample_t = imu.time_s[k];
      have_sample = true;
      hip_hat = rout.hip_rad();
      hip_true = imu.angles_rad[k][0];
    }
  };
  feed_until(preroll_s);

  // --- Control loop (60 Hz) ----------------------------------------------------------------------
  const double dt = phasesync_sim::kControlDt;
  const long steps = std::lround(duration_s / dt);
  phasesync::GaitControllerInput<double> in;
  phasesync::GaitControllerOutput<double> step_out;
  const phasesync::SynchronizerOutput<double>& out = step_out.reference;
  double held_cadence = cadence, sum_final_err = 0, sum_est_err = 0;
  long n_final = 0, jumps = 0, valid_steps = 0;
  std::printf("%s, policy %s\n", harness ? "harness rig" : "free mode", policy_spec.c_str());
  std::printf("%6s %8s %8s %5s %8s %8s %9s %9s\n", "t_s", "phi_true", "phi_est", "valid", "phi_del",
              "err_deg", "hip_hat", "hip_true");
  for (long k = 0; k < steps; ++k) {
    const double t = double(k) * dt;
    feed_until(t + preroll_s);
    const bool valid = have_sample && est.valid;
    if (valid && est.cadence_scale > 0) held_cadence = est.cadence_scale;
    const double ahead_s = have_sample ? std::max(0.0, t + preroll_s - last_sample_t) : 0.0;
    const phasesync_sim::SensorReading& sensors = exo.sensors();
    in.human.phase_cycles =
        phasesync::wrap_unit_cycles(est.phase_cycles + held_cadence * f_nom * ahead_s);
    in.human.valid = valid;
    in.human.cadence_scale = held_cadence;
    in.variant = 0;
    in.sensors.torso_orientation = sensors.imu_orientation;
    in.sensors.torso_angular_velocity_radps = sensors.imu_angular_velocity_radps;
    in.sensors.joint_position_rad = sensors.joint_position_rad;
    in.sensors.joint_velocity_radps = sensors.joint_velocity_radps;
    in.dt_s = dt;
    if (const phasesync::Result r = control.step(in, step_out); phasesync::is_error(r)) {
      std::fprintf(stderr, "control step failed at t = %.2f s: %s\n", t, phasesync::to_string(r));
      return 1;
    }
    jumps += out.jumped ? 1 : 0;
    valid_steps += valid ? 1 : 0;
    exo.step(step_out.joint_target_rad);

    const double phi_true = phasesync::wrap_unit_cycles(human.walk_phase_cycles(t + preroll_s));
    const double err = phasesync::circular_difference_cycles(out.delivered_phase_cycles, phi_true);
    if (valid)
      sum_est_err +=
          std::fabs(phasesync::circular_difference_cycles(in.human.phase_cycles, phi_true));
    if (t >= duration_s * 2.0 / 3.0) {
      sum_final_err += std::fabs(err);
      ++n_final;
    }
    if (k % 120 == 0) {
      std::printf("%6.2f %8.3f %8.3f %5d %8.3f %8.2f %9.2f %9.2f\n", t, phi_true,
                  in.human.phase_cycles, int(valid), out.delivered_phase_cycles, err * 360.0,
                  hip_hat * kRadToDeg, hip_true * kRadToDeg);
    }
    if (exo.fallen()) {
      std::fprintf(stderr, "the exoskeleton fell at t = %.2f s\n", t);
      return 1;
    }
  }
  const double final_err_deg = n_final ? 360.0 * sum_final_err / double(n_final) : 0.0;
  const double valid_share = double(valid_steps) / double(steps);
  const double est_err_deg = valid_steps ? 360.0 * sum_est_err / double(valid_steps) : 0.0;
  std::printf(
      "\nestimate valid %.1f %% of steps, estimate MAE %.2f deg, delivered vs true human over the "
      "last third %.2f deg, reference jumps %ld\n",
      100.0 * valid_share, est_err_deg, final_err_deg, jumps);
  bool ok = true;
  if (final_err_deg > max_final_error_deg) {
    std::fprintf(stderr, "check failed: final error %.2f deg > %.2f\n", final_err_deg,
                 max_final_error_deg);
    ok = false;
  }
  if (jumps != 0) {
    std::fprintf(stderr, "check failed: %ld reference jumps (HCA never jumps)\n", jumps);
    ok = false;
  }
  if (valid_share < 0.8) {
    std::fprintf(stderr, "check failed: estimate valid only %.1f %% of steps\n",
                 100.0 * valid_share);
    ok = false;
  }
  return ok ? 0 : 1;
}
