// 01_kinematic_signal_test: FC continuation, FC reset, RRC and HCA side by side on one human clock
// (PhaseSync-Exo, Section VI-C), with a kinematic robot that follows the delivered reference.
//
// Scenario (every figure is an option, see --help):
//  * Motion bank: the paper's 17-variant bank built from data/nominal_gait_fukuchi2018.csv;
//    variant 0 (nominal) by default.
//  * Human clock: unwrapped phase Phi_h(0) = --offset (0.2 cycle ahead of the reference), advancing
//    at s_omega * f_nom with f_nom = f_s / N = 60/62 cycles/s; s_omega steps from --cadence (1.0)
//    to --cadence-step-to (1.15) at t = --cadence-step-at (10 s). The synchronizers receive the
//    wrapped phase (plus optional Gaussian noise, --phase-noise-deg) and s_omega, valid at every
//    step, at 60 Hz.
//  * Robot: one kinematic robot per rule, following that rule's DELIVERED reference. Its unwrapped
//    phase phi_r follows the delivered unwrapped phase phi_d (which advances at
//    f_d = s_omega (1 + delta) f_nom between steps, and jumps where FC reset assigns it):
//      first-order            dphi_r/dt = f_d + (phi_d - phi_r) / tau
//                             (velocity feed-forward plus a phase loop: zero steady lag, transient
//                             lag after offsets or jumps decays with time constant tau);
//      lowpass                dphi_r/dt = (phi_d - phi_r) / tau
//                             (no feed-forward: steady lag f_d * tau cycles);
//      delay (default)        phi_r(t) = phi_d(t - N dt), N = --delay-steps (6: 100 ms)
//                             (pure transport delay: steady lag f_d * N * dt cycles, the kind of
//                             tracking lag that makes RRC drift, Section VI-C).
//    The first-order and lowpass models are integrated exactly over each step (phi_d is a ramp
//    there). Before t = 0 the robot has been walking with the reference at the initial cadence, so
//    each model starts in its own steady state. The encoders read the bank's reference joint
//    position at the robot phase, and the reference velocity scaled by the robot's own playback
//    scale (dphi_r/dt / f_nom, equal to s_omega (1 + delta) once the robot has caught up).
//  * Figures per rule: circular human-clock phase error e = wrap(phi_h - phi_d) of the delivered
//    frame (MAE over the run and over the last --steady-window seconds), final reference lag
//    Phi_h - phi_d unwrapped (it counts whole cycles of drift), settling time into +-5 deg,
//    FC-reset jumps in the first 2 s ("onset") and later, backward jumps, max |delta|, the share of
//    saturated steps, the robot's true lag behind the delivered reference at the end, and the
//    0-2 s hip RMSE between the robot and the delivered reference (what a jump costs the robot).
//
// Exit status: 0 when every check passes; 1 on bad options or data; 2 when a check fails. The
// checks: no step() returned an error; HCA never jumped; every rule but FC reset moved its cursor
// forward with |delta| <= b; and (unless --no-check) HCA's human-clock MAE is at least 1 deg below
// RRC's and FC continuation's. That last comparison is this scenario's claim, not a law: with no
// offset and no robot lag, FC is already exact and HCA only matches it.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "phasesync/io/motion_family.hpp"
#include "phasesync/io/source_gait.hpp"
#include "phasesync/phasesync.hpp"

#ifndef PHASESYNC_DATA_DIR
#define PHASESYNC_DATA_DIR "data"
#endif

namespace {

using S = double;
using namespace phasesync;

enum class LagModel { FirstOrder, LowPass, Delay };

struct Options {
  std::string gait_csv = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";
  int variant = 0;
  double duration_s = 30.0;
  double offset_cycles = 0.2;
  double cadence = 1.0;
  double cadence_step_to = 1.15;
  double cadence_step_at_s = 10.0;
  std::string lag_model = "delay";
  double tau_s = 0.15;
  int delay_steps = 6;
  double kh = paper::kHcaHumanGain;
  double kr = paper::kHcaRobotGain;
  double krrc = paper::kRrcGain;
  double bound_rrc = paper::kBoundAccAndKinematic;  // b = 0.25 for RRC in the kinematic test
  double bound_hca = paper::kBoundWfcDynamics;      // b = 0.10 for HCA
  double phase_noise_deg = 0.0;
  unsigned seed = 1;
  double steady_window_s = 10.0;
  double settle_band_deg = 5.0;
  double onset_window_s = 2.0;
  bool check = true;
  std::string json_path;
  std::string csv_path;
};

LagModel parse_lag_model(const std::string& s) {
  if (s == "lowpass") return LagModel::LowPass;
  if (s == "delay") return LagModel::Delay;
  return LagModel::FirstOrder;
}

// Kinematic robot phase model (see the header comment). State at sample time t_k: phase() and
// rate_scale(); advance() moves it to t_{k+1} along the reference delivered at step k.
class RobotPhaseModel {
 public:
  RobotPhaseModel(LagModel model, double tau_s, int delay_steps, double f_nom_hz, double dt_s,
                  double delivered0_cycles, double cadence0)
      : model_(model), tau_(tau_s), f_nom_(f_nom_hz), dt_(dt_s) {
    const double f_d = cadence0 * f_nom_;
    switch (model_) {
      case LagModel::FirstOrder:
        phase_ = delivered0_cycles;
        rate_scale_ = cadence0;
        break;
      case LagModel::LowPass:
        phase_ = delivered0_cycles - f_d * tau_;  // steady lag of a ramp through a low-pass
        rate_scale_ = cadence0;
        break;
      case LagModel::Delay:
        // history_[0] is phi_d(t_{k-N}); walking with the reference before t = 0.
        for (int j = delay_steps; j >= 0; --j) {
          history_.push_back({delivered0_cycles - j * f_d * dt_, cadence0});
        }
        phase_ = history_.front().phase;
        rate_scale_ = history_.front().rate_scale;
        break;
    }
  }

  double phase() const { return phase_; }
  double rate_scale() const { return rate_scale_; }

  // One control step: the reference starts at delivered_cycles (after any FC-reset assignment)
  // and advances at playback_scale * f_nom for dt.
  void advance(double delivered_cycles, double playback_scale) {
    const double f_d = playback_scale * f_nom_;
    const double decay = std::exp(-dt_ / tau_);
    const double delivered_next = delivered_cycles + f_d * dt_;
    switch (model_) {
      case LagModel::FirstOrder: {
        // e = phi_d - phi_r obeys de/dt = -e / tau.
        const double e = (delivered_cycles - phase_) * decay;
        phase_ = delivered_next - e;
        rate_scale_ = (f_d + e / tau_) / f_nom_;
        break;
      }
      case LagModel::LowPass: {
        // de/dt = f_d - e / tau.
        const double e = f_d * tau_ + (delivered_cycles - phase_ - f_d * tau_) * decay;
        phase_ = delivered_next - e;
        rate_scale_ = (e / tau_) / f_nom_;
        break;
      }
      case LagModel::Delay:
        history_.pop_front();
        history_.push_back({delivered_next, playback_scale});
        phase_ = history_.front().phase;
        rate_scale_ = history_.front().rate_scale;
        break;
    }
  }

 private:
  struct Sample {
    double phase;
    double rate_scale;
  };
  LagModel model_;
  double tau_;
  double f_nom_;
  double dt_;
  double phase_ = 0.0;
  double rate_scale_ = 1.0;
  std::deque<Sample> history_;
};

// One rule with its own synchronizer and robot, and the figures collected for it.
struct Lane {
  RateRule rule;
  double bound = 0.0;
  PhaseSynchronizer<S> sync;
  SynchronizerOutput<S> out;
  std::unique_ptr<RobotPhaseModel> robot;
  CircularErrorStats<S> error_all;
  CircularErrorStats<S> error_steady;
  CircularErrorStats<S> robot_error_steady;  // e_r bar, as the estimator saw it
  double hip_sq_sum = 0.0;
  long hip_samples = 0;
  long onset_jumps = 0;
  long later_jumps = 0;
  long backward_jumps = 0;
  long saturated_steps = 0;
  long errors = 0;
  long progression_violations = 0;
  double max_abs_delta = 0.0;
  double last_outside_band_s = -1.0;  // last time |e| exceeded the settle band
  double final_lag_cycles = 0.0;      // Phi_h - phi_d, unwrapped
  double final_robot_lag_cycles = 0.0;
  long steps = 0;

  double hip_rmse_deg() const {
    return hip_samples ? rad_to_deg(std::sqrt(hip_sq_sum / double(hip_samples))) : 0.0;
  }
  long jumps() const { return onset_jumps + later_jumps; }
};

// Values that would print as -0.000 print as 0.000.
double tidy(double v) {
  return std::fabs(v) < 5e-4 ? 0.0 : v;
}

std::string settle_text(const Lane& l, double duration_s, double dt) {
  if (l.last_outside_band_s >= duration_s - dt) return "never";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", l.last_outside_band_s < 0 ? 0.0 : l.last_outside_band_s);
  return buf;
}

double settle_value(const Lane& l, double duration_s, double dt) {
  if (l.last_outside_band_s >= duration_s - dt) return -1.0;
  return l.last_outside_band_s < 0 ? 0.0 : l.last_outside_band_s;
}

void print_table(const std::vector<std::unique_ptr<Lane>>& lanes, const Options& o, double dt) {
  char steady[16], settle[16];
  std::snprintf(steady, sizeof steady, "last %.0f s", o.steady_window_s);
  std::snprintf(settle, sizeof settle, "s, %.0f deg", o.settle_band_deg);
  std::printf("| %-8s | %9s | %10s | %9s | %10s | %5s | %5s | %8s | %9s | %5s | %9s | %9s |\n",
              "rule", "phase MAE", "steady MAE", "final lag", "settle", "onset", "later",
              "backward", "max delta", "sat.", "robot lag", "hip RMSE");
  std::printf("| %-8s | %9s | %10s | %9s | %10s | %5s | %5s | %8s | %9s | %5s | %9s | %9s |\n", "",
              "deg", steady, "cycles", settle, "jumps", "jumps", "jumps", "", "%", "cycles",
              "0-2 s deg");
  std::printf(
      "|----------|-----------|------------|-----------|------------|-------|-------|"
      "----------|-----------|-------|-----------|-----------|\n");
  for (const auto& lp : lanes) {
    const Lane& l = *lp;
    std::printf(
        "| %-8s | %9.2f | %10.2f | %9.3f | %10s | %5ld | %5ld | %8ld | %9.3f | %5.1f | "
        "%9.3f | %9.2f |\n",
        to_string(l.rule), l.error_all.mae_deg(), l.error_steady.mae_deg(),
        tidy(l.final_lag_cycles), settle_text(l, o.duration_s, dt).c_str(), l.onset_jumps,
        l.later_jumps, l.backward_jumps, l.max_abs_delta,
        l.steps ? 100.0 * double(l.saturated_steps) / double(l.steps) : 0.0,
        tidy(l.final_robot_lag_cycles), l.hip_rmse_deg());
  }
}

bool write_json(const std::string& path, const std::vector<std::unique_ptr<Lane>>& lanes,
                const Options& o, double dt, const std::vector<std::string>& failures) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  std::fprintf(f, "{\n  \"config\": {\n");
  std::fprintf(f, "    \"gait_csv\": \"%s\",\n    \"variant\": %d,\n", o.gait_csv.c_str(),
               o.variant);
  std::fprintf(f, "    \"rate_hz\": %.17g,\n    \"duration_s\": %.17g,\n", 1.0 / dt, o.duration_s);
  std::fprintf(f, "    \"offset_cycles\": %.17g,\n    \"cadence\": %.17g,\n", o.offset_cycles,
               o.cadence);
  std::fprintf(f, "    \"cadence_step_to\": %.17g,\n    \"cadence_step_at_s\": %.17g,\n",
               o.cadence_step_to, o.cadence_step_at_s);
  std::fprintf(f, "    \"lag_model\": \"%s\",\n    \"tau_s\": %.17g,\n    \"delay_steps\": %d,\n",
               o.lag_model.c_str(), o.tau_s, o.delay_steps);
  std::fprintf(f, "    \"kh\": %.17g,\n    \"kr\": %.17g,\n    \"krrc\": %.17g,\n", o.kh, o.kr,
               o.krrc);
  std::fprintf(f, "    \"bound_rrc\": %.17g,\n    \"bound_hca\": %.17g,\n", o.bound_rrc,
               o.bound_hca);
  std::fprintf(f, "    \"phase_noise_deg\": %.17g,\n    \"seed\": %u,\n", o.phase_noise_deg,
               o.seed);
  std::fprintf(f, "    \"steady_window_s\": %.17g,\n    \"settle_band_deg\": %.17g,\n",
               o.steady_window_s, o.settle_band_deg);
  std::fprintf(f, "    \"onset_window_s\": %.17g\n  },\n  \"rules\": [\n", o.onset_window_s);
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const Lane& l = *lanes[i];
    std::fprintf(f, "    {\"rule\": \"%s\", \"bound\": %.17g, ", to_string(l.rule), l.bound);
    std::fprintf(f, "\"phase_mae_deg\": %.17g, \"phase_rmse_deg\": %.17g, ", l.error_all.mae_deg(),
                 l.error_all.rmse_deg());
    std::fprintf(f, "\"steady_mae_deg\": %.17g, \"final_lag_cycles\": %.17g, ",
                 l.error_steady.mae_deg(), l.final_lag_cycles);
    std::fprintf(f, "\"settle_time_s\": %.17g, ", settle_value(l, o.duration_s, dt));
    std::fprintf(f, "\"onset_jumps\": %ld, \"later_jumps\": %ld, \"backward_jumps\": %ld, ",
                 l.onset_jumps, l.later_jumps, l.backward_jumps);
    std::fprintf(f, "\"max_abs_delta\": %.17g, \"saturated_steps\": %ld, \"steps\": %ld, ",
                 l.max_abs_delta, l.saturated_steps, l.steps);
    std::fprintf(f, "\"steady_mean_filtered_robot_error_cycles\": %.17g, ",
                 l.robot_error_steady.mean_cycles());
    std::fprintf(f, "\"final_robot_lag_cycles\": %.17g, \"hip_rmse_0_2s_deg\": %.17g, ",
                 l.final_robot_lag_cycles, l.hip_rmse_deg());
    std::fprintf(f, "\"step_errors\": %ld}%s\n", l.errors, i + 1 < lanes.size() ? "," : "");
  }
  std::fprintf(f, "  ],\n  \"checks_passed\": %s,\n  \"failures\": [",
               failures.empty() ? "true" : "false");
  for (std::size_t i = 0; i < failures.size(); ++i) {
    std::fprintf(f, "%s\"%s\"", i ? ", " : "", failures[i].c_str());
  }
  std::fprintf(f, "]\n}\n");
  return std::fclose(f) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "Kinematic signal test (PhaseSync-Exo VI-C): FC continuation, FC reset, RRC and HCA side by "
      "side on one human clock with an initial offset and a cadence step, each driving a "
      "kinematic robot that follows its delivered reference with a lag."};
  app.add_option("--gait-csv", o.gait_csv, "Source gait CSV")
      ->type_name("FILE")
      ->capture_default_str();
  app.add_option("--variant", o.variant, "Amplitude variant of the paper bank (0-16)")
      ->capture_default_str()
      ->check(CLI::Range(0, paper::kNumAmplitudeVariants - 1));
  app.add_option("--duration", o.duration_s, "Simulated time, s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--offset", o.offset_cycles, "Initial human-minus-reference phase, cycles")
      ->capture_default_str();
  app.add_option("--cadence", o.cadence, "Initial cadence scale s_omega")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--cadence-step-to", o.cadence_step_to, "Cadence scale after the step")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--cadence-step-at", o.cadence_step_at_s, "Time of the cadence step, s")
      ->capture_default_str();
  app.add_option("--lag-model", o.lag_model, "Robot phase model: first-order, lowpass or delay")
      ->type_name("MODEL")
      ->capture_default_str()
      ->check(CLI::IsMember({"first-order", "lowpass", "delay"}));
  app.add_option("--tau", o.tau_s, "Time constant of the first-order and lowpass models, s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--delay-steps", o.delay_steps, "Delay of the delay model, control steps")
      ->capture_default_str()
      ->check(CLI::Range(0, 600));
  app.add_option("--kh", o.kh, "HCA human gain k_h (Eq. 5)")->capture_default_str();
  app.add_option("--kr", o.kr, "HCA robot gain k_r (Eq. 5)")->capture_default_str();
  app.add_option("--krrc", o.krrc, "RRC gain (Eq. 1)")->capture_default_str();
  app.add_option("--bound-rrc", o.bound_rrc, "RRC bound b")->capture_default_str();
  app.add_option("--bound-hca", o.bound_hca, "HCA bound b")->capture_default_str();
  app.add_option("--phase-noise-deg", o.phase_noise_deg,
                 "SD of Gaussian noise on the human phase given to the synchronizers, deg")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--seed", o.seed, "Seed of the phase noise")->capture_default_str();
  app.add_option("--steady-window", o.steady_window_s, "Window of the steady MAE (end), s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--settle-band-deg", o.settle_band_deg, "Band of the settling time, deg")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--check,!--no-check", o.check,
               "Also require HCA's phase MAE to be at least 1 deg below RRC's and FC's");
  app.add_option("--json", o.json_path, "Write the summary as JSON to this file")
      ->type_name("FILE");
  app.add_option("--csv", o.csv_path, "Write the time series as CSV to this file")
      ->type_name("FILE");
  CLI11_PARSE(app, argc, argv);
  const LagModel lag_model = parse_lag_model(o.lag_model);

  // --- Set-up (allocates; not real-time) ---------------------------------------------------------
  auto bank = std::make_unique<PaperMotionBank<S>>();  // ~1 MB: not on the stack
  std::string error;
  if (!load_paper_motion_bank(o.gait_csv, *bank, &error)) {
    std::fprintf(stderr, "error: %s\n", error.c_str());
    return 1;
  }
  const MotionBankView<S> view = bank->view();
  const int n = view.frames_per_cycle();
  const double f_nom = view.nominal_cycle_frequency_hz();
  const double dt = 1.0 / paper::kControlRateHz;
  const long steps = std::lround(o.duration_s / dt);

  std::vector<std::unique_ptr<Lane>> lanes;
  for (RateRule rule : {RateRule::FixedClock, RateRule::FixedClockReset, RateRule::RobotRelative,
                        RateRule::HumanClockAnchored}) {
    auto lane = std::make_unique<Lane>();
    lane->rule = rule;
    SynchronizerConfig<S> cfg;
    cfg.rate.rule = rule;
    cfg.rate.human_gain = o.kh;
    cfg.rate.robot_gain = o.kr;
    cfg.rate.rrc_gain = o.krrc;
    cfg.rate.bound = rule == RateRule::HumanClockAnchored ? o.bound_hca : o.bound_rrc;
    cfg.initial_phase_cycles = 0.0;
    cfg.initial_cadence_scale = o.cadence;
    lane->bound = (rule == RateRule::RobotRelative || rule == RateRule::HumanClockAnchored)
                      ? cfg.rate.bound
                      : 0.0;
    if (const Validation v = PhaseSynchronizer<S>::validate(view, cfg); !v) {
      std::fprintf(stderr, "error: %s configuration: %s\n", to_string(rule), v.message);
      return 1;
    }
    lane->sync.init(view, cfg);
    lane->robot = std::make_unique<RobotPhaseModel>(lag_model, o.tau_s, o.delay_steps, f_nom, dt,
                                                    cfg.initial_phase_cycles, o.cadence);
    lanes.push_back(std::move(lane));
  }

  std::ofstream csv;
  if (!o.csv_path.empty()) {
    csv.open(o.csv_path);
    if (!csv) {
      std::fprintf(stderr, "error: cannot write %s\n", o.csv_path.c_str());
      return 1;
    }
    csv << "t_s,cadence_scale,human_phase";
    for (const auto& l : lanes) {
      const std::string r = to_string(l->rule);
      csv << ',' << r << "_delivered_phase," << r << "_human_error_cycles," << r
          << "_filtered_robot_error_cycles," << r << "_delta," << r << "_robot_phase," << r
          << "_jumped";
    }
    csv << '\n';
    csv.precision(9);
  }

  // --- The run
  // ------------------------------------------------------------------------------------
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, deg_to_cycles(o.phase_noise_deg));
  double human_unwrapped = o.offset_cycles;
  const int hips[2] = {joint_index(JointGroup::Hip, Side::Left),
                       joint_index(JointGroup::Hip, Side::Right)};
  for (long k = 0; k < steps; ++k) {
    const double t = double(k) * dt;
    const double cadence = t + 1e-9 < o.cadence_step_at_s ? o.cadence : o.cadence_step_to;
    const double measured = human_unwrapped + (o.phase_noise_deg > 0 ? noise(rng) : 0.0);
    const bool steady = t >= o.duration_s - o.steady_window_s - 1e-9;
    if (csv) csv << t << ',' << cadence << ',' << wrap_unit_cycles(human_unwrapped);

    for (auto& lp : lanes) {
      Lane& l = *lp;
      SynchronizerInput<S> in;
      in.human_phase_cycles = wrap_unit_cycles(measured);
      in.cadence_scale = cadence;
      in.variant = o.variant;
      in.dt_s = dt;
      const double robot_phase = l.robot->phase();
      interpolate_joints(view, o.variant, wrap_unit_cycles(robot_phase) * S(n),
                         l.robot->rate_scale(), in.joint_position_rad, in.joint_velocity_radps);
      const Result r = l.sync.step(in, l.out);
      if (is_error(r)) {  // cannot happen with these inputs; counted and checked below
        ++l.errors;
        continue;
      }
      const SynchronizerOutput<S>& out = l.out;
      ++l.steps;
      const double delivered = out.current.cursor.unwrapped_frames(n) / n;
      const double next = out.next_cursor.unwrapped_frames(n) / n;
      const double e = circular_difference_cycles(human_unwrapped, delivered);
      l.error_all.add_error(e);
      if (steady) {
        l.error_steady.add_error(e);
        l.robot_error_steady.add_error(out.filtered_robot_error_cycles);
      }
      if (std::fabs(cycles_to_deg(e)) > o.settle_band_deg) l.last_outside_band_s = t;
      if (out.jumped) {
        ++(t < o.onset_window_s ? l.onset_jumps : l.later_jumps);
        if (out.jump_cycles < 0) ++l.backward_jumps;
      }
      if (out.saturated) ++l.saturated_steps;
      l.max_abs_delta = std::max(l.max_abs_delta, std::fabs(double(out.delta)));
      if (l.rule != RateRule::FixedClockReset &&
          (!(next > delivered) || std::fabs(double(out.delta)) > l.bound + 1e-12)) {
        ++l.progression_violations;
      }
      if (t < o.onset_window_s) {
        for (int j : hips) {
          const double d = in.joint_position_rad[j] - out.current.joint_position_rad[j];
          l.hip_sq_sum += d * d;
          ++l.hip_samples;
        }
      }
      l.final_lag_cycles = human_unwrapped - delivered;
      l.final_robot_lag_cycles = delivered - robot_phase;
      if (csv) {
        csv << ',' << out.delivered_phase_cycles << ',' << out.human_error_cycles << ','
            << out.filtered_robot_error_cycles << ',' << out.delta << ','
            << wrap_unit_cycles(robot_phase) << ',' << (out.jumped ? 1 : 0);
      }
      l.robot->advance(delivered, out.playback_scale);
    }
    if (csv) csv << '\n';
    human_unwrapped += cadence * f_nom * dt;
  }

  // --- Report
  // --------------------------------------------------------------------------------------
  static const char* const kModelText[] = {"first-order, dphi_r/dt = f_d + (phi_d - phi_r)/tau",
                                           "lowpass, dphi_r/dt = (phi_d - phi_r)/tau",
                                           "delay, phi_r(t) = phi_d(t - N dt)"};
  std::printf(
      "Kinematic signal test (PhaseSync-Exo VI-C), bank variant %d, %d frames/cycle, "
      "%.0f Hz, %.1f s\n",
      o.variant, n, 1.0 / dt, o.duration_s);
  std::printf(
      "  human clock : offset %+.3f cycle, s_omega %.3f -> %.3f at t = %.1f s, noise %.2f "
      "deg SD\n",
      o.offset_cycles, o.cadence, o.cadence_step_to, o.cadence_step_at_s, o.phase_noise_deg);
  std::printf("  robot       : %s", kModelText[static_cast<int>(lag_model)]);
  if (lag_model == LagModel::Delay) {
    std::printf(", N = %d (%.0f ms)\n", o.delay_steps, 1000.0 * o.delay_steps * dt);
  } else {
    std::printf(", tau = %.3f s\n", o.tau_s);
  }
  std::printf(
      "  rules       : FC; FC reset (threshold 1 frame); RRC k = %.2f, b = %.2f; HCA k_h = "
      "%.2f, k_r = %.2f, b = %.2f\n\n",
      o.krrc, o.bound_rrc, o.kh, o.kr, o.bound_hca);
  print_table(lanes, o, dt);
  std::printf(
      "\nphase MAE: circular |wrap(phi_h - phi_d)| of the delivered frame; final lag: unwrapped "
      "phi_h - phi_d at the end\n(whole cycles = drift); settle: time after which |error| stays "
      "within the band; onset: jumps in the first %.0f s;\nrobot lag: delivered minus true robot "
      "phase at the end; hip RMSE: robot vs delivered hip angles, first %.0f s.\n",
      o.onset_window_s, o.onset_window_s);

  const Lane& fc = *lanes[0];
  const Lane& rrc = *lanes[2];
  const Lane& hca = *lanes[3];
  if (std::fabs(rrc.robot_error_steady.mean_cycles()) < 1e-3) {
    std::printf(
        "note: the robot has no steady lag in this model (filtered robot error %.4f "
        "cycle), so RRC behaves as FC;\n      try --lag-model delay or lowpass to see "
        "RRC drift.\n",
        rrc.robot_error_steady.mean_cycles());
  }

  std::vector<std::string> failures;
  for (const auto& lp : lanes) {
    if (lp->errors > 0) {
      failures.push_back(std::string(to_string(lp->rule)) + ": step() returned an error " +
                         std::to_string(lp->errors) + " times");
    }
    if (lp->progression_violations > 0) {
      failures.push_back(std::string(to_string(lp->rule)) +
                         ": cursor did not advance within (1 +- b) " +
                         std::to_string(lp->progression_violations) + " times");
    }
  }
  if (hca.jumps() > 0) failures.push_back("HCA: reference jumped");
  // A margin keeps rounding noise (~1e-11 deg when every rule is exact) from counting as a win.
  constexpr double kMarginDeg = 1.0;
  if (o.check && !(hca.error_all.mae_deg() + kMarginDeg <= rrc.error_all.mae_deg() &&
                   hca.error_all.mae_deg() + kMarginDeg <= fc.error_all.mae_deg())) {
    failures.push_back(
        "HCA phase MAE is not at least 1 deg below RRC's and FC's (use --no-check "
        "when exploring scenarios where it need not be)");
  }
  if (!o.json_path.empty() && !write_json(o.json_path, lanes, o, dt, failures)) {
    std::fprintf(stderr, "error: cannot write %s\n", o.json_path.c_str());
    return 1;
  }
  for (const std::string& f : failures) std::fprintf(stderr, "CHECK FAILED: %s\n", f.c_str());
  if (!failures.empty()) return 2;
  std::printf("checks passed: no step errors, forward progression, HCA without jumps%s\n",
              o.check ? ", HCA phase MAE >= 1 deg below RRC and FC" : "");
  return 0;
}
