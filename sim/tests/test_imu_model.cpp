// IMU model and corpus (imu_model.hpp, docs/imu-corpus.md): the accelerometer reads +g at rest;
// with noise off the gyro is the derivative of the reported pitch and the accelerometer is the
// specific force of an independent rigid-body computation; noise and per-recording draws have the
// configured statistics; seeds are deterministic; jitter is bounded; the generator's files load
// with the library loader, bit-exact.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "phasesync/imu_recording.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/human/imu_model.hpp"
#include "phasesync_sim/report/json_output.hpp"
#include "phasesync_sim/report/output_directory.hpp"

using namespace phasesync_sim;

namespace {

const KinematicHuman& human() {
  static const auto bank = build_paper_bank();
  static const KinematicHuman h(bank->view());
  return h;
}

double g() {
  return ImuModelConfig().gravity_mps2;
}

// A script with every feature: variant and cadence changes and a standstill.
GaitScript busy_script(double duration_s) {
  GaitScript s;
  s.duration_s = duration_s;
  s.segments = {{0.0, 1.0, 0}, {6.0, 1.5, 8}, {12.0, 0.6, 1}, {18.0, 1.2, 9}};
  s.standstills = {{14.5, 1.5}};
  return s;
}

phasesync::ImuRecording record(const GaitScript& script, const ImuModelConfig& config,
                               const ImuRealization& realization, std::uint64_t seed = 3,
                               double initial_phase = 0.25) {
  const HumanWalk walk(human(), script, initial_phase, config.kinematic_step_s);
  Rng rng(seed);
  return simulate_imu_recording(walk, script.duration_s, config, realization, rng);
}

ImuRealization nominal_mounts(const ImuModelConfig& config) {
  Rng rng(1);
  return draw_imu_realization(config, human().model(), rng);  // spreads 0 in noiseless()
}

double channel(const phasesync::ImuRecording& r, std::size_t k, const char* name) {
  for (int c = 0; c < phasesync::kImuChannels; ++c) {
    if (std::string(phasesync::imu_channel_name(c)) == name) return r.imu[k][std::size_t(c)];
  }
  FAIL("no channel " << name);
  return 0.0;
}

// Sample mean and standard deviation.
std::pair<double, double> mean_sd(const std::vector<double>& x) {
  double m = 0.0;
  for (const double v : x) m += v;
  m /= double(x.size());
  double s = 0.0;
  for (const double v : x) s += (v - m) * (v - m);
  return {m, std::sqrt(s / double(x.size() - 1))};
}

}  // namespace

TEST_CASE("IMU at rest reads +g along the sensor's up axis", "[imu]") {
  const ImuModelConfig config = ImuModelConfig::noiseless();
  REQUIRE(config.validate());
  ImuRealization mounts = nominal_mounts(config);
  const phasesync::ImuRecording rest = record(GaitScript::standing(5.0), config, mounts);
  REQUIRE(rest.size() > 90);
  for (std::size_t k = 0; k < rest.size(); ++k) {
    for (const char* imu : {"thigh", "shank"}) {
      const std::string p(imu);
      CHECK(channel(rest, k, (p + "_acc_x").c_str()) == Approx(0.0).margin(1e-6));
      CHECK(channel(rest, k, (p + "_acc_y").c_str()) == Approx(0.0).margin(1e-6));
      CHECK(channel(rest, k, (p + "_acc_z").c_str()) == Approx(g()).margin(1e-6));
      CHECK(channel(rest, k, (p + "_gyro_y").c_str()) == Approx(0.0).margin(1e-9));
      CHECK(channel(rest, k, (p + "_pitch").c_str()) == Approx(0.0).margin(1e-12));
    }
    CHECK(rest.cadence_scale[k] == 0.0);
  }
  // A tilted mount: the reading is gravity expressed in the tilted frame, still 9.81 in norm.
  mounts.imu[kShankImu].misalignment_roll_rad = 0.1;
  mounts.imu[kShankImu].misalignment_pitch_rad = -0.2;
  mounts.imu[kShankImu].misalignment_yaw_rad = 0.3;
  const phasesync::ImuRecording tilted = record(GaitScript::standing(2.0), config, mounts);
  const Eigen::Vector3d expected =
      sensor_to_world(0.0, mounts.imu[kShankImu]).transpose() * Eigen::Vector3d(0, 0, g());
  for (std::size_t k = 0; k < tilted.size(); ++k) {
    const Eigen::Vector3d f(channel(tilted, k, "shank_acc_x"), channel(tilted, k, "shank_acc_y"),
                            channel(tilted, k, "shank_acc_z"));
    CHECK(f.norm() == Approx(g()).epsilon(1e-9));
    CHECK((f - expected).norm() < 1e-6);
    CHECK(channel(tilted, k, "shank_roll") == Approx(0.1).margin(1e-12));
    CHECK(channel(tilted, k, "shank_pitch") == Approx(-0.2).margin(1e-12));
    CHECK(channel(tilted, k, "shank_yaw") == Approx(0.3).margin(1e-12));
  }
}

TEST_CASE("Noise off: gyro is the derivative of the reported pitch", "[imu]") {
  ImuModelConfig config = ImuModelConfig::noiseless();
  config.sample_rate_hz = 200.0;  // fine enough for a 3-point derivative of the pitch column
  const phasesync::ImuRecording r = record(busy_script(24.0), config, nominal_mounts(config));
  double worst = 0.0, peak = 0.0;
  const double dt = 1.0 / config.sample_rate_hz;
  for (std::size_t k = 2; k + 2 < r.size(); ++k) {
    for (const char* imu : {"thigh", "shank"}) {
      const std::string p(imu);
      // Five-point stencil on the uniform (jitter-free) sample times.
      const auto pitch = [&](std::size_t i) { return channel(r, i, (p + "_pitch").c_str()); };
      const double derivative =
          (-pitch(k + 2) + 8 * pitch(k + 1) - 8 * pitch(k - 1) + pitch(k - 2)) / (12 * dt);
      const double gyro = channel(r, k, (p + "_gyro_y").c_str());
      worst = std::max(worst, std::fabs(gyro - derivative));
      peak = std::max(peak, std::fabs(gyro));
      // A sagittal body with an aligned sensor: nothing on the other axes.
      CHECK(std::fabs(channel(r, k, (p + "_gyro_x").c_str())) < 1e-12);
      CHECK(std::fabs(channel(r, k, (p + "_gyro_z").c_str())) < 1e-12);
    }
  }
  INFO("worst |gyro - d pitch/dt| " << worst << " rad/s, peak gyro " << peak << " rad/s");
  CHECK(peak > 5.0);    // the shank swings at several rad/s: the comparison is not trivial
  CHECK(worst < 0.01);  // the five-point stencil's own error at 200 Hz
}

TEST_CASE("Noise off: accelerometer equals an independent rigid-body specific force", "[imu]") {
  const ImuModelConfig config = ImuModelConfig::noiseless();
  const ImuRealization mounts = nominal_mounts(config);
  const GaitScript script = busy_script(24.0);
  const HumanWalk walk(human(), script, 0.25, config.kinematic_step_s);
  Rng rng(3);
  const phasesync::ImuRecording r =
      simulate_imu_recording(walk, script.duration_s, config, mounts, rng);
  const double h = walk.step_s();
  const double thigh = human().model().thigh_length_m;
  // Planar rotation about +y applied to (x, z).
  const auto rot = [](double psi, double x, double z) {
    return Eigen::Vector2d(x * std::cos(psi) + z * std::sin(psi),
                           -x * std::sin(psi) + z * std::cos(psi));
  };
  // Rigid-body acceleration of both sensor points at node n from central differences of the
  // joint angles and the root: a_P = a_O + alpha x r + omega x (omega x r), chained hip -> knee.
  const auto node_accel = [&](long n, Eigen::Vector2d out[2], double pitch[2]) {
    HumanPose p[3];
    for (int m = 0; m < 3; ++m) p[m] = walk.node_pose(n - 1 + m);
    const auto d1 = [&](auto f) { return (f(p[2]) - f(p[0])) / (2 * h); };
    const auto d2 = [&](auto f) { return (f(p[2]) - 2 * f(p[1]) + f(p[0])) / (h * h); };
    const auto psi_t = [](const HumanPose& q) { return -q.joint_position_rad[0]; };
    const auto psi_s = [](const HumanPose& q) {
      return -q.joint_position_rad[0] + q.joint_position_rad[2];
    };
    const Eigen::Vector2d a_hip(d2([](const HumanPose& q) { return q.root_x_m; }),
                                d2([](const HumanPose& q) { return q.root_z_m; }));
    // In the x-z plane with omega = w y: alpha x r = a (r_z, -r_x), omega x (omega x r) = -w^2 r.
    const auto rigid = [](const Eigen::Vector2d& r, double w, double a) -> Eigen::Vector2d {
      return Eigen::Vector2d(a * r.y(), -a * r.x()) - w * w * r;
    };
    const double wt = d1(psi_t), at = d2(psi_t), ws = d1(psi_s), as = d2(psi_s);
    const double pt = psi_t(p[1]), ps = psi_s(p[1]);
    const ImuInstance& mt = mounts.imu[kThighImu];
    const ImuInstance& ms = mounts.imu[kShankImu];
    out[0] = a_hip + rigid(rot(pt, mt.anterior_m, -mt.along_m), wt, at);
    const Eigen::Vector2d a_knee = a_hip + rigid(rot(pt, 0.0, -thigh), wt, at);
    out[1] = a_knee + rigid(rot(ps, ms.anterior_m, -ms.along_m), ws, as);
    pitch[0] = pt;
    pitch[1] = ps;
  };
  double worst = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double u = (r.time_s[k] - walk.begin_s()) / h;
    const long n = long(std::floor(u));
    const double w = u - double(n);
    Eigen::Vector2d a0[2], a1[2];
    double p0[2], p1[2];
    node_accel(n, a0, p0);
    node_accel(n + 1, a1, p1);
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector2d a = (1 - w) * a0[i] + w * a1[i];
      const double pitch = (1 - w) * p0[i] + w * p1[i];
      // Specific force a - g, g = (0, 0, -9.81), in the sensor (= segment) frame: R_y(psi)^T.
      const Eigen::Vector2d f = rot(-pitch, a.x(), a.y() + g());
      const double* c = r.imu[k].data() + 9 * i;
      worst = std::max({worst, std::fabs(c[0] - f.x()), std::fabs(c[2] - f.y())});
      peak = std::max(peak, std::fabs(c[0]));
      CHECK(c[1] == Approx(0.0).margin(1e-9));
    }
  }
  INFO("worst |acc - independent specific force| " << worst << " m/s^2, peak |acc_x| " << peak);
  CHECK(peak > 10.0);
  CHECK(worst < 0.01);
}

TEST_CASE("The smooth human stays on the bank's frames", "[imu]") {
  static const auto bank = build_paper_bank();
  const auto view = bank->view();
  double worst = 0.0;
  for (int v = 0; v < view.num_variants(); ++v) {
    GaitCommand c;
    c.variant_from = c.variant_to = v;
    for (int i = 0; i < view.frames_per_cycle(); ++i) {
      const double phase = double(i) / view.frames_per_cycle();
      // The progression is the stride times the unwrapped phase; the rest is the periodic part.
      const double progression = (3.0 + phase) * human().stride_m(v);
      const HumanPose p = human().pose(3.0 + phase, progression, c);
      const phasesync::MotionFrame<double>& f = view.frame(v, i);
      for (int j = 0; j < 6; ++j) {
        worst = std::max(worst, std::fabs(p.joint_position_rad[j] - f.joint_position_rad[j]));
      }
      CHECK(p.root_z_m == Approx(f.bodies[0].position_m.z()).margin(2e-3));
      CHECK(p.root_x_m - 3.0 * human().stride_m(v) ==
            Approx(f.bodies[0].position_m.x()).margin(2e-3));
    }
  }
  INFO("worst joint deviation from the frames " << worst * 180 / M_PI << " deg");
  CHECK(worst * 180 / M_PI < 0.1);
}

TEST_CASE("Script truth: cadence, phase rate and the neutral standstill", "[imu]") {
  const ImuModelConfig config = ImuModelConfig::noiseless();
  const phasesync::ImuRecording r = record(busy_script(24.0), config, nominal_mounts(config));
  const double f_nom = human().nominal_frequency_hz();
  for (std::size_t k = 0; k + 1 < r.size(); ++k) {
    const double t = r.time_s[k];
    if (t > 2.5 && t < 5.5) {  // inside segment 0, cadence 1.0, before the next ramp
      CHECK(r.cadence_scale[k] == Approx(1.0));
      double dphi = r.phase_cycles[k + 1] - r.phase_cycles[k];
      if (dphi < 0) dphi += 1.0;
      CHECK(dphi == Approx(f_nom * (r.time_s[k + 1] - t)).epsilon(1e-6));
    }
    if (t > 15.4 && t < 16.7) {  // standstill hold: 14.5 + 0.8 ramp .. + 1.5 hold
      CHECK(r.cadence_scale[k] == 0.0);
      for (const double q : r.angles_rad[k]) CHECK(q == Approx(0.0).margin(1e-12));
    }
  }
}

TEST_CASE("Noise and per-recording draws have the configured statistics", "[imu]") {
  ImuModelConfig config = ImuModelConfig::noiseless();
  config.sample_rate_hz = 100.0;
  config.accel_noise_mps2 = 0.05;
  config.gyro_noise_radps = 0.01;
  config.tilt_noise_rad = 0.0087;
  config.yaw_noise_rad = 0.0175;
  const phasesync::ImuRecording r =
      record(GaitScript::standing(200.0), config, nominal_mounts(config));
  REQUIRE(r.size() == Approx(20000).margin(1));
  const double expected[9] = {0.05, 0.05, 0.05, 0.01, 0.01, 0.01, 0.0087, 0.0087, 0.0175};
  const double truth[9] = {0, 0, g(), 0, 0, 0, 0, 0, 0};
  for (int c = 0; c < phasesync::kImuChannels; ++c) {
    std::vector<double> x;
    for (const auto& row : r.imu) x.push_back(row[std::size_t(c)]);
    const auto [m, sd] = mean_sd(x);
    INFO(phasesync::imu_channel_name(c) << ": mean " << m << ", sd " << sd);
    // SD of a sample SD is sigma / sqrt(2N) = 0.5 %: 3 % is six of those.
    CHECK(sd == Approx(expected[c % 9]).epsilon(0.03));
    CHECK(std::fabs(m - truth[c % 9]) < 5 * expected[c % 9] / std::sqrt(double(x.size())));
  }

  // Per-recording draws of the default config over many recordings.
  const ImuModelConfig d;
  Rng rng(11);
  std::vector<double> acc_bias, gyro_bias, misalignment, tilt, along;
  for (int i = 0; i < 4000; ++i) {
    const ImuRealization z = draw_imu_realization(d, human().model(), rng);
    for (const ImuInstance& m : z.imu) {
      acc_bias.insert(acc_bias.end(), m.accel_bias_mps2.begin(), m.accel_bias_mps2.end());
      gyro_bias.insert(gyro_bias.end(), m.gyro_bias_radps.begin(), m.gyro_bias_radps.end());
      misalignment.insert(misalignment.end(), {m.misalignment_roll_rad, m.misalignment_pitch_rad,
                                               m.misalignment_yaw_rad});
      tilt.insert(tilt.end(), {m.roll_error_rad, m.pitch_error_rad});
    }
    along.push_back(z.imu[kThighImu].along_m / human().model().thigh_length_m);
  }
  CHECK(mean_sd(acc_bias).second == Approx(d.accel_bias_sigma_mps2).epsilon(0.03));
  CHECK(mean_sd(gyro_bias).second == Approx(d.gyro_bias_sigma_radps).epsilon(0.03));
  CHECK(mean_sd(misalignment).second == Approx(d.thigh.misalignment_sigma_rad).epsilon(0.03));
  CHECK(mean_sd(tilt).second == Approx(d.tilt_error_sigma_rad).epsilon(0.03));
  const auto [lo, hi] = std::minmax_element(along.begin(), along.end());
  CHECK(*lo >= d.thigh.along_fraction - d.thigh.along_fraction_spread);
  CHECK(*hi <= d.thigh.along_fraction + d.thigh.along_fraction_spread);
  CHECK(*hi - *lo > 1.9 * d.thigh.along_fraction_spread);  // the spread is really drawn
}

TEST_CASE("Bias random walk grows as sigma^2 t", "[imu]") {
  ImuModelConfig config = ImuModelConfig::noiseless();
  config.sample_rate_hz = 10.0;
  config.gyro_bias_walk_radps_per_sqrt_s = 0.01;
  const ImuRealization mounts = nominal_mounts(config);
  std::vector<double> end_values;
  double elapsed = 0.0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    const phasesync::ImuRecording r = record(GaitScript::standing(25.0), config, mounts, seed);
    end_values.push_back(channel(r, r.size() - 1, "thigh_gyro_y"));
    elapsed = r.time_s.back();
  }
  // SD of the SD estimate over 400 draws is about 3.5 %.
  CHECK(mean_sd(end_values).second == Approx(0.01 * std::sqrt(elapsed)).epsilon(0.12));
}

TEST_CASE("Timestamp jitter is bounded and dropouts leave gaps", "[imu]") {
  ImuModelConfig config;  // defaults: 19.75 Hz, +-5 % jitter
  const ImuRealization mounts = nominal_mounts(config);
  const phasesync::ImuRecording r = record(busy_script(24.0), config, mounts);
  const double period = 1.0 / config.sample_rate_hz;
  double lo = 1e9, hi = -1e9;
  for (std::size_t k = 1; k < r.size(); ++k) {
    const double rel = (r.time_s[k] - r.time_s[k - 1]) / period - 1.0;
    lo = std::min(lo, rel);
    hi = std::max(hi, rel);
  }
  CHECK(lo >= -config.timestamp_jitter - 1e-9);
  CHECK(hi <= config.timestamp_jitter + 1e-9);
  CHECK(hi - lo > 1.5 * config.timestamp_jitter);  // jitter is applied, not just bounded
  CHECK(r.size() == Approx(24.0 * config.sample_rate_hz).margin(3));

  config.dropout_probability = 0.05;
  const phasesync::ImuRecording d = record(busy_script(24.0), config, mounts);
  int gaps = 0;
  for (std::size_t k = 1; k < d.size(); ++k) {
    const double steps = (d.time_s[k] - d.time_s[k - 1]) / period;
    if (steps > 1.5) ++gaps;
    CHECK(steps < config.dropout_max_samples + 1.5);
  }
  CHECK(gaps > 5);
  CHECK(d.size() < r.size());
}

TEST_CASE("Recordings are deterministic per seed", "[imu]") {
  ImuCorpusOptions o;
  o.script.duration_s = 30.0;
  ImuCorpusRecordingInfo i1, i2, i3;
  const phasesync::ImuRecording a = generate_corpus_recording(human(), o, 2, i1);
  const phasesync::ImuRecording b = generate_corpus_recording(human(), o, 2, i2);
  const phasesync::ImuRecording c = generate_corpus_recording(human(), o, 3, i3);
  CHECK(a.time_s == b.time_s);
  CHECK(a.imu == b.imu);
  CHECK(a.angles_rad == b.angles_rad);
  CHECK(a.phase_cycles == b.phase_cycles);
  CHECK(i1.seed == i2.seed);
  CHECK(i1.seed != i3.seed);
  CHECK(a.imu != c.imu);
}

TEST_CASE("Config and script validation explain bad fields", "[imu]") {
  CHECK(ImuModelConfig().validate());
  CHECK(GaitScriptConfig().validate());
  ImuModelConfig c;
  c.gyro_noise_radps = -1.0;
  CHECK_FALSE(c.validate());
  c = ImuModelConfig();
  c.timestamp_jitter = 0.7;
  CHECK(std::string(c.validate().message).find("timestamp_jitter") != std::string::npos);
  c = ImuModelConfig();
  c.thigh.along_fraction = 0.95;
  CHECK_FALSE(c.validate());
  c = ImuModelConfig();
  c.kinematic_step_s = 0.02;
  CHECK_FALSE(c.validate());
  GaitScriptConfig s;
  s.segment_min_s = 1.0;  // shorter than the ramp
  CHECK_FALSE(s.validate());
  GaitScript bad = busy_script(10.0);
  CHECK(bad.validate(human().num_variants()));
  bad.segments[2].variant = 17;
  CHECK_FALSE(bad.validate(human().num_variants()));
  Rng rng(5);
  const GaitScript drawn = random_gait_script(GaitScriptConfig(), human().num_variants(), rng);
  CHECK(drawn.validate(human().num_variants()));
}

TEST_CASE("The corpus generator's files load with the library loader", "[imu]") {
  ImuCorpusOptions o;
  o.out_dir = (std::filesystem::temp_directory_path() /
               ("phasesync_imu_corpus_" + std::to_string(::getpid())))
                  .string();
  o.recordings = 3;
  o.script.duration_s = 20.0;
  o.seed = 9;
  o.overwrite = true;  // a rerun of the test with the same pid
  ImuCorpusSummary summary;
  std::string error;
  REQUIRE(write_imu_corpus(human(), o, summary, &error));
  CHECK_NOTHROW(require_complete_output(o.out_dir));
  o.overwrite = false;
  ImuCorpusSummary again;
  CHECK_FALSE(write_imu_corpus(human(), o, again, &error));
  CHECK_THAT(error, Catch::Contains("--overwrite"));
  o.overwrite = true;
  CHECK(summary.test_recording == 2);
  std::size_t total = 0;
  for (int i = 0; i < o.recordings; ++i) {
    phasesync::ImuRecording loaded;
    REQUIRE(phasesync::load_imu_recording(o.out_dir + "/" + summary.recordings[std::size_t(i)].file,
                                          loaded, &error));
    ImuCorpusRecordingInfo info;
    const phasesync::ImuRecording made = generate_corpus_recording(human(), o, i, info);
    CHECK(loaded.has_truth);
    CHECK(loaded.time_s == made.time_s);  // bit-exact through the text file
    CHECK(loaded.imu == made.imu);
    CHECK(loaded.angles_rad == made.angles_rad);
    CHECK(loaded.cadence_scale == made.cadence_scale);
    CHECK(loaded.size() == Approx(20.0 * 19.75).margin(4));
    CHECK(summary.recordings[std::size_t(i)].split == (i == 2 ? "test" : "train"));
    total += loaded.size();
  }
  CHECK(total == summary.total_samples);
  const Json corpus = read_json_file(o.out_dir + "/corpus.json");
  CHECK(corpus.at("split").at("test_recordings") == Json::array({2}));
  REQUIRE(corpus.at("files").size() == 3);
  CHECK(corpus.at("files").at(1).at("file") == "recording_01.csv");
  CHECK(corpus.at("files").at(2).at("split") == "test");
  CHECK(corpus.at("total_samples") == summary.total_samples);
  std::filesystem::remove_all(o.out_dir);
}
