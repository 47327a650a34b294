// Synthetic IMU data for the gait kinematics reconstruction (paper Section IV, VIII-A;
// docs/imu-corpus.md): a kinematic human that walks the paper motion bank under a time-varying
// cadence and amplitude script, two IMUs strapped to its LEFT thigh and LEFT shank, and the corpus
// of recordings the CNN-Transformer trains on. Equations, defaults and their reasons:
// docs/imu-corpus.md.
//
// Pipeline of one recording:
//   GaitScript (cadence segments, variant changes, stop-go)  -> HumanWalk (phase phi(t) and root
//   progression integrated on a fine grid; pose from a smooth Fourier interpolant of the bank)
//   -> simulate_imu_recording (sensor point acceleration by a centred second difference on the
//   grid, specific force, gyro, AHRS Euler angles, noise/bias/drift, jittered sample times)
//   -> phasesync::ImuRecording (include/phasesync/imu_recording.hpp, the CSV format).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/imu_recording.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/result.hpp"
#include "phasesync_sim/common/random.hpp"

namespace phasesync_sim {

// ---------------------------------------------------------------------------------------------
// The walking script: what the human does over time.

// From start_s on, walk at cadence_scale with amplitude variant `variant`; the change from the
// previous segment is a smoothstep ramp of GaitScript::ramp_s.
struct GaitSegment {
  double start_s = 0.0;
  double cadence_scale = 1.0;
  int variant = 0;
};

// A stop-go standstill: cadence ramps to 0 and the legs to the neutral pose over ramp_s, stay
// there for hold_s, and ramp back.
struct Standstill {
  double start_s = 0.0;
  double hold_s = 2.0;
};

// What the script asks for at one instant.
struct GaitCommand {
  double cadence_scale = 1.0;  // s_omega, including the standstill factor (0 when standing)
  int variant_from = 0;        // amplitude variant blended from ...
  int variant_to = 0;          // ... to, with weight `variant_weight` on variant_to
  double variant_weight = 0.0;
  double neutral_weight = 0.0;  // 0 walking, 1 standing in the neutral pose
};

struct GaitScript {
  std::vector<GaitSegment> segments;  // sorted by start_s; segments[0] holds before its start
  std::vector<Standstill> standstills;
  double ramp_s = 2.0;             // cadence and variant transitions
  double standstill_ramp_s = 0.8;  // walking <-> neutral pose
  double duration_s = 0.0;

  GaitCommand at(double t_s) const;
  // Validation of the ordering and the durations (segments at least ramp_s long, ...).
  phasesync::Validation validate(int num_variants) const;

  static GaitScript constant(double duration_s, double cadence_scale, int variant);
  // Standing still in the neutral pose for the whole duration.
  static GaitScript standing(double duration_s);
};

// How random_gait_script draws a script.
struct GaitScriptConfig {
  double duration_s = 240.0;    // several minutes per recording (Section VIII-A: 5 recordings,
                                // 21,772 samples at 19.75 Hz, i.e. about 220 s each)
  double segment_min_s = 10.0;  // piecewise-constant cadence/variant segments of 10-30 s
  double segment_max_s = 30.0;
  double cadence_min = 0.5;  // the paper's evaluated cadence range 0.50-1.60 (WFC)
  double cadence_max = 1.6;
  double ramp_s = 2.0;                  // about two strides to change speed
  double standstill_probability = 0.3;  // per segment
  double standstill_min_s = 1.0;
  double standstill_max_s = 3.0;
  double standstill_ramp_s = 0.8;  // a stop or start takes about one step

  phasesync::Validation validate() const;
};

GaitScript random_gait_script(const GaitScriptConfig& config, int num_variants, Rng& rng);

// ---------------------------------------------------------------------------------------------
// The kinematic human.

// Joint angles (paper joint order) and planar root position of the human at one instant.
struct HumanPose {
  phasesync::JointVector<double> joint_position_rad = phasesync::JointVector<double>::Zero();
  double root_x_m = 0.0;
  double root_z_m = 0.0;
};

// The motion bank turned into smooth periodic functions of phase. Each variant's joint angles,
// root height and the periodic part of the root forward position (x minus stride * phase) are
// truncated Fourier series of the bank's N frames: C-infinity, so accelerations are meaningful
// (linear frame interpolation would put an impulse at every frame), and within a measured
// fraction of a degree of the stored frames (docs/imu-corpus.md).
class KinematicHuman {
 public:
  static constexpr int kDefaultHarmonics = 20;

  explicit KinematicHuman(const phasesync::MotionBankView<double>& bank,
                          const phasesync::ExoskeletonModel<double>& model = {},
                          int harmonics = kDefaultHarmonics);

  int num_variants() const { return int(series_.size()); }
  double nominal_frequency_hz() const { return nominal_frequency_hz_; }
  double stride_m(int variant) const { return stride_m_[std::size_t(variant)]; }
  double standing_root_height_m() const { return standing_root_height_m_; }
  const phasesync::ExoskeletonModel<double>& model() const { return model_; }

  // Pose at unwrapped phase `phase_cycles` (bank phase: 0 = right heel strike) for a command's
  // variant blend and neutral weight; `progression_m` is the integrated forward progression.
  HumanPose pose(double phase_cycles, double progression_m, const GaitCommand& command) const;

 private:
  // 6 joints, root z, periodic root x; each a0 + sum_k a_k cos(2 pi k phi) + b_k sin(2 pi k phi).
  static constexpr int kSeries = phasesync::kNumJoints + 2;
  struct VariantSeries {
    std::array<std::vector<double>, kSeries> cos_coeffs, sin_coeffs;  // index 0..K
  };
  void evaluate(int variant, double phase_cycles, std::array<double, kSeries>& out) const;

  phasesync::ExoskeletonModel<double> model_;
  int harmonics_;
  double nominal_frequency_hz_;
  double standing_root_height_m_;
  std::vector<VariantSeries> series_;
  std::vector<double> stride_m_;
};

// A script walked by the human: the phase (d phi/dt = s_omega f_nom) and the forward progression
// (d x/dt = stride(blend) d phi/dt) are integrated by the trapezoidal rule on a uniform grid of
// step_s over [begin_s, end_s]; the pose at a grid node is exact for that node's phase.
class HumanWalk {
 public:
  HumanWalk(const KinematicHuman& human, GaitScript script, double initial_phase_cycles,
            double step_s = 1e-3, double margin_s = 0.5);

  const KinematicHuman& human() const { return *human_; }
  const GaitScript& script() const { return script_; }
  double step_s() const { return step_s_; }
  double begin_s() const { return begin_s_; }
  double end_s() const { return begin_s_ + step_s_ * double(phase_.size() - 1); }
  long num_nodes() const { return long(phase_.size()); }
  double node_time_s(long n) const { return begin_s_ + step_s_ * double(n); }
  HumanPose node_pose(long n) const;
  // Unwrapped phase and progression at any time in [begin_s, end_s] (linear between nodes).
  double phase_cycles(double t_s) const;
  double progression_m(double t_s) const;
  HumanPose pose(double t_s) const;

 private:
  const KinematicHuman* human_;
  GaitScript script_;
  double step_s_, begin_s_;
  std::vector<double> phase_, progression_;
};

// ---------------------------------------------------------------------------------------------
// The IMU model.

// Where one IMU sits on its segment and how its spread is drawn per recording. The sensor frame
// is the segment frame (x anterior, y left, z along the segment towards the proximal joint)
// rotated by a small mounting misalignment (ZYX Euler roll, pitch, yaw, each N(0, sigma)).
struct ImuMountConfig {
  double along_fraction = 0.4;             // distance from the proximal joint / segment length
  double along_fraction_spread = 0.1;      // uniform +- per recording
  double anterior_m = 0.06;                // strap on the front of the segment
  double anterior_spread_m = 0.02;         // uniform +- per recording
  double misalignment_sigma_rad = 0.0524;  // 3 deg: hand-strapped module
};

struct ImuModelConfig {
  double sample_rate_hz = 19.75;     // Section VIII-A
  double timestamp_jitter = 0.05;    // t_k = t_{k-1} + T (1 + u), u uniform in +-jitter
  double dropout_probability = 0.0;  // per sample chance that a dropout starts (off by default)
  int dropout_max_samples = 5;       // a dropout removes 1..max consecutive samples
  double gravity_mps2 = 9.81;
  double kinematic_step_s = 1e-3;  // grid of the second difference (h in docs/imu-corpus.md)
  ImuMountConfig thigh{0.4, 0.1, 0.06, 0.02, 0.0524};
  ImuMountConfig shank{0.4, 0.1, 0.05, 0.015, 0.0524};

  // Accelerometer (per axis): white noise per sample, constant bias per recording, bias random
  // walk (per sqrt(s)).
  double accel_noise_mps2 = 0.05;
  double accel_bias_sigma_mps2 = 0.1;
  double accel_bias_walk_mps2_per_sqrt_s = 0.002;
  // Gyroscope (per axis).
  double gyro_noise_radps = 0.01;
  double gyro_bias_sigma_radps = 0.02;
  double gyro_bias_walk_radps_per_sqrt_s = 0.0005;
  // AHRS orientation output (6-axis fusion, no magnetometer): white noise on roll/pitch and yaw,
  // a constant roll/pitch error per recording, and a yaw that starts at the mounting yaw and
  // drifts at a per-recording rate plus a random walk.
  double tilt_noise_rad = 0.0087;              // 0.5 deg
  double yaw_noise_rad = 0.0175;               // 1 deg
  double tilt_error_sigma_rad = 0.0175;        // 1 deg
  double yaw_drift_rate_sigma_radps = 5.8e-4;  // 2 deg/min
  double yaw_walk_rad_per_sqrt_s = 0.002;

  phasesync::Validation validate() const;
  // Every noise, bias, drift, misalignment, placement spread and jitter term off: the exact
  // kinematics at exactly periodic sample times (the physics tests use it).
  static ImuModelConfig noiseless();
};

// One IMU as drawn for one recording.
struct ImuInstance {
  double along_m = 0.0;     // from the proximal joint, along the segment
  double anterior_m = 0.0;  // forward of the segment axis
  double misalignment_roll_rad = 0.0, misalignment_pitch_rad = 0.0, misalignment_yaw_rad = 0.0;
  std::array<double, 3> accel_bias_mps2{}, gyro_bias_radps{};
  double roll_error_rad = 0.0, pitch_error_rad = 0.0, yaw_drift_rate_radps = 0.0;
};

inline constexpr int kThighImu = 0;
inline constexpr int kShankImu = 1;
struct ImuRealization {
  std::array<ImuInstance, 2> imu{};  // kThighImu, kShankImu
};

ImuRealization draw_imu_realization(const ImuModelConfig& config,
                                    const phasesync::ExoskeletonModel<double>& model, Rng& rng);

// Samples [0, duration_s) of a walk. The walk must cover the duration (HumanWalk's margin).
// Angles: the LEFT leg's hip, knee, ankle at the sample time; truth columns filled.
phasesync::ImuRecording simulate_imu_recording(const HumanWalk& walk, double duration_s,
                                               const ImuModelConfig& config,
                                               const ImuRealization& realization, Rng& noise_rng);

// World position of an IMU's sensor point and the pitch of its segment for a pose.
struct SensorPoint {
  phasesync::Vec3<double> position_m = phasesync::Vec3<double>::Zero();
  double segment_pitch_rad = 0.0;
};
SensorPoint sensor_point(const phasesync::ExoskeletonModel<double>& model, const HumanPose& pose,
                         int imu, const ImuInstance& instance);

// Rotation from the sensor frame to the world: R_y(segment pitch) * R_misalignment.
Eigen::Matrix3d sensor_to_world(double segment_pitch_rad, const ImuInstance& instance);
// ZYX (yaw-pitch-roll) Euler angles of a rotation: R = Rz(yaw) Ry(pitch) Rx(roll).
std::array<double, 3> roll_pitch_yaw(const Eigen::Matrix3d& r);

// ---------------------------------------------------------------------------------------------
// The corpus.

struct ImuCorpusOptions {
  std::string out_dir = "runs/imu_corpus";
  bool overwrite = false;  // replace an earlier corpus in out_dir (output_directory.hpp)
  int recordings = 6;      // the paper's 5 plus one spare
  std::uint64_t seed = 1;
  GaitScriptConfig script{};
  ImuModelConfig imu{};
  int test_recording = -1;  // the held-out whole file; -1 = the last one
};

struct ImuCorpusRecordingInfo {
  std::string file;
  std::uint64_t seed = 0;
  double initial_phase_cycles = 0.0;
  GaitScript script;
  ImuRealization realization;
  std::size_t samples = 0;
  std::string split;  // "train" or "test"
};

struct ImuCorpusSummary {
  std::vector<ImuCorpusRecordingInfo> recordings;
  std::size_t total_samples = 0;
  int test_recording = 0;
};

// The recording `index` of a corpus (deterministic for (seed, index)), and its description.
phasesync::ImuRecording generate_corpus_recording(const KinematicHuman& human,
                                                  const ImuCorpusOptions& options, int index,
                                                  ImuCorpusRecordingInfo& info);

// Writes recording_00.csv ... and corpus.json into options.out_dir, staged and committed with
// output_directory.hpp's rule (complete or absent; an earlier corpus replaced only with
// options.overwrite).
bool write_imu_corpus(const KinematicHuman& human, const ImuCorpusOptions& options,
                      ImuCorpusSummary& summary, std::string* error);

// corpus.json text (exposed for tests).
std::string imu_corpus_json(const ImuCorpusOptions& options, const ImuCorpusSummary& summary);

}  // namespace phasesync_sim
