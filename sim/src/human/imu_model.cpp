#include "phasesync_sim/human/imu_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace phasesync_sim {

namespace {

using phasesync::Result;
using phasesync::Validation;
using Vec3 = phasesync::Vec3<double>;

constexpr double kTwoPi = 6.283185307179586476925;

// 3u^2 - 2u^3 on [0, 1], clamped outside: C1 ramps with zero slope at both ends.
double smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

bool finite_nonnegative(double x) {
  return std::isfinite(x) && x >= 0.0;
}

double wrap_pi(double a) {
  return a - kTwoPi * std::floor((a + 0.5 * kTwoPi) / kTwoPi);
}

int imu_body(int imu) {
  return phasesync::index(imu == kThighImu ? phasesync::Body::LeftThigh
                                           : phasesync::Body::LeftShank);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// GaitScript

GaitCommand GaitScript::at(double t_s) const {
  GaitCommand c;
  if (segments.empty()) return c;
  const auto later = std::upper_bound(segments.begin(), segments.end(), t_s,
                                      [](double t, const GaitSegment& s) { return t < s.start_s; });
  const std::size_t i = later == segments.begin() ? 0 : std::size_t(later - segments.begin()) - 1;
  const GaitSegment& cur = segments[i];
  double cadence = cur.cadence_scale;
  c.variant_from = c.variant_to = cur.variant;
  if (i > 0 && t_s < cur.start_s + ramp_s) {
    const GaitSegment& prev = segments[i - 1];
    const double w = smoothstep((t_s - cur.start_s) / ramp_s);
    cadence = prev.cadence_scale + (cur.cadence_scale - prev.cadence_scale) * w;
    c.variant_from = prev.variant;
    c.variant_weight = w;
  }
  double neutral = 0.0;
  for (const Standstill& s : standstills) {
    const double r = standstill_ramp_s;
    const double up = smoothstep((t_s - s.start_s) / r);
    const double down = smoothstep((s.start_s + 2.0 * r + s.hold_s - t_s) / r);
    neutral = std::max(neutral, std::min(up, down));
  }
  c.neutral_weight = neutral;
  c.cadence_scale = cadence * (1.0 - neutral);
  return c;
}

Validation GaitScript::validate(int num_variants) const {
  if (segments.empty()) return {Result::ErrorInvalidConfig, "gait script has no segments"};
  if (!(ramp_s > 0.0) || !(standstill_ramp_s > 0.0) || !std::isfinite(ramp_s) ||
      !std::isfinite(standstill_ramp_s)) {
    return {Result::ErrorInvalidConfig, "gait script ramps must be finite and > 0"};
  }
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    return {Result::ErrorInvalidConfig, "gait script duration must be finite and > 0"};
  }
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const GaitSegment& s = segments[i];
    if (!std::isfinite(s.start_s) || !finite_nonnegative(s.cadence_scale)) {
      return {Result::ErrorInvalidConfig, "gait segment start or cadence is not finite / < 0"};
    }
    if (s.variant < 0 || s.variant >= num_variants) {
      return {Result::ErrorIndexOutOfRange, "gait segment variant is not in the bank"};
    }
    if (i > 0 && !(s.start_s >= segments[i - 1].start_s + ramp_s)) {
      return {Result::ErrorInvalidConfig, "gait segments must be sorted and at least ramp_s apart"};
    }
  }
  for (const Standstill& s : standstills) {
    if (!std::isfinite(s.start_s) || !finite_nonnegative(s.hold_s)) {
      return {Result::ErrorInvalidConfig, "standstill start or hold is not finite / < 0"};
    }
  }
  return {};
}

GaitScript GaitScript::constant(double duration_s, double cadence_scale, int variant) {
  GaitScript s;
  s.segments.push_back({0.0, cadence_scale, variant});
  s.duration_s = duration_s;
  return s;
}

GaitScript GaitScript::standing(double duration_s) {
  GaitScript s = constant(duration_s, 0.0, 0);
  // Fully in the neutral pose from well before 0 to well after the end.
  s.standstills.push_back({-10.0 - s.standstill_ramp_s, duration_s + 20.0});
  return s;
}

Validation GaitScriptConfig::validate() const {
  const double all[] = {
      duration_s, segment_min_s,    segment_max_s,    cadence_min,       cadence_max,
      ramp_s,     standstill_min_s, standstill_max_s, standstill_ramp_s, standstill_probability};
  for (const double x : all) {
    if (!finite_nonnegative(x)) {
      return {Result::ErrorInvalidConfig, "gait script config has a NaN, Inf or negative field"};
    }
  }
  if (!(duration_s > 0.0)) return {Result::ErrorInvalidConfig, "duration_s must be > 0"};
  if (!(ramp_s > 0.0) || !(standstill_ramp_s > 0.0)) {
    return {Result::ErrorInvalidConfig, "ramp_s and standstill_ramp_s must be > 0"};
  }
  if (!(segment_min_s >= ramp_s) || segment_max_s < segment_min_s) {
    return {Result::ErrorInvalidConfig, "need ramp_s <= segment_min_s <= segment_max_s"};
  }
  if (cadence_max < cadence_min || !(cadence_min > 0.0)) {
    return {Result::ErrorInvalidConfig, "need 0 < cadence_min <= cadence_max"};
  }
  if (standstill_probability > 1.0 || standstill_max_s < standstill_min_s) {
    return {Result::ErrorInvalidConfig,
            "need standstill_probability <= 1 and standstill_min_s <= standstill_max_s"};
  }
  return {};
}

GaitScript random_gait_script(const GaitScriptConfig& config, int num_variants, Rng& rng) {
  GaitScript s;
  s.ramp_s = config.ramp_s;
  s.standstill_ramp_s = config.standstill_ramp_s;
  s.duration_s = config.duration_s;
  double t = 0.0;
  while (t < config.duration_s) {
    GaitSegment seg;
    seg.start_s = t;
    seg.cadence_scale = rng.uniform(config.cadence_min, config.cadence_max);
    seg.variant = rng.uniform_int(0, num_variants - 1);
    s.segments.push_back(seg);
    const double length = rng.uniform(config.segment_min_s, config.segment_max_s);
    // Every draw happens whether or not a standstill is placed, so one choice does not shift
    // the rest of the stream.
    const bool stop = rng.uniform01() < config.standstill_probability;
    const double hold = rng.uniform(config.standstill_min_s, config.standstill_max_s);
    const double where = rng.uniform01();
    // A standstill lies inside the segment, after its own ramp and before the next one.
    const double room = length - 2.0 * config.ramp_s - 2.0 * config.standstill_ramp_s - hold;
    if (stop && room > 0.0) s.standstills.push_back({t + config.ramp_s + where * room, hold});
    t += length;
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// KinematicHuman

KinematicHuman::KinematicHuman(const phasesync::MotionBankView<double>& bank,
                               const phasesync::ExoskeletonModel<double>& model, int harmonics)
    : model_(model),
      harmonics_(std::clamp(harmonics, 1, (bank.frames_per_cycle() - 1) / 2)),
      nominal_frequency_hz_(bank.nominal_cycle_frequency_hz()) {
  const int n = bank.frames_per_cycle();
  for (int v = 0; v < bank.num_variants(); ++v) {
    const double stride = bank.variant(v).stride_length_m;
    stride_m_.push_back(stride);
    std::vector<std::array<double, kSeries>> samples(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const phasesync::MotionFrame<double>& f = bank.frame(v, i);
      auto& y = samples[std::size_t(i)];
      for (int j = 0; j < phasesync::kNumJoints; ++j) y[std::size_t(j)] = f.joint_position_rad[j];
      y[phasesync::kNumJoints] = f.bodies[0].position_m.z();
      y[phasesync::kNumJoints + 1] = f.bodies[0].position_m.x() - stride * double(i) / double(n);
    }
    VariantSeries vs;
    for (int s = 0; s < kSeries; ++s) {
      vs.cos_coeffs[std::size_t(s)].assign(std::size_t(harmonics_ + 1), 0.0);
      vs.sin_coeffs[std::size_t(s)].assign(std::size_t(harmonics_ + 1), 0.0);
      for (int k = 0; k <= harmonics_; ++k) {
        double a = 0.0, b = 0.0;
        for (int i = 0; i < n; ++i) {
          const double angle = kTwoPi * double(k) * double(i) / double(n);
          a += samples[std::size_t(i)][std::size_t(s)] * std::cos(angle);
          b += samples[std::size_t(i)][std::size_t(s)] * std::sin(angle);
        }
        const double scale = (k == 0 ? 1.0 : 2.0) / double(n);
        vs.cos_coeffs[std::size_t(s)][std::size_t(k)] = a * scale;
        vs.sin_coeffs[std::size_t(s)][std::size_t(k)] = b * scale;
      }
    }
    series_.push_back(std::move(vs));
  }
  // Standing root height: the neutral pose with the lower sole on the ground.
  phasesync::BodyStates<double> bodies;
  const phasesync::JointVector<double> zero = phasesync::JointVector<double>::Zero();
  phasesync::forward_kinematics(model_, phasesync::RootState<double>{}, model_.neutral_pose_rad,
                                zero, bodies);
  const double left = phasesync::foot_sole_height_m(model_, bodies[5]);
  const double right = phasesync::foot_sole_height_m(model_, bodies[6]);
  standing_root_height_m_ = -std::min(left, right);
}

void KinematicHuman::evaluate(int variant, double phase_cycles,
                              std::array<double, kSeries>& out) const {
  const VariantSeries& vs = series_[std::size_t(variant)];
  const double angle = kTwoPi * (phase_cycles - std::floor(phase_cycles));
  const double c1 = std::cos(angle), s1 = std::sin(angle);
  for (int s = 0; s < kSeries; ++s) out[std::size_t(s)] = vs.cos_coeffs[std::size_t(s)][0];
  double ck = 1.0, sk = 0.0;
  for (int k = 1; k <= harmonics_; ++k) {
    const double c = ck * c1 - sk * s1;
    sk = sk * c1 + ck * s1;
    ck = c;
    for (int s = 0; s < kSeries; ++s) {
      out[std::size_t(s)] += vs.cos_coeffs[std::size_t(s)][std::size_t(k)] * ck +
                             vs.sin_coeffs[std::size_t(s)][std::size_t(k)] * sk;
    }
  }
}

HumanPose KinematicHuman::pose(double phase_cycles, double progression_m,
                               const GaitCommand& command) const {
  std::array<double, kSeries> y{};
  evaluate(command.variant_from, phase_cycles, y);
  if (command.variant_weight > 0.0 && command.variant_to != command.variant_from) {
    std::array<double, kSeries> b{};
    evaluate(command.variant_to, phase_cycles, b);
    const double w = command.variant_weight;
    for (int s = 0; s < kSeries; ++s) {
      y[std::size_t(s)] = (1.0 - w) * y[std::size_t(s)] + w * b[std::size_t(s)];
    }
  }
  const double sigma = command.neutral_weight;
  HumanPose p;
  for (int j = 0; j < phasesync::kNumJoints; ++j) {
    p.joint_position_rad[j] =
        (1.0 - sigma) * y[std::size_t(j)] + sigma * model_.neutral_pose_rad[j];
  }
  p.root_z_m = (1.0 - sigma) * y[phasesync::kNumJoints] + sigma * standing_root_height_m_;
  p.root_x_m = progression_m + (1.0 - sigma) * y[phasesync::kNumJoints + 1];
  return p;
}

// ---------------------------------------------------------------------------------------------
// HumanWalk

HumanWalk::HumanWalk(const KinematicHuman& human, GaitScript script, double initial_phase_cycles,
                     double step_s, double margin_s)
    : human_(&human), script_(std::move(script)), step_s_(step_s), begin_s_(-margin_s) {
  const double end = script_.duration_s + margin_s;
  const long nodes = long(std::ceil((end - begin_s_) / step_s_)) + 1;
  phase_.resize(std::size_t(nodes));
  progression_.resize(std::size_t(nodes));
  const double f_nom = human.nominal_frequency_hz();
  // Phase rate and forward speed at node n.
  const auto rates = [&](long n, double& phase_rate, double& speed) {
    const GaitCommand c = script_.at(node_time_s(n));
    phase_rate = c.cadence_scale * f_nom;
    const double stride = (1.0 - c.variant_weight) * human.stride_m(c.variant_from) +
                          c.variant_weight * human.stride_m(c.variant_to);
    speed = stride * phase_rate;
  };
  double rate0 = 0.0, speed0 = 0.0;
  rates(0, rate0, speed0);
  phase_[0] = initial_phase_cycles;
  progression_[0] = 0.0;
  for (long n = 1; n < nodes; ++n) {
    double rate1 = 0.0, speed1 = 0.0;
    rates(n, rate1, speed1);
    phase_[std::size_t(n)] = phase_[std::size_t(n - 1)] + 0.5 * step_s_ * (rate0 + rate1);
    progression_[std::size_t(n)] =
        progression_[std::size_t(n - 1)] + 0.5 * step_s_ * (speed0 + speed1);
    rate0 = rate1;
    speed0 = speed1;
  }
}

HumanPose HumanWalk::node_pose(long n) const {
  return human_->pose(phase_[std::size_t(n)], progression_[std::size_t(n)],
                      script_.at(node_time_s(n)));
}

namespace {
// Linear interpolation of a node series at time t (clamped to the grid).
double interpolate_grid(const std::vector<double>& y, double begin_s, double step_s, double t_s) {
  const double u = std::clamp((t_s - begin_s) / step_s, 0.0, double(y.size() - 1));
  const std::size_t n = std::min(std::size_t(u), y.size() - 2);
  const double w = u - double(n);
  return (1.0 - w) * y[n] + w * y[n + 1];
}
}  // namespace

double HumanWalk::phase_cycles(double t_s) const {
  return interpolate_grid(phase_, begin_s_, step_s_, t_s);
}

double HumanWalk::progression_m(double t_s) const {
  return interpolate_grid(progression_, begin_s_, step_s_, t_s);
}

HumanPose HumanWalk::pose(double t_s) const {
  return human_->pose(phase_cycles(t_s), progression_m(t_s), script_.at(t_s));
}

// ---------------------------------------------------------------------------------------------
// IMU model

Validation ImuModelConfig::validate() const {
  const double sigmas[] = {accel_noise_mps2,
                           accel_bias_sigma_mps2,
                           accel_bias_walk_mps2_per_sqrt_s,
                           gyro_noise_radps,
                           gyro_bias_sigma_radps,
                           gyro_bias_walk_radps_per_sqrt_s,
                           tilt_noise_rad,
                           yaw_noise_rad,
                           tilt_error_sigma_rad,
                           yaw_drift_rate_sigma_radps,
                           yaw_walk_rad_per_sqrt_s,
                           timestamp_jitter,
                           dropout_probability};
  for (const double s : sigmas) {
    if (!finite_nonnegative(s)) {
      return {Result::ErrorInvalidConfig, "IMU noise, bias, drift or jitter field is NaN/Inf/<0"};
    }
  }
  if (!(sample_rate_hz > 0.0) || sample_rate_hz > 1000.0) {
    return {Result::ErrorInvalidConfig, "sample_rate_hz must be in (0, 1000]"};
  }
  if (timestamp_jitter > 0.5) {
    return {Result::ErrorInvalidConfig, "timestamp_jitter must be <= 0.5 so time increases"};
  }
  if (dropout_probability >= 1.0 || dropout_max_samples < 1) {
    return {Result::ErrorInvalidConfig,
            "dropout_probability must be < 1 and dropout_max_samples >= 1"};
  }
  if (!(gravity_mps2 > 0.0) || !std::isfinite(gravity_mps2)) {
    return {Result::ErrorInvalidConfig, "gravity_mps2 must be finite and > 0"};
  }
  if (!(kinematic_step_s > 0.0) || kinematic_step_s > 0.25 / sample_rate_hz ||
      kinematic_step_s > 0.005) {
    return {Result::ErrorInvalidConfig,
            "kinematic_step_s must be in (0, 5 ms] and below a quarter sample period"};
  }
  for (const ImuMountConfig* m : {&thigh, &shank}) {
    const double f = m->along_fraction, spread = m->along_fraction_spread;
    if (!std::isfinite(f) || !finite_nonnegative(spread) || f - spread < 0.0 || f + spread > 1.0 ||
        !std::isfinite(m->anterior_m) || !finite_nonnegative(m->anterior_spread_m) ||
        !finite_nonnegative(m->misalignment_sigma_rad)) {
      return {Result::ErrorInvalidConfig,
              "IMU mount: along_fraction +- spread must lie in [0, 1], spreads and sigma >= 0"};
    }
  }
  return {};
}

ImuModelConfig ImuModelConfig::noiseless() {
  ImuModelConfig c;
  c.timestamp_jitter = 0.0;
  c.dropout_probability = 0.0;
  for (ImuMountConfig* m : {&c.thigh, &c.shank}) {
    m->along_fraction_spread = 0.0;
    m->anterior_spread_m = 0.0;
    m->misalignment_sigma_rad = 0.0;
  }
  c.accel_noise_mps2 = c.accel_bias_sigma_mps2 = c.accel_bias_walk_mps2_per_sqrt_s = 0.0;
  c.gyro_noise_radps = c.gyro_bias_sigma_radps = c.gyro_bias_walk_radps_per_sqrt_s = 0.0;
  c.tilt_noise_rad = c.yaw_noise_rad = c.tilt_error_sigma_rad = 0.0;
  c.yaw_drift_rate_sigma_radps = c.yaw_walk_rad_per_sqrt_s = 0.0;
  return c;
}

ImuRealization draw_imu_realization(const ImuModelConfig& config,
                                    const phasesync::ExoskeletonModel<double>& model, Rng& rng) {
  ImuRealization r;
  for (int i = 0; i < 2; ++i) {
    const ImuMountConfig& m = i == kThighImu ? config.thigh : config.shank;
    const double length = i == kThighImu ? model.thigh_length_m : model.shank_length_m;
    ImuInstance& imu = r.imu[std::size_t(i)];
    imu.along_m = (m.along_fraction + m.along_fraction_spread * rng.uniform(-1.0, 1.0)) * length;
    imu.anterior_m = m.anterior_m + m.anterior_spread_m * rng.uniform(-1.0, 1.0);
    imu.misalignment_roll_rad = rng.normal(m.misalignment_sigma_rad);
    imu.misalignment_pitch_rad = rng.normal(m.misalignment_sigma_rad);
    imu.misalignment_yaw_rad = rng.normal(m.misalignment_sigma_rad);
    for (double& b : imu.accel_bias_mps2) b = rng.normal(config.accel_bias_sigma_mps2);
    for (double& b : imu.gyro_bias_radps) b = rng.normal(config.gyro_bias_sigma_radps);
    imu.roll_error_rad = rng.normal(config.tilt_error_sigma_rad);
    imu.pitch_error_rad = rng.normal(config.tilt_error_sigma_rad);
    imu.yaw_drift_rate_radps = rng.normal(config.yaw_drift_rate_sigma_radps);
  }
  return r;
}

SensorPoint sensor_point(const phasesync::ExoskeletonModel<double>& model, const HumanPose& pose,
                         int imu, const ImuInstance& instance) {
  phasesync::RootState<double> root;
  root.x_m = pose.root_x_m;
  root.z_m = pose.root_z_m;
  phasesync::BodyStates<double> bodies;
  phasesync::forward_kinematics(model, root, pose.joint_position_rad,
                                phasesync::JointVector<double>::Zero().eval(), bodies);
  const int b = imu_body(imu);
  const phasesync::BodyState<double>& body = bodies[std::size_t(b)];
  SensorPoint p;
  p.position_m =
      body.position_m + body.orientation * Vec3(instance.anterior_m, 0.0, -instance.along_m);
  p.segment_pitch_rad = phasesync::body_pitch_angles(0.0, pose.joint_position_rad)[std::size_t(b)];
  return p;
}

Eigen::Matrix3d sensor_to_world(double segment_pitch_rad, const ImuInstance& instance) {
  using Eigen::AngleAxisd;
  const Eigen::Matrix3d mount = (AngleAxisd(instance.misalignment_yaw_rad, Vec3::UnitZ()) *
                                 AngleAxisd(instance.misalignment_pitch_rad, Vec3::UnitY()) *
                                 AngleAxisd(instance.misalignment_roll_rad, Vec3::UnitX()))
                                    .toRotationMatrix();
  return AngleAxisd(segment_pitch_rad, Vec3::UnitY()).toRotationMatrix() * mount;
}

std::array<double, 3> roll_pitch_yaw(const Eigen::Matrix3d& r) {
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  return {std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0))};
}

phasesync::ImuRecording simulate_imu_recording(const HumanWalk& walk, double duration_s,
                                               const ImuModelConfig& config,
                                               const ImuRealization& realization, Rng& noise_rng) {
  const phasesync::ExoskeletonModel<double>& model = walk.human().model();
  const double h = walk.step_s();
  const double period = 1.0 / config.sample_rate_hz;
  const Vec3 gravity(0.0, 0.0, -config.gravity_mps2);
  const int hip = phasesync::index(phasesync::Joint::LeftHip);
  const int knee = phasesync::index(phasesync::Joint::LeftKnee);
  const int ankle = phasesync::index(phasesync::Joint::LeftAnkle);

  std::array<std::array<double, 3>, 2> accel_walk{}, gyro_walk{};
  std::array<double, 2> yaw_walk{};
  phasesync::ImuRecording rec;
  rec.has_truth = true;
  int dropout_left = 0;
  double previous_t = 0.0;
  for (double t = 0.0; t < duration_s;) {
    // Bias random walks and the yaw walk advance with the actual interval.
    const double dt = t - previous_t;
    previous_t = t;
    for (int i = 0; i < 2; ++i) {
      for (int a = 0; a < 3; ++a) {
        accel_walk[std::size_t(i)][std::size_t(a)] +=
            noise_rng.normal(config.accel_bias_walk_mps2_per_sqrt_s * std::sqrt(dt));
        gyro_walk[std::size_t(i)][std::size_t(a)] +=
            noise_rng.normal(config.gyro_bias_walk_radps_per_sqrt_s * std::sqrt(dt));
      }
      yaw_walk[std::size_t(i)] += noise_rng.normal(config.yaw_walk_rad_per_sqrt_s * std::sqrt(dt));
    }
    const double this_t = t;
    t += period * (1.0 + config.timestamp_jitter * noise_rng.uniform(-1.0, 1.0));
    if (config.dropout_probability > 0.0) {
      if (dropout_left > 0) {
        --dropout_left;
        continue;
      }
      if (noise_rng.uniform01() < config.dropout_probability) {
        dropout_left = noise_rng.uniform_int(1, config.dropout_max_samples) - 1;
        continue;
      }
    }

    // Sensor points at the four grid nodes around the sample: second differences at nodes n and
    // n + 1, interpolated to the sample time.
    const double u = (this_t - walk.begin_s()) / h;
    const long n = long(std::floor(u));
    const double w = u - double(n);
    std::array<std::array<SensorPoint, 4>, 2> nodes;
    for (int m = 0; m < 4; ++m) {
      const HumanPose p = walk.node_pose(n - 1 + m);
      for (int i = 0; i < 2; ++i) {
        nodes[std::size_t(i)][std::size_t(m)] =
            sensor_point(model, p, i, realization.imu[std::size_t(i)]);
      }
    }
    const HumanPose pose = walk.pose(this_t);
    std::array<double, phasesync::kImuChannels> channels{};
    for (int i = 0; i < 2; ++i) {
      const auto& s = nodes[std::size_t(i)];
      const ImuInstance& inst = realization.imu[std::size_t(i)];
      const Vec3 a_n = (s[2].position_m - 2.0 * s[1].position_m + s[0].position_m) / (h * h);
      const Vec3 a_n1 = (s[3].position_m - 2.0 * s[2].position_m + s[1].position_m) / (h * h);
      const Vec3 accel_world = (1.0 - w) * a_n + w * a_n1;
      const double rate_n = (s[2].segment_pitch_rad - s[0].segment_pitch_rad) / (2.0 * h);
      const double rate_n1 = (s[3].segment_pitch_rad - s[1].segment_pitch_rad) / (2.0 * h);
      const double pitch_rate = (1.0 - w) * rate_n + w * rate_n1;

      const double pitch = sensor_point(model, pose, i, inst).segment_pitch_rad;
      const Eigen::Matrix3d r = sensor_to_world(pitch, inst);
      const Vec3 specific_force = r.transpose() * (accel_world - gravity);
      const Vec3 angular_velocity = r.transpose() * Vec3(0.0, pitch_rate, 0.0);
      const std::array<double, 3> rpy = roll_pitch_yaw(r);

      double* out = channels.data() + 9 * i;
      for (int a = 0; a < 3; ++a) {
        out[a] = specific_force[a] + inst.accel_bias_mps2[std::size_t(a)] +
                 accel_walk[std::size_t(i)][std::size_t(a)] +
                 noise_rng.normal(config.accel_noise_mps2);
        out[3 + a] = angular_velocity[a] + inst.gyro_bias_radps[std::size_t(a)] +
                     gyro_walk[std::size_t(i)][std::size_t(a)] +
                     noise_rng.normal(config.gyro_noise_radps);
      }
      out[6] = rpy[0] + inst.roll_error_rad + noise_rng.normal(config.tilt_noise_rad);
      out[7] = rpy[1] + inst.pitch_error_rad + noise_rng.normal(config.tilt_noise_rad);
      out[8] = wrap_pi(rpy[2] + inst.yaw_drift_rate_radps * this_t + yaw_walk[std::size_t(i)] +
                       noise_rng.normal(config.yaw_noise_rad));
    }
    rec.time_s.push_back(this_t);
    rec.imu.push_back(channels);
    rec.angles_rad.push_back({pose.joint_position_rad[hip], pose.joint_position_rad[knee],
                              pose.joint_position_rad[ankle]});
    const double phase = walk.phase_cycles(this_t);
    rec.phase_cycles.push_back(phase - std::floor(phase));
    rec.cadence_scale.push_back(walk.script().at(this_t).cadence_scale);
  }
  return rec;
}

}  // namespace phasesync_sim
