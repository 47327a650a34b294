// The synthetic IMU corpus (docs/imu-corpus.md): recordings of the kinematic human with randomly
// drawn gait scripts and IMU mountings, and corpus.json describing every draw.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <utility>

#include "phasesync_sim/human/imu_model.hpp"
#include "phasesync_sim/report/json_output.hpp"
#include "phasesync_sim/report/output_directory.hpp"

namespace phasesync_sim {

using phasesync::Validation;

namespace {

std::uint64_t recording_seed(std::uint64_t corpus_seed, int index) {
  // Distinct, well-spread streams per recording; Rng itself mixes through splitmix64.
  return corpus_seed * 0x9E3779B97F4A7C15ull + std::uint64_t(index) * 0xD1B54A32D192ED03ull + 1;
}

Json triple(const std::array<double, 3>& v) {
  return Json::array({v[0], v[1], v[2]});
}

Json mount_json(const ImuMountConfig& m) {
  return {{"along_fraction", m.along_fraction},
          {"along_fraction_spread", m.along_fraction_spread},
          {"anterior_m", m.anterior_m},
          {"anterior_spread_m", m.anterior_spread_m},
          {"misalignment_sigma_rad", m.misalignment_sigma_rad}};
}

Json script_config_json(const GaitScriptConfig& g) {
  return {{"duration_s", g.duration_s},
          {"segment_min_s", g.segment_min_s},
          {"segment_max_s", g.segment_max_s},
          {"cadence_min", g.cadence_min},
          {"cadence_max", g.cadence_max},
          {"ramp_s", g.ramp_s},
          {"standstill_probability", g.standstill_probability},
          {"standstill_min_s", g.standstill_min_s},
          {"standstill_max_s", g.standstill_max_s},
          {"standstill_ramp_s", g.standstill_ramp_s}};
}

Json imu_config_json(const ImuModelConfig& c) {
  return {{"sample_rate_hz", c.sample_rate_hz},
          {"timestamp_jitter", c.timestamp_jitter},
          {"dropout_probability", c.dropout_probability},
          {"dropout_max_samples", c.dropout_max_samples},
          {"gravity_mps2", c.gravity_mps2},
          {"kinematic_step_s", c.kinematic_step_s},
          {"thigh", mount_json(c.thigh)},
          {"shank", mount_json(c.shank)},
          {"accel_noise_mps2", c.accel_noise_mps2},
          {"accel_bias_sigma_mps2", c.accel_bias_sigma_mps2},
          {"accel_bias_walk_mps2_per_sqrt_s", c.accel_bias_walk_mps2_per_sqrt_s},
          {"gyro_noise_radps", c.gyro_noise_radps},
          {"gyro_bias_sigma_radps", c.gyro_bias_sigma_radps},
          {"gyro_bias_walk_radps_per_sqrt_s", c.gyro_bias_walk_radps_per_sqrt_s},
          {"tilt_noise_rad", c.tilt_noise_rad},
          {"yaw_noise_rad", c.yaw_noise_rad},
          {"tilt_error_sigma_rad", c.tilt_error_sigma_rad},
          {"yaw_drift_rate_sigma_radps", c.yaw_drift_rate_sigma_radps},
          {"yaw_walk_rad_per_sqrt_s", c.yaw_walk_rad_per_sqrt_s}};
}

// One recording's entry: its file, split, seed, script and the IMUs' drawn mounting and errors.
Json recording_json(const ImuCorpusRecordingInfo& info) {
  Json segments = Json::array(), standstills = Json::array(), imus = Json::array();
  for (const GaitSegment& s : info.script.segments) {
    segments.push_back(
        {{"start_s", s.start_s}, {"cadence_scale", s.cadence_scale}, {"variant", s.variant}});
  }
  for (const Standstill& s : info.script.standstills) {
    standstills.push_back({{"start_s", s.start_s}, {"hold_s", s.hold_s}});
  }
  for (int i = 0; i < 2; ++i) {
    const ImuInstance& m = info.realization.imu[std::size_t(i)];
    imus.push_back(
        {{"segment", i == kThighImu ? "left_thigh" : "left_shank"},
         {"along_m", m.along_m},
         {"anterior_m", m.anterior_m},
         {"misalignment_rpy_rad",
          triple({m.misalignment_roll_rad, m.misalignment_pitch_rad, m.misalignment_yaw_rad})},
         {"accel_bias_mps2", triple(m.accel_bias_mps2)},
         {"gyro_bias_radps", triple(m.gyro_bias_radps)},
         {"roll_error_rad", m.roll_error_rad},
         {"pitch_error_rad", m.pitch_error_rad},
         {"yaw_drift_rate_radps", m.yaw_drift_rate_radps}});
  }
  return {{"file", info.file},
          {"split", info.split},
          {"seed", info.seed},
          {"samples", info.samples},
          {"initial_phase_cycles", info.initial_phase_cycles},
          {"segments", segments},
          {"standstills", standstills},
          {"imu", imus}};
}

std::string recording_file_name(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "recording_%02d.csv", index);
  return buf;
}

int resolve_test_recording(const ImuCorpusOptions& o) {
  return o.test_recording < 0 ? o.recordings - 1 : o.test_recording;
}

}  // namespace

phasesync::ImuRecording generate_corpus_recording(const KinematicHuman& human,
                                                  const ImuCorpusOptions& options, int index,
                                                  ImuCorpusRecordingInfo& info) {
  const std::uint64_t seed = recording_seed(options.seed, index);
  Rng script_rng(seed), mount_rng(seed ^ 0x5DEECE66Dull), noise_rng(seed ^ 0xB5297A4Dull);
  info.file = recording_file_name(index);
  info.seed = seed;
  info.script = random_gait_script(options.script, human.num_variants(), script_rng);
  info.initial_phase_cycles = script_rng.uniform01();
  info.realization = draw_imu_realization(options.imu, human.model(), mount_rng);
  info.split = index == resolve_test_recording(options) ? "test" : "train";
  const HumanWalk walk(human, info.script, info.initial_phase_cycles, options.imu.kinematic_step_s);
  phasesync::ImuRecording rec = simulate_imu_recording(walk, info.script.duration_s, options.imu,
                                                       info.realization, noise_rng);
  info.samples = rec.size();
  return rec;
}

std::string imu_corpus_json(const ImuCorpusOptions& o, const ImuCorpusSummary& summary) {
  Json files = Json::array();
  for (const ImuCorpusRecordingInfo& info : summary.recordings)
    files.push_back(recording_json(info));
  const Json j = {
      {"generator", "phasesync-imu-corpus"},
      {"seed", o.seed},
      {"recordings", o.recordings},
      {"total_samples", summary.total_samples},
      {"split",
       {{"rule",
         "whole-file hold-out: the test recording is one entire file, so no window overlaps "
         "train and test"},
        {"test_recordings", Json::array({summary.test_recording})}}},
      {"columns", phasesync::detail::imu_recording_columns(true)},
      {"script_config", script_config_json(o.script)},
      {"imu_config", imu_config_json(o.imu)},
      {"files", files}};
  return json_text(j);
}

bool write_imu_corpus(const KinematicHuman& human, const ImuCorpusOptions& options,
                      ImuCorpusSummary& summary, std::string* error) {
  const auto fail = [&](const std::string& m) { return phasesync::detail::fail(error, m); };
  if (options.recordings < 1) return fail("recordings must be >= 1");
  const int test = resolve_test_recording(options);
  if (test >= options.recordings) return fail("test recording index is not in the corpus");
  if (const Validation v = options.script.validate(); !v) return fail(v.message);
  if (const Validation v = options.imu.validate(); !v) return fail(v.message);
  std::optional<StagedOutput> staged;
  try {
    staged.emplace(options.out_dir, options.overwrite);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  const std::string dir = staged->path();
  ImuCorpusSummary s;
  s.test_recording = test;
  for (int i = 0; i < options.recordings; ++i) {
    ImuCorpusRecordingInfo info;
    const phasesync::ImuRecording rec = generate_corpus_recording(human, options, i, info);
    const std::string comment =
        "phasesync-imu-corpus: recording " + std::to_string(i) + " of " +
        std::to_string(options.recordings) + ", split=" + info.split +
        ", corpus seed=" + std::to_string(options.seed) +
        ", recording seed=" + std::to_string(info.seed) +
        "\nsynthetic: kinematic human on the paper motion bank, "
        "LEFT thigh and shank IMUs; script and IMU draw in corpus.json; docs/imu-corpus.md";
    if (!phasesync::save_imu_recording(dir + "/" + info.file, rec, comment, error)) {
      return false;
    }
    s.total_samples += info.samples;
    s.recordings.push_back(std::move(info));
  }
  {
    std::ofstream json(dir + "/corpus.json", std::ios::trunc);
    json << imu_corpus_json(options, s);
    if (!json) return fail(options.out_dir + "/corpus.json: write failed");
  }
  try {
    staged->commit("phasesync-imu-corpus");
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  summary = std::move(s);
  return true;
}

}  // namespace phasesync_sim
