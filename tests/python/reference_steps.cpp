// The C++ side of tests/python/test_same_numbers.py: runs the library's objects on inputs read
// from stdin and prints every output as a C99 hex float (%a), so the Python bindings can be
// compared with the C++ API bit for bit. One command per block:
//   sync  f32|f64 RULE N     then N lines: phase valid age cadence variant q[6] qd[6] enc_age dt
//   robot f32|f64 N          then N lines: variant frame cycle playback q[6] qd[6]
//   human f32|f64 N          then N lines: hip dt thigh (thigh "nan" = none)
//   actor f32|f64 PATH N     then N lines: "R" (reset) or the observation
//   eq7 N                    then N lines: a[6]
// Numbers in are hex or decimal floats (strtod). Not part of the library: a test tool.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "phasesync/phasesync.hpp"
#include "phasesync_sim/physics/actuator.hpp"

using namespace phasesync;

namespace {

std::vector<double> numbers(const std::string& line) {
  std::istringstream in(line);
  std::vector<double> v;
  std::string tok;
  while (in >> tok) v.push_back(std::strtod(tok.c_str(), nullptr));
  return v;
}

void put(double v) {
  std::printf(" %a", v);
}

template <typename S>
void put_joints(const JointVector<S>& j) {
  for (int k = 0; k < kNumJoints; ++k) put(double(j[k]));
}

template <typename S>
const PaperMotionBank<S>& bank() {
  static PaperMotionBank<S>* b = [] {
    auto* p = new PaperMotionBank<S>();
    std::string error;
    if (!load_paper_motion_bank(std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv",
                                *p, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      std::exit(2);
    }
    return p;
  }();
  return *b;
}

RateRule rule_named(const std::string& name) {
  if (name == "FC") return RateRule::FixedClock;
  if (name == "FC_RESET") return RateRule::FixedClockReset;
  if (name == "RRC") return RateRule::RobotRelative;
  return RateRule::HumanClockAnchored;
}

template <typename S>
void run_sync(const std::string& rule, int n) {
  SynchronizerConfig<S> c;
  c.rate.rule = rule_named(rule);
  PhaseSynchronizer<S> sync;
  if (sync.init(bank<S>().view(), c) != Result::Ok) std::exit(3);
  std::string line;
  for (int i = 0; i < n && std::getline(std::cin, line); ++i) {
    const std::vector<double> v = numbers(line);
    SynchronizerInput<S> in;
    in.human_phase_cycles = S(v[0]);
    in.human_phase_valid = v[1] != 0;
    in.human_phase_age_s = S(v[2]);
    in.cadence_scale = S(v[3]);
    in.variant = int(v[4]);
    for (int k = 0; k < kNumJoints; ++k) {
      in.joint_position_rad[k] = S(v[5 + std::size_t(k)]);
      in.joint_velocity_radps[k] = S(v[11 + std::size_t(k)]);
    }
    in.encoder_age_s = S(v[17]);
    in.dt_s = S(v[18]);
    SynchronizerOutput<S> out;
    const Result r = sync.step(in, out);
    std::printf("%d", int(r));
    if (!is_error(r)) {
      for (S x : {out.delta, out.playback_scale, out.delivered_phase_cycles, out.robot_phase_cycles,
                  out.human_error_cycles, out.filtered_robot_error_cycles,
                  out.raw_robot_offset_cycles, out.estimator_cost, out.jump_cycles}) {
        put(double(x));
      }
      put_joints(out.current.joint_position_rad);
      put_joints(out.current.joint_velocity_radps);
      for (const auto& p : out.previews) put_joints(p.joint_position_rad);
      const auto& q = out.current.torso_orientation;
      for (S x : {q.w(), q.x(), q.y(), q.z()}) put(double(x));
    }
    put(double(sync.cursor().frame));
    std::printf(" %lld\n", static_cast<long long>(sync.cursor().cycle));
  }
}

template <typename S>
void run_robot(int n) {
  ProprioceptiveRobotPhaseEstimator<S> est;
  std::string line;
  for (int i = 0; i < n && std::getline(std::cin, line); ++i) {
    const std::vector<double> v = numbers(line);
    RobotPhaseEstimatorInput<S> in;
    in.variant = int(v[0]);
    in.delivered_cursor.frame = S(v[1]);
    in.delivered_cursor.cycle = static_cast<std::int64_t>(v[2]);
    in.playback_scale = S(v[3]);
    for (int k = 0; k < kNumJoints; ++k) {
      in.joint_position_rad[k] = S(v[4 + std::size_t(k)]);
      in.joint_velocity_radps[k] = S(v[10 + std::size_t(k)]);
    }
    RobotPhaseEstimatorOutput<S> out;
    const Result r = est.update(bank<S>().view(), in, out);
    std::printf("%d", int(r));
    if (!is_error(r)) {
      for (S x : {out.raw_offset_cycles, out.filtered_offset_cycles, out.robot_phase_cycles,
                  out.best_cost}) {
        put(double(x));
      }
    }
    std::printf("\n");
  }
}

template <typename S>
void run_human(int n) {
  HumanPhaseEstimator<S> est;
  std::string line;
  for (int i = 0; i < n && std::getline(std::cin, line); ++i) {
    const std::vector<double> v = numbers(line);
    HumanPhaseEstimatorInput<S> in;
    in.hip_angle_rad = S(v[0]);
    in.dt_s = S(v[1]);
    in.has_thigh_angular_velocity = !std::isnan(v[2]);
    if (in.has_thigh_angular_velocity) in.thigh_angular_velocity_radps = S(v[2]);
    HumanPhaseEstimatorOutput<S> out;
    const Result r = est.step(in, out);
    std::printf("%d", int(r));
    if (!is_error(r)) {
      for (S x : {out.phase_cycles, out.cadence_scale, out.frequency_hz, out.confidence}) {
        put(double(x));
      }
      std::printf(" %d", int(out.valid));
    }
    std::printf("\n");
  }
}

template <typename S>
void run_actor(const std::string& path, int n) {
  RecurrentActor<S> actor;
  std::string error;
  if (!actor.load(path, &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    std::exit(4);
  }
  VectorX<S> obs(actor.observation_size()), action(actor.action_size());
  std::string line;
  for (int i = 0; i < n && std::getline(std::cin, line); ++i) {
    if (line == "R") {
      actor.reset();
      std::printf("reset\n");
      continue;
    }
    const std::vector<double> v = numbers(line);
    for (Eigen::Index k = 0; k < obs.size(); ++k) obs[k] = S(v[std::size_t(k)]);
    const Result r = actor.act(obs, action);
    std::printf("%d", int(r));
    if (!is_error(r)) {
      for (Eigen::Index k = 0; k < action.size(); ++k) put(double(action[k]));
    }
    std::printf("\n");
  }
}

void run_eq7(int n) {
  const ExoskeletonModel<double> model;
  std::string line;
  for (int i = 0; i < n && std::getline(std::cin, line); ++i) {
    const std::vector<double> v = numbers(line);
    JointVector<double> a;
    for (int k = 0; k < kNumJoints; ++k) a[k] = v[std::size_t(k)];
    std::printf("0");
    put_joints(phasesync_sim::action_to_joint_targets(model, a));
    std::printf("\n");
  }
}

}  // namespace

int main() {
  std::string header;
  while (std::getline(std::cin, header)) {
    std::istringstream h(header);
    std::string cmd, type;
    h >> cmd;
    if (cmd.empty()) continue;
    if (cmd == "eq7") {
      int n = 0;
      h >> n;
      run_eq7(n);
      continue;
    }
    h >> type;
    const bool f32 = type == "f32";
    if (cmd == "sync") {
      std::string rule;
      int n = 0;
      h >> rule >> n;
      f32 ? run_sync<float>(rule, n) : run_sync<double>(rule, n);
    } else if (cmd == "robot" || cmd == "human") {
      int n = 0;
      h >> n;
      if (cmd == "robot") {
        f32 ? run_robot<float>(n) : run_robot<double>(n);
      } else {
        f32 ? run_human<float>(n) : run_human<double>(n);
      }
    } else if (cmd == "actor") {
      std::string path;
      int n = 0;
      h >> path >> n;
      f32 ? run_actor<float>(path, n) : run_actor<double>(path, n);
    } else {
      std::fprintf(stderr, "unknown command %s\n", cmd.c_str());
      return 1;
    }
    std::fflush(stdout);
  }
  return 0;
}
