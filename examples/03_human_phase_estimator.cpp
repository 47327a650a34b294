// 03_human_phase_estimator: the human-phase estimator (docs/human-phase.md; include/phasesync/
// human_phase_estimator.hpp, docs/human-phase.md) against the true clock on synthetic gait, a plain
// time-based estimate beside it, and HCA (Section VI-C) fed with the estimated versus the true
// phi_h.
//
// Scenario (every figure is an option, see --help):
//  * Human: the paper bank's left hip curve (variant --variant) played at a true unwrapped phase
//    Phi(t), dPhi/dt = s(t) f_nom, f_nom = 60/62 Hz. s(t) is a list of segments: 1.0 for --segment
//    seconds, then 0.9, 1.0, 1.1, 1.0, 1.3, 1.0 (cadence steps to 0.9x, 1.1x and 1.3x of nominal,
//    each from and back to 1.0), then a stop of --stop seconds (hip held at its last angle, phase
//    frozen), then 1.0 again ("go"). The hip angle gets Gaussian noise (--noise-deg, fixed seed);
//    the thigh angular velocity (the reference hip velocity at the current cadence, with
//    --gyro-noise-degps noise) is given to the estimator with --use-gyro.
//  * Figures: phase RMSE (% of the cycle) over valid samples, over all of them and in steady state
//    (more than --settle-window s after every event); share of walking time valid; convergence
//    time after every event (start, each cadence step, go): the time after which the estimate is
//    valid and within --band-pct of the true phase until the next event. The same for a time-based
//    estimate: phase = phi_event + (t - t_event) / T_last, from the last upward crossing of the hip
//    through its running mean and the last cycle duration (phi_event from the bank's curve).
//  * HCA: two PhaseSynchronizer (HCA, b = 0.10) lanes, each with a kinematic first-order robot
//    (dphi_r/dt = f_d + (phi_d - phi_r) / tau, as example 01), one fed the true phi_h and s, one
//    the estimate (valid flag, cadence); human-clock MAE |wrap(Phi - phi_d)| while walking.
//
// Exit status: 0 when the checks pass; 1 on bad options or data; 2 when a check fails. Checks: no
// estimator or synchronizer step returned an error, every event converged, steady phase RMSE
// below --max-rmse-pct, no HCA reference jump.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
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

struct Options {
  std::string gait_csv = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";
  int variant = 0;
  double segment_s = 20.0;
  double stop_s = 5.0;
  double noise_deg = 0.5;
  double gyro_noise_degps = 2.0;
  bool use_gyro = false;
  unsigned seed = 1;
  double band_pct = 5.0;
  double settle_window_s = 8.0;
  double max_rmse_pct = 3.0;
  double tau_s = 0.15;
  std::string json_path;
  std::string csv_path;
};

struct Segment {
  double cadence;  // 0 = stop
  double duration_s;
  const char* event;
};

// Convergence of one estimate after one event: last time it was invalid or outside the band.
struct EventStats {
  const char* name = "";
  double start_s = 0.0;
  double end_s = 0.0;
  double last_bad_s = -1.0;
  bool walking = true;
  double convergence_s() const {
    if (!walking) return 0.0;
    if (last_bad_s < 0.0) return 0.0;
    if (last_bad_s >= end_s - 1e-9) return -1.0;  // never converged
    return last_bad_s - start_s;
  }
};

struct Lane {  // one phase estimate
  const char* name;
  CircularErrorStats<S> all, steady;
  long walking_steps = 0, valid_steps = 0;
  std::vector<EventStats> events;
  double valid_pct() const { return walking_steps ? 100.0 * valid_steps / walking_steps : 0.0; }
};

// Plain time-based estimate: last upward mean crossing of the hip plus the last cycle duration.
class TimeBasedEstimate {
 public:
  TimeBasedEstimate(double event_phase, double time_constant_s)
      : event_phase_(event_phase), tau_(time_constant_s) {}
  void step(double theta, double t, double dt) {
    if (!started_) {
      started_ = true;
      mean_ = theta;
    }
    mean_ += (1.0 - std::exp(-dt / tau_)) * (theta - mean_);
    const double x = theta - mean_;
    var_ += (1.0 - std::exp(-dt / tau_)) * (x * x - var_);
    const double h = 0.3 * std::sqrt(2.0 * var_);
    if (x < -h) armed_ = true;
    if (armed_ && last_x_ < 0.0 && x >= 0.0) {
      const double tc = t - dt + dt * (-last_x_ / (x - last_x_));
      if (events_ > 0) period_ = tc - last_event_;
      last_event_ = tc;
      ++events_;
      armed_ = false;
    }
    last_x_ = x;
    valid_ = events_ >= 2 && period_ > 0.0 && (t - last_event_) < 2.0 * period_;
    if (valid_) {
      phase_ = wrap_unit_cycles(event_phase_ + std::min((t - last_event_) / period_, 0.999));
    }
  }
  void reset() {
    started_ = false;
    armed_ = false;
    events_ = 0;
    var_ = 0.0;
  }
  bool valid() const { return valid_; }
  double phase() const { return phase_; }

 private:
  double event_phase_, tau_;
  bool started_ = false, armed_ = false, valid_ = false;
  double mean_ = 0.0, var_ = 0.0, last_x_ = 0.0, last_event_ = 0.0, period_ = 0.0, phase_ = 0.0;
  int events_ = 0;
};

// First-order kinematic robot of example 01, integrated exactly over a step.
struct Robot {
  double phase = 0.0, rate_scale = 1.0;
  void advance(double delivered, double playback, double f_nom, double dt, double tau) {
    const double f_d = playback * f_nom;
    const double e = (delivered - phase) * std::exp(-dt / tau);
    phase = delivered + f_d * dt - e;
    rate_scale = (f_d + e / tau) / f_nom;
  }
};

struct HcaLane {
  const char* name;
  PhaseSynchronizer<S> sync;
  SynchronizerOutput<S> out;
  Robot robot;
  CircularErrorStats<S> all, steady;
  long errors = 0, unavailable = 0;
};

void print_lane(const Lane& l) {
  std::printf("| %-11s | %9.3f | %10.3f | %7.1f |", l.name, 100.0 * l.all.rmse_cycles(),
              100.0 * l.steady.rmse_cycles(), l.valid_pct());
  for (const EventStats& e : l.events) {
    if (!e.walking) continue;
    const double c = e.convergence_s();
    if (c < 0) {
      std::printf(" %9s |", "never");
    } else {
      std::printf(" %9.2f |", c);
    }
  }
  std::printf("\n");
}

void add_options(CLI::App& app, Options& o) {
  app.add_option("--gait-csv", o.gait_csv, "Source gait CSV")
      ->type_name("FILE")
      ->capture_default_str();
  app.add_option("--variant", o.variant, "Amplitude variant of the paper bank (0-16)")
      ->capture_default_str()
      ->check(CLI::Range(0, paper::kNumAmplitudeVariants - 1));
  app.add_option("--segment", o.segment_s, "Duration of each cadence segment, s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--stop", o.stop_s, "Duration of the stop, s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--noise-deg", o.noise_deg, "SD of Gaussian noise on the hip angle, deg")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--gyro-noise-degps", o.gyro_noise_degps, "SD of gyro noise, deg/s")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--use-gyro", o.use_gyro, "Give the thigh angular velocity to the estimator");
  app.add_option("--seed", o.seed, "Noise seed")->capture_default_str();
  app.add_option("--band-pct", o.band_pct, "Convergence band, % of the cycle")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--settle-window", o.settle_window_s,
                 "Samples this long after an event are left out of the steady RMSE, s")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-rmse-pct", o.max_rmse_pct, "Check: steady phase RMSE bound, % of cycle")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--tau", o.tau_s, "Time constant of the kinematic robot, s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--json", o.json_path, "Write the summary as JSON to this file")
      ->type_name("FILE");
  app.add_option("--csv", o.csv_path, "Write the time series as CSV to this file")
      ->type_name("FILE");
}

// Reference phase of the upward mean crossing of the hip (the time-based estimate's event).
double upward_crossing_phase(const MotionBankView<S>& view, int variant, int hip) {
  const int n = view.frames_per_cycle();
  double event_phase = 0.0;
  double mean = 0.0;
  for (int i = 0; i < n; ++i) mean += view.frame(variant, i).joint_position_rad[hip];
  mean /= n;
  for (int i = 0; i < n; ++i) {
    const double a = view.frame(variant, i).joint_position_rad[hip] - mean;
    const double b = view.frame(variant, (i + 1) % n).joint_position_rad[hip] - mean;
    if (a < 0.0 && b >= 0.0) event_phase = (i + (-a / (b - a))) / n;
  }
  return event_phase;
}

// Everything a run needs: the bank, the estimator and its time-based neighbour, the profile, the
// two estimate lanes and the two HCA lanes.
struct Scenario {
  std::unique_ptr<PaperMotionBank<S>> bank;
  MotionBankView<S> view;
  int n = 0;
  double f_nom = 0.0;
  double dt = 1.0 / paper::kControlRateHz;
  int hip = index(Joint::LeftHip);
  HumanPhaseEstimator<S> estimator;
  std::unique_ptr<TimeBasedEstimate> time_based;
  std::vector<Segment> segments;
  Lane est{"estimator", {}, {}, 0, 0, {}};
  Lane tb{"time-based", {}, {}, 0, 0, {}};
  double duration = 0.0;
  std::vector<std::unique_ptr<HcaLane>> hca;
  long estimator_errors = 0;
};

// The profile of the header comment and the events both estimate lanes are scored on.
void set_up_profile(const Options& o, Scenario& sc) {
  sc.segments = {
      {1.0, o.segment_s, "start"},   {0.9, o.segment_s, "to 0.9x"}, {1.0, o.segment_s, "to 1.0x"},
      {1.1, o.segment_s, "to 1.1x"}, {1.0, o.segment_s, "to 1.0x"}, {1.3, o.segment_s, "to 1.3x"},
      {1.0, o.segment_s, "to 1.0x"}, {0.0, o.stop_s, "stop"},       {1.0, o.segment_s, "go"}};
  double t_acc = 0.0;
  for (const Segment& sg : sc.segments) {
    EventStats e;
    e.name = sg.event;
    e.start_s = t_acc;
    t_acc += sg.duration_s;
    e.end_s = t_acc;
    e.walking = sg.cadence > 0.0;
    sc.est.events.push_back(e);
    sc.tb.events.push_back(e);
  }
  sc.duration = t_acc;
}

// Set-up (allocates; not real-time). Prints the reason and returns false on bad data or options.
bool set_up(const Options& o, Scenario& sc) {
  sc.bank = std::make_unique<PaperMotionBank<S>>();  // ~1 MB: not on the stack
  std::string error;
  if (!load_paper_motion_bank(o.gait_csv, *sc.bank, &error)) {
    std::fprintf(stderr, "error: %s\n", error.c_str());
    return false;
  }
  sc.view = sc.bank->view();
  sc.n = sc.view.frames_per_cycle();
  sc.f_nom = sc.view.nominal_cycle_frequency_hz();
  HumanPhaseEstimatorConfig<S> hcfg;
  hcfg.nominal_frequency_hz = sc.f_nom;
  hcfg.reference_fundamental_phase_cycles = reference_fundamental_phase_cycles(sc.view, o.variant);
  if (const Result r = sc.estimator.configure(hcfg); is_error(r)) {
    std::fprintf(stderr, "error: estimator configuration: %s\n", hcfg.validate().message);
    return false;
  }
  sc.time_based = std::make_unique<TimeBasedEstimate>(
      upward_crossing_phase(sc.view, o.variant, sc.hip), hcfg.normalizer_time_constant_s);
  set_up_profile(o, sc);
  for (const char* name : {"true phi_h", "estimated"}) {
    auto l = std::make_unique<HcaLane>();
    l->name = name;
    SynchronizerConfig<S> cfg;
    cfg.rate.rule = RateRule::HumanClockAnchored;
    cfg.rate.bound = paper::kBoundWfcDynamics;
    if (const Result r = l->sync.init(sc.view, cfg); is_error(r)) {
      std::fprintf(stderr, "error: synchronizer: %s\n", to_string(r));
      return false;
    }
    sc.hca.push_back(std::move(l));
  }
  return true;
}

// Both estimates against the true phase at one walking step: validity, RMSE, convergence.
void score_estimates(const Options& o, Scenario& sc, std::size_t seg, double t, bool steady,
                     double phase_true, const HumanPhaseEstimatorOutput<S>& out) {
  struct {
    Lane& lane;
    bool valid;
    double phase;
  } lanes[2] = {{sc.est, out.valid, out.phase_cycles},
                {sc.tb, sc.time_based->valid(), sc.time_based->phase()}};
  for (auto& l : lanes) {
    ++l.lane.walking_steps;
    const double err = circular_difference_cycles(l.phase, wrap_unit_cycles(phase_true));
    if (l.valid) {
      ++l.lane.valid_steps;
      l.lane.all.add_error(err);
      if (steady) l.lane.steady.add_error(err);
    }
    if (!l.valid || std::fabs(err) > o.band_pct / 100.0) l.lane.events[seg].last_bad_s = t;
  }
}

// The HCA lanes at one step: one fed the true phi_h and cadence, one the estimate.
void step_hca(const Options& o, Scenario& sc, double s, bool walking, bool steady,
              double phase_true, const HumanPhaseEstimatorOutput<S>& out) {
  for (std::size_t i = 0; i < sc.hca.size(); ++i) {
    HcaLane& l = *sc.hca[i];
    SynchronizerInput<S> si;
    if (i == 0) {
      si.human_phase_cycles = wrap_unit_cycles(phase_true);
      si.human_phase_valid = walking;
      si.cadence_scale = walking ? s : 1.0;
    } else {
      si.human_phase_cycles = out.phase_cycles;
      si.human_phase_valid = out.valid;
      si.cadence_scale = out.cadence_scale;
    }
    si.variant = o.variant;
    si.dt_s = sc.dt;
    interpolate_joints(sc.view, o.variant, wrap_unit_cycles(l.robot.phase) * S(sc.n),
                       l.robot.rate_scale, si.joint_position_rad, si.joint_velocity_radps);
    const Result r = l.sync.step(si, l.out);
    if (is_error(r)) {
      ++l.errors;
      continue;
    }
    if (r == Result::HumanPhaseUnavailable) ++l.unavailable;
    const double delivered = l.out.current.cursor.unwrapped_frames(sc.n) / sc.n;
    if (walking) {
      const double e = circular_difference_cycles(phase_true, delivered);
      l.all.add_error(e);
      if (steady) l.steady.add_error(e);
    }
    l.robot.advance(delivered, l.out.playback_scale, sc.f_nom, sc.dt, o.tau_s);
  }
}

void write_csv_row(std::FILE* csv, double t, double s, double phase_true, double hip_angle,
                   const HumanPhaseEstimatorOutput<S>& out, const TimeBasedEstimate& time_based) {
  std::fprintf(csv, "%.4f,%.3f,%.6f,%.6f,%.6f,%d,%d,%.6f,%.6f,%.3f,%.5f,%.6f,%d\n", t, s,
               wrap_unit_cycles(phase_true), hip_angle, out.phase_cycles, out.valid ? 1 : 0,
               static_cast<int>(out.diagnostics.mode), out.diagnostics.oscillator_phase_cycles,
               out.diagnostics.portrait_phase_cycles, out.diagnostics.blend_weight,
               out.cadence_scale, time_based.phase(), time_based.valid() ? 1 : 0);
}

// The run: the synthetic human, its noisy hip (and gyro), both estimates and both HCA lanes.
void run(const Options& o, Scenario& sc, std::FILE* csv) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> hip_noise(0.0, deg_to_rad(o.noise_deg));
  std::normal_distribution<double> gyro_noise(0.0, deg_to_rad(o.gyro_noise_degps));
  double phase_true = 0.0;  // unwrapped
  const double dt = sc.dt;
  const long steps = std::lround(sc.duration / dt);
  double held_hip = 0.0;
  std::size_t seg = 0;
  double seg_end = sc.segments[0].duration_s;
  for (long k = 0; k < steps; ++k) {
    const double t = double(k) * dt;
    while (seg + 1 < sc.segments.size() && t >= seg_end - 1e-9) {
      ++seg;
      seg_end += sc.segments[seg].duration_s;
    }
    const double s = sc.segments[seg].cadence;
    const bool walking = s > 0.0;
    JointVector<S> q, qd;
    interpolate_joints(sc.view, o.variant, wrap_unit_cycles(phase_true) * S(sc.n), s, q, qd);
    if (walking) held_hip = q[sc.hip];
    const double hip_angle = (walking ? q[sc.hip] : held_hip) + hip_noise(rng);
    const double gyro = (walking ? qd[sc.hip] : 0.0) + gyro_noise(rng);
    HumanPhaseEstimatorInput<S> in;
    in.hip_angle_rad = hip_angle;
    in.thigh_angular_velocity_radps = gyro;
    in.has_thigh_angular_velocity = o.use_gyro;
    in.dt_s = dt;
    HumanPhaseEstimatorOutput<S> out;
    if (is_error(sc.estimator.step(in, out))) ++sc.estimator_errors;
    sc.time_based->step(hip_angle, t, dt);
    if (csv) write_csv_row(csv, t, s, phase_true, hip_angle, out, *sc.time_based);
    const double since_event = t - sc.est.events[seg].start_s;
    const bool steady = walking && since_event >= o.settle_window_s;
    if (walking) score_estimates(o, sc, seg, t, steady, phase_true, out);
    step_hca(o, sc, s, walking, steady, phase_true, out);
    phase_true += s * sc.f_nom * dt;
  }
}

void print_report(const Options& o, const Scenario& sc) {
  std::printf(
      "Human-phase estimator vs the true clock: bank variant %d left hip, %.0f Hz, %.0f s, hip "
      "noise %.2f deg SD, gyro %s\n\n",
      o.variant, 1.0 / sc.dt, sc.duration, o.noise_deg, o.use_gyro ? "used" : "not used");
  std::printf("| %-11s | %9s | %10s | %7s |", "estimate", "RMSE", "steady", "valid");
  for (const EventStats& e : sc.est.events) {
    if (e.walking) std::printf(" %9s |", e.name);
  }
  std::printf("\n| %-11s | %9s | %10s | %7s |", "", "% cycle", "RMSE %", "% walk");
  for (const EventStats& e : sc.est.events) {
    if (e.walking) std::printf(" %9s |", "conv. s");
  }
  std::printf("\n|-------------|-----------|------------|---------|");
  for (const EventStats& e : sc.est.events) {
    if (e.walking) std::printf("-----------|");
  }
  std::printf("\n");
  print_lane(sc.est);
  print_lane(sc.tb);
  std::printf(
      "\nRMSE over valid walking samples; steady leaves out the first %.0f s after every event; "
      "conv.: time after the event\nfrom which the estimate stays valid and within %.1f %% of "
      "the true phase until the next event.\n\n",
      o.settle_window_s, o.band_pct);
  std::printf("HCA (b = %.2f) with a first-order kinematic robot (tau = %.2f s):\n",
              paper::kBoundWfcDynamics, o.tau_s);
  std::printf("| %-10s | %14s | %15s | %12s |\n", "phi_h", "human-clock MAE", "steady MAE",
              "unavailable");
  std::printf("| %-10s | %14s | %15s | %12s |\n", "", "deg", "deg", "steps");
  std::printf("|------------|----------------|-----------------|--------------|\n");
  for (const auto& l : sc.hca) {
    std::printf("| %-10s | %14.2f | %15.2f | %12ld |\n", l->name, l->all.mae_deg(),
                l->steady.mae_deg(), l->unavailable);
  }
}

std::vector<std::string> failed_checks(const Options& o, const Scenario& sc) {
  std::vector<std::string> failures;
  if (sc.estimator_errors) failures.push_back("estimator step() returned an error");
  for (const auto& l : sc.hca) {
    if (l->errors) failures.push_back(std::string("HCA ") + l->name + ": step() error");
    if (l->out.diagnostics.jumps) failures.push_back(std::string("HCA ") + l->name + ": jumped");
  }
  for (const EventStats& e : sc.est.events) {
    if (e.walking && e.convergence_s() < 0) {
      failures.push_back(std::string("estimator never converged after ") + e.name);
    }
  }
  if (!(100.0 * sc.est.steady.rmse_cycles() <= o.max_rmse_pct)) {
    failures.push_back("estimator steady phase RMSE above --max-rmse-pct");
  }
  return failures;
}

// The summary as JSON (the example's own small writer: the library examples depend on the
// library alone).
bool write_json(const Options& o, const Scenario& sc, bool checks_passed) {
  std::FILE* f = std::fopen(o.json_path.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "error: cannot write %s\n", o.json_path.c_str());
    return false;
  }
  std::fprintf(f, "{\n  \"config\": {\"variant\": %d, \"rate_hz\": %.17g, \"duration_s\": %.17g, ",
               o.variant, 1.0 / sc.dt, sc.duration);
  std::fprintf(f, "\"noise_deg\": %.17g, \"gyro_noise_degps\": %.17g, \"use_gyro\": %s, ",
               o.noise_deg, o.gyro_noise_degps, o.use_gyro ? "true" : "false");
  std::fprintf(f, "\"seed\": %u, \"band_pct\": %.17g, \"settle_window_s\": %.17g, ", o.seed,
               o.band_pct, o.settle_window_s);
  std::fprintf(f, "\"robot_tau_s\": %.17g},\n  \"estimates\": [\n", o.tau_s);
  const Lane* ls[2] = {&sc.est, &sc.tb};
  for (int i = 0; i < 2; ++i) {
    const Lane& l = *ls[i];
    std::fprintf(f, "    {\"name\": \"%s\", \"phase_rmse_pct\": %.17g, ", l.name,
                 100.0 * l.all.rmse_cycles());
    std::fprintf(f, "\"steady_phase_rmse_pct\": %.17g, \"valid_pct\": %.17g, \"events\": [",
                 100.0 * l.steady.rmse_cycles(), l.valid_pct());
    bool first = true;
    for (const EventStats& e : l.events) {
      if (!e.walking) continue;
      std::fprintf(f, "%s{\"event\": \"%s\", \"at_s\": %.17g, \"convergence_s\": %.17g}",
                   first ? "" : ", ", e.name, e.start_s, e.convergence_s());
      first = false;
    }
    std::fprintf(f, "]}%s\n", i == 0 ? "," : "");
  }
  std::fprintf(f, "  ],\n  \"hca\": [\n");
  for (std::size_t i = 0; i < sc.hca.size(); ++i) {
    const HcaLane& l = *sc.hca[i];
    std::fprintf(f,
                 "    {\"phi_h\": \"%s\", \"human_clock_mae_deg\": %.17g, \"steady_mae_deg\": "
                 "%.17g, \"unavailable_steps\": %ld}%s\n",
                 l.name, l.all.mae_deg(), l.steady.mae_deg(), l.unavailable,
                 i + 1 < sc.hca.size() ? "," : "");
  }
  std::fprintf(f, "  ],\n  \"checks_passed\": %s\n}\n", checks_passed ? "true" : "false");
  std::fclose(f);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "Human-phase estimator (issue 5) against the true clock on synthetic gait with cadence "
      "steps and stop-go, beside a time-based estimate, and HCA fed with estimated vs true phase."};
  add_options(app, o);
  CLI11_PARSE(app, argc, argv);
  Scenario sc;
  if (!set_up(o, sc)) return 1;
  std::FILE* csv = nullptr;
  if (!o.csv_path.empty()) {
    csv = std::fopen(o.csv_path.c_str(), "w");
    if (csv == nullptr) {
      std::fprintf(stderr, "error: cannot write %s\n", o.csv_path.c_str());
      return 1;
    }
    std::fprintf(csv,
                 "t_s,cadence_true,phase_true,hip_rad,phase_est,valid,mode,oscillator_phase,"
                 "portrait_phase,blend_weight,cadence_est,time_based_phase,time_based_valid\n");
  }
  run(o, sc, csv);
  if (csv) std::fclose(csv);
  print_report(o, sc);
  const std::vector<std::string> failures = failed_checks(o, sc);
  if (!o.json_path.empty() && !write_json(o, sc, failures.empty())) return 1;
  for (const std::string& m : failures) std::fprintf(stderr, "CHECK FAILED: %s\n", m.c_str());
  return failures.empty() ? 0 : 2;
}
