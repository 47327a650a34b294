#include "phasesync_sim/training/walk_env.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "phasesync/actor_observation.hpp"
#include "phasesync/circular_phase.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/gait_controller.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/physics/actuator.hpp"
#include "phasesync_sim/training/critic_observation.hpp"

namespace phasesync_sim {

namespace {

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b) noexcept {
  // splitmix64 of a combination: independent streams per (seed, env, purpose).
  std::uint64_t z =
      seed * 0x9E3779B97F4A7C15ull + a * 0xD1B54A32D192ED03ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A fixed set of worker threads running parallel_for(n, fn) over indices [0, n); the caller's
// thread takes part. Work is claimed index by index, so the assignment of indices to threads
// varies, but each index's work is independent, so results do not.
class ThreadPool {
 public:
  explicit ThreadPool(int threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { loop(); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& w : workers_) w.join();
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  void parallel_for(int n, const std::function<void(int)>& fn) {
    if (workers_.empty() || n <= 1) {
      for (int i = 0; i < n; ++i) fn(i);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = &fn;
      n_ = n;
      next_.store(0);
      active_ = int(workers_.size());
      ++generation_;
    }
    wake_.notify_all();
    run();
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return active_ == 0; });
    fn_ = nullptr;
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

 private:
  void run() {
    for (int i = next_.fetch_add(1); i < n_; i = next_.fetch_add(1)) {
      try {
        (*fn_)(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }
  void loop() {
    long seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      run();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --active_;
      }
      done_.notify_one();
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* fn_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};
  int active_ = 0;
  long generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace

const char* curriculum_name(Curriculum c) noexcept {
  return c == Curriculum::Wfc ? "WFC" : "ACC";
}

// ------------------------------------------------------------------------------------------------

namespace {

struct Env {
  ExoSim sim;
  Rng rng;
  phasesync::PhaseSynchronizer<double> sync;
  phasesync::SynchronizerOutput<double> out;
  JointVector previous_action = JointVector::Zero();
  double human_phase = 0;  // unwrapped, cycles
  double cadence = 1;
  int variant = 0;
  int steps = 0;
  double episode_return = 0;
  // Scheduled perturbations of this episode (PerturbationConfig); step -1 = none.
  int shift_step = -1, cadence_step = -1;
  double shift_cycles = 0, cadence_after = 1;
  int derate_start_step = -1, derate_end_step = -1;  // capability derate_scale in [start, end)
  double derate_scale = 1;
  // Per-step outputs, copied into the batch matrices by the caller's thread.
  ActorObservation actor{};
  CriticObservation critic{};
  ActorObservation final_actor{};  // of the ending step, when done
  CriticObservation final_critic{};
  RewardTerms terms{};
  bool done = false, truncated = false;
  int end_kind = 0;  // WalkEnv::EndReason: 0 none, 1 fall, 2 tracking, 3 time limit
  double end_length = 0, end_return = 0;

  Env(const SimConfig& c) : sim(c) {}
};

}  // namespace

struct WalkEnv::Impl {
  WalkEnvConfig cfg;
  std::unique_ptr<phasesync::PaperMotionBank<double>> own_bank;
  phasesync::MotionBankView<double> bank;
  std::vector<std::unique_ptr<Env>> envs;
  ThreadPool pool;
  double progress = 0;
  long episode_steps_max = 600;
  Eigen::MatrixXd actor, critic, terms;
  Eigen::VectorXd rewards;
  Eigen::VectorXi dones, truncated, ep_steps, end_reasons;
  Eigen::MatrixXd final_actor, final_critic;
  EpisodeStats stats;

  Impl(const WalkEnvConfig& c, const phasesync::MotionBankView<double>* b)
      : cfg(c), pool(std::max(1, c.num_threads)) {
    if (b != nullptr) {
      bank = *b;
    } else {
      own_bank = build_paper_bank();
      bank = own_bank->view();
    }
  }

  std::pair<double, double> cadence_range() const noexcept {
    const CurriculumConfig& c = cfg.curriculum;
    if (c.kind == Curriculum::Acc) return {c.acc_cadence_min, c.acc_cadence_max};
    const double g = c.wfc_initial_fraction + (1.0 - c.wfc_initial_fraction) * progress;
    return {1.0 - g * (1.0 - c.wfc_cadence_min), 1.0 + g * (c.wfc_cadence_max - 1.0)};
  }

  std::vector<int> allowed_variants() const {
    const CurriculumConfig& c = cfg.curriculum;
    if (c.kind == Curriculum::Wfc) return {c.wfc_variant};
    const double g = c.acc_initial_fraction + (1.0 - c.acc_initial_fraction) * progress;
    std::vector<int> v;
    for (int id = 0; id < std::min(c.acc_num_variants, bank.num_variants()); ++id) {
      if (amplitude_distance(bank.variant(id).scales, c) <= g + 1e-9) v.push_back(id);
    }
    if (v.empty()) v.push_back(0);
    return v;
  }

  // The library's observation stage (gait_controller.hpp): the action comes from the trainer, so
  // the env runs the control step's stages itself.
  void build_obs(Env& e) {
    const JointVector& q0 = e.sim.model().neutral_pose_rad;
    const SensorReading& s = e.sim.sensors();
    phasesync::ControlSensors<double> sensed;
    sensed.torso_orientation = s.imu_orientation;
    sensed.torso_angular_velocity_radps = s.imu_angular_velocity_radps;
    sensed.joint_position_rad = s.joint_position_rad;
    sensed.joint_velocity_radps = s.joint_velocity_radps;
    if (phasesync::is_error(
            phasesync::observe(bank, e.variant, e.out, sensed, e.previous_action, q0, e.actor))) {
      e.actor.setZero();
    }
    // Clean copy for the critic.
    phasesync::ControlSensors<double> truth;
    truth.torso_orientation = e.sim.imu_orientation();
    truth.torso_angular_velocity_radps = e.sim.imu_angular_velocity();
    truth.joint_position_rad = e.sim.joint_positions();
    truth.joint_velocity_radps = e.sim.joint_velocities();
    ActorObservation clean;
    if (phasesync::is_error(
            phasesync::observe(bank, e.variant, e.out, truth, e.previous_action, q0, clean))) {
      clean.setZero();
    }
    build_critic_observation(clean, e.sim, e.out, e.critic);
    if (!e.actor.allFinite()) e.actor.setZero();
    if (!e.critic.allFinite()) e.critic.setZero();
  }

  void sync_step(Env& e) {
    const SensorReading& s = e.sim.sensors();
    phasesync::SynchronizerInput<double> in;
    in.human_phase_cycles = phasesync::wrap_unit_cycles(e.human_phase);
    in.human_phase_valid = true;
    in.cadence_scale = e.cadence;
    in.variant = e.variant;
    in.joint_position_rad = s.joint_position_rad;
    in.joint_velocity_radps = s.joint_velocity_radps;
    in.dt_s = kControlDt;
    if (phasesync::is_error(e.sync.step(in, e.out))) {
      throw std::runtime_error("WalkEnv: synchronizer step failed");
    }
  }

  // The curriculum's draw of cadence, variant and start phase (Section V).
  double draw_start(Env& e, double lo, double hi) {
    e.cadence = e.rng.uniform(lo, hi);
    const CurriculumConfig& cc = cfg.curriculum;
    if (cc.high_cadence_probability > 0 && e.rng.uniform01() < cc.high_cadence_probability) {
      e.cadence = e.rng.uniform(std::clamp(cc.high_cadence_min, lo, hi), hi);
    }
    const std::vector<int> variants = allowed_variants();
    e.variant = variants[std::size_t(e.rng.uniform_int(0, int(variants.size()) - 1))];
    if (cc.kind == Curriculum::Wfc && cc.wfc_mix_probability > 0 &&
        e.rng.uniform01() < cc.wfc_mix_probability) {
      const int count = std::min(cc.wfc_mix_num_variants, bank.num_variants());
      e.variant = e.rng.uniform_int(0, count - 1);
    }
    return e.rng.uniform01();
  }

  void reset_env(Env& e) {
    const auto [lo, hi] = cadence_range();
    double phase = cfg.fixed_start.start_phase_cycles;
    if (cfg.use_fixed_start) {
      e.cadence = cfg.fixed_start.cadence_scale;
      e.variant = cfg.fixed_start.variant;
    } else {
      phase = draw_start(e, lo, hi);
    }
    const int n = bank.frames_per_cycle();
    phasesync::ReferenceFrame<double> f0;
    phasesync::query_frame(bank, e.variant, phasesync::PhaseCursor<double>::from_phase(phase, n),
                           e.cadence, f0);
    e.sim.reset(initial_state_from_reference(e.sim.model(), f0, true));
    phasesync::SynchronizerConfig<double> sc;
    sc.rate.rule = cfg.rule;
    sc.initial_phase_cycles = phase;
    sc.initial_cadence_scale = e.cadence;
    if (const phasesync::Result r = e.sync.init(bank, sc); phasesync::is_error(r)) {
      throw std::runtime_error(std::string("WalkEnv: synchronizer init failed: ") +
                               phasesync::to_string(r));
    }
    e.human_phase = phase;
    schedule_perturbations(e, lo, hi);
    e.previous_action.setZero();
    e.steps = 0;
    e.episode_return = 0;
    sync_step(e);
    build_obs(e);
  }

  // Draws this episode's perturbations. Nothing is drawn when a probability is 0, so a disabled
  // perturbation leaves the episode random streams (and earlier runs) exactly as they were.
  void schedule_perturbations(Env& e, double cadence_lo, double cadence_hi) {
    const PerturbationConfig& p = cfg.perturbation;
    const auto event_step = [&]() {
      return int(std::lround(e.rng.uniform(p.event_min_time_s, p.event_max_time_s) / kControlDt));
    };
    e.shift_step = -1;
    e.cadence_step = -1;
    if (p.phase_shift_probability > 0 && e.rng.uniform01() < p.phase_shift_probability) {
      e.shift_step = event_step();
      const double magnitude = e.rng.uniform(p.phase_shift_min_cycles, p.phase_shift_max_cycles);
      e.shift_cycles = e.rng.uniform01() < 0.5 ? -magnitude : magnitude;
    }
    if (p.cadence_step_probability > 0 && e.rng.uniform01() < p.cadence_step_probability) {
      e.cadence_step = event_step();
      const double change =
          e.rng.uniform(-p.cadence_step_max_fraction, p.cadence_step_max_fraction);
      e.cadence_after = std::clamp(e.cadence * (1.0 + change), cadence_lo, cadence_hi);
    }
    e.derate_start_step = e.derate_end_step = -1;
    if (p.derating_probability > 0 && e.rng.uniform01() < p.derating_probability) {
      e.derate_start_step = event_step();
      e.derate_scale = e.rng.uniform(p.derating_min_scale, p.derating_max_scale);
      const double duration_s = e.rng.uniform(p.derating_min_duration_s, p.derating_max_duration_s);
      e.derate_end_step =
          e.derate_start_step + std::max(1, int(std::lround(duration_s / kControlDt)));
    }
  }

  // Applies a scheduled perturbation at the start of control step `e.steps`: a common jump of the
  // human clock and the delivered cursor (what the consistency test does at its onset), or a
  // cadence step.
  void apply_perturbations(Env& e) {
    if (e.steps == e.shift_step) {
      const int n = bank.frames_per_cycle();
      e.sync.reset(phasesync::wrap_unit_cycles(e.sync.cursor().phase_cycles(n) + e.shift_cycles));
      e.human_phase += e.shift_cycles;
    }
    if (e.steps == e.cadence_step) e.cadence = e.cadence_after;
    // sim.reset() restores full capability, so an episode that ends inside the window is clean.
    if (e.steps == e.derate_start_step)
      e.sim.set_torque_capability(JointVector::Constant(e.derate_scale));
    if (e.steps == e.derate_end_step) e.sim.set_torque_capability(JointVector::Ones());
  }

  void step_env(Env& e, const JointVector& action_in) {
    const JointVector action = clip_action(action_in, cfg.action_clip);
    e.sim.step(
        action_to_joint_targets(e.sim.model(), action, cfg.action_scale_rad, cfg.action_clip));
    e.human_phase += e.cadence * bank.nominal_cycle_frequency_hz() * kControlDt;
    ++e.steps;
    apply_perturbations(e);
    sync_step(e);
    e.terms = evaluate_rewards(cfg.rewards, e.sim, e.out.current, action, e.previous_action,
                               cfg.action_clip);
    e.previous_action = action;
    e.episode_return += e.terms.total();

    e.end_kind = 0;
    if (cfg.termination.on_fall && e.sim.fallen()) {
      e.end_kind = 1;
    } else if (!in_tracking_grace(e) && tracking_failed(e)) {
      e.end_kind = 2;
    } else if (e.steps >= episode_steps_max) {
      e.end_kind = 3;
    }
    e.done = e.end_kind != 0;
    e.truncated = e.end_kind == 3;
    if (e.done) {
      e.end_length = e.steps;
      e.end_return = e.episode_return;
      build_obs(e);  // no side effects: the reset below draws the same numbers
      e.final_actor = e.actor;
      e.final_critic = e.critic;
      reset_env(e);
    } else {
      build_obs(e);
    }
  }

  bool in_tracking_grace(const Env& e) const {
    const double grace_s = cfg.perturbation.tracking_grace_s;
    const bool after_jump = e.shift_step >= 0 && e.steps >= e.shift_step &&
                            double(e.steps - e.shift_step) * kControlDt < grace_s;
    const bool derated = e.derate_start_step >= 0 && e.steps >= e.derate_start_step &&
                         double(e.steps - e.derate_end_step) * kControlDt < grace_s;
    return after_jump || derated;
  }

  bool tracking_failed(const Env& e) const {
    const TerminationConfig& t = cfg.termination;
    const BodyStates bodies = e.sim.body_states();
    const BodyStates& ref = e.out.current.bodies;
    if (t.max_torso_height_error_m > 0 &&
        std::fabs(bodies[0].position_m.z() - ref[0].position_m.z()) > t.max_torso_height_error_m) {
      return true;
    }
    if (t.max_body_position_error_m > 0) {
      for (int b = 1; b < phasesync::kNumBodies; ++b) {
        const Vec3 d = (bodies[std::size_t(b)].position_m - bodies[0].position_m) -
                       (ref[std::size_t(b)].position_m - ref[0].position_m);
        if (Eigen::Vector2d(d.x(), d.z()).norm() > t.max_body_position_error_m) return true;
      }
    }
    return false;
  }

  void gather(bool after_step) {
    const int n = int(envs.size());
    for (int i = 0; i < n; ++i) {
      Env& e = *envs[std::size_t(i)];
      actor.row(i) = e.actor.transpose();
      critic.row(i) = e.critic.transpose();
      ep_steps[i] = e.steps;
      const bool ended = after_step && e.done;
      end_reasons[i] = ended ? e.end_kind : 0;
      if (ended) {
        final_actor.row(i) = e.final_actor.transpose();
        final_critic.row(i) = e.final_critic.transpose();
      } else {
        final_actor.row(i).setZero();
        final_critic.row(i).setZero();
      }
      if (!after_step) {
        rewards[i] = 0;
        terms.row(i).setZero();
        dones[i] = 0;
        truncated[i] = 0;
        continue;
      }
      rewards[i] = e.terms.total();
      for (int k = 0; k < kNumRewardTerms; ++k) terms(i, k) = e.terms.value[std::size_t(k)];
      dones[i] = e.done ? 1 : 0;
      truncated[i] = e.truncated ? 1 : 0;
      if (e.done) {
        ++stats.episodes;
        stats.falls += e.end_kind == 1;
        stats.tracking_resets += e.end_kind == 2;
        stats.timeouts += e.end_kind == 3;
        stats.sum_length_steps += e.end_length;
        stats.sum_return += e.end_return;
      }
    }
  }
};

std::string perturbation_config_error(const PerturbationConfig& p) {
  if (!(p.phase_shift_min_cycles <= p.phase_shift_max_cycles)) {
    return "perturbation: phase_shift_min_cycles exceeds phase_shift_max_cycles";
  }
  if (!(p.event_min_time_s <= p.event_max_time_s)) {
    return "perturbation: event_min_time_s exceeds event_max_time_s";
  }
  if (!(0.0 <= p.derating_min_scale && p.derating_min_scale <= p.derating_max_scale &&
        p.derating_max_scale <= 1.0)) {
    return "perturbation: derating scales must satisfy 0 <= min <= max <= 1";
  }
  if (!(0.0 < p.derating_min_duration_s &&
        p.derating_min_duration_s <= p.derating_max_duration_s)) {
    return "perturbation: derating durations must satisfy 0 < min <= max";
  }
  return "";
}

std::string curriculum_config_error(const CurriculumConfig& c) {
  if (!(c.high_cadence_probability >= 0 && c.high_cadence_probability <= 1)) {
    return "curriculum: high_cadence_probability must be in [0, 1]";
  }
  if (!std::isfinite(c.high_cadence_min)) return "curriculum: high_cadence_min must be finite";
  if (!(c.wfc_mix_probability >= 0 && c.wfc_mix_probability <= 1)) {
    return "curriculum: wfc_mix_probability must be in [0, 1]";
  }
  if (c.wfc_mix_num_variants < 1) return "curriculum: wfc_mix_num_variants must be at least 1";
  return "";
}

WalkEnv::WalkEnv(const WalkEnvConfig& config, const phasesync::MotionBankView<double>* bank) {
  if (config.num_envs <= 0) throw std::invalid_argument("WalkEnv: num_envs must be positive");
  if (!(config.action_clip >= phasesync::paper::kMinActionClip &&
        config.action_clip <= phasesync::paper::kMaxActionClip)) {
    throw std::invalid_argument("WalkEnv: action_clip must be in [0.01, 100]");
  }
  if (!(config.episode_length_s > 0)) {
    throw std::invalid_argument("WalkEnv: episode_length_s must be positive");
  }
  if (config.rule != phasesync::RateRule::FixedClock &&
      config.rule != phasesync::RateRule::HumanClockAnchored) {
    throw std::invalid_argument("WalkEnv: training uses FC (aligned clocks) or HCA");
  }
  if (const std::string e = perturbation_config_error(config.perturbation); !e.empty()) {
    throw std::invalid_argument("WalkEnv: " + e);
  }
  if (const std::string e = curriculum_config_error(config.curriculum); !e.empty()) {
    throw std::invalid_argument("WalkEnv: " + e);
  }
  impl_ = std::make_unique<Impl>(config, bank);
  Impl& s = *impl_;
  if (const phasesync::Validation v = s.bank.validate(); !v) {
    throw std::invalid_argument(std::string("WalkEnv: bank: ") + v.message);
  }
  if (config.use_fixed_start) {
    const EpisodeStart& f = config.fixed_start;
    if (!s.bank.has_variant(f.variant) || !std::isfinite(f.start_phase_cycles) ||
        !(f.cadence_scale > 0) || !std::isfinite(f.cadence_scale)) {
      throw std::invalid_argument(
          "WalkEnv: fixed_start needs a bank variant, a finite phase and a positive cadence");
    }
  }
  s.episode_steps_max = std::max(1L, std::lround(config.episode_length_s / kControlDt));
  const int n = config.num_envs;
  s.envs.reserve(std::size_t(n));
  for (int i = 0; i < n; ++i) {
    SimConfig sc = config.sim;
    const auto index = std::uint64_t(config.first_env_index) + std::uint64_t(i);
    sc.seed = mix_seed(config.seed, index, 1);
    s.envs.push_back(std::make_unique<Env>(sc));
    s.envs.back()->rng.reseed(mix_seed(config.seed, index, 2));
  }
  s.actor.setZero(n, kActorObsDim);
  s.critic.setZero(n, kCriticObsDim);
  s.terms.setZero(n, kNumRewardTerms);
  s.rewards.setZero(n);
  s.dones.setZero(n);
  s.truncated.setZero(n);
  s.ep_steps.setZero(n);
  s.end_reasons.setZero(n);
  s.final_actor.setZero(n, kActorObsDim);
  s.final_critic.setZero(n, kCriticObsDim);
}

WalkEnv::~WalkEnv() = default;

int WalkEnv::num_envs() const noexcept {
  return int(impl_->envs.size());
}
const WalkEnvConfig& WalkEnv::config() const noexcept {
  return impl_->cfg;
}

void WalkEnv::reset_all() {
  Impl& s = *impl_;
  s.pool.parallel_for(num_envs(), [&s](int i) { s.reset_env(*s.envs[std::size_t(i)]); });
  s.gather(false);
}

void WalkEnv::step(const Eigen::MatrixXd& actions) {
  Impl& s = *impl_;
  if (actions.rows() != num_envs() || actions.cols() != kActionDim) {
    throw std::invalid_argument("WalkEnv::step: actions must be num_envs x 6");
  }
  s.pool.parallel_for(num_envs(), [&s, &actions](int i) {
    const JointVector a = actions.row(i).transpose();
    s.step_env(*s.envs[std::size_t(i)], a);
  });
  s.gather(true);
}

const Eigen::MatrixXd& WalkEnv::actor_obs() const noexcept {
  return impl_->actor;
}
const Eigen::MatrixXd& WalkEnv::critic_obs() const noexcept {
  return impl_->critic;
}
const Eigen::VectorXd& WalkEnv::rewards() const noexcept {
  return impl_->rewards;
}
const Eigen::MatrixXd& WalkEnv::reward_terms() const noexcept {
  return impl_->terms;
}
const Eigen::VectorXi& WalkEnv::dones() const noexcept {
  return impl_->dones;
}
const Eigen::VectorXi& WalkEnv::truncated() const noexcept {
  return impl_->truncated;
}
const Eigen::VectorXi& WalkEnv::episode_steps() const noexcept {
  return impl_->ep_steps;
}
const Eigen::MatrixXd& WalkEnv::final_actor_obs() const noexcept {
  return impl_->final_actor;
}
const Eigen::MatrixXd& WalkEnv::final_critic_obs() const noexcept {
  return impl_->final_critic;
}
const Eigen::VectorXi& WalkEnv::end_reasons() const noexcept {
  return impl_->end_reasons;
}

void WalkEnv::set_curriculum_progress(double progress) noexcept {
  impl_->progress = std::isfinite(progress) ? std::clamp(progress, 0.0, 1.0) : 0.0;
}
double WalkEnv::curriculum_progress() const noexcept {
  return impl_->progress;
}
std::pair<double, double> WalkEnv::cadence_range() const noexcept {
  return impl_->cadence_range();
}
std::vector<int> WalkEnv::allowed_variants() const {
  return impl_->allowed_variants();
}
double WalkEnv::episode_cadence(int env) const {
  return impl_->envs.at(std::size_t(env))->cadence;
}
int WalkEnv::episode_variant(int env) const {
  return impl_->envs.at(std::size_t(env))->variant;
}

EpisodeStats WalkEnv::take_episode_stats() noexcept {
  EpisodeStats s = impl_->stats;
  impl_->stats = EpisodeStats{};
  return s;
}

const ExoSim& WalkEnv::sim(int env) const {
  return impl_->envs.at(std::size_t(env))->sim;
}

}  // namespace phasesync_sim
