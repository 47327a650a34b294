// phasesync-imu-corpus: the synthetic IMU corpus for the gait kinematics reconstruction (paper
// Section IV, VIII-A). Writes recording_00.csv ... (the CSV format of
// include/phasesync/imu_recording.hpp) and corpus.json into --out; docs/imu-corpus.md.
//
//   phasesync-imu-corpus --out runs/imu_corpus                      (6 x 240 s, seed 1)
//   phasesync-imu-corpus --out /tmp/c --recordings 2 --duration-s 30 --seed 7 --split
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <string>

#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/human/imu_model.hpp"

int main(int argc, char** argv) {
  phasesync_sim::ImuCorpusOptions o;
  bool split = false;
  CLI::App app{
      "phasesync-imu-corpus: synthetic two-IMU walking recordings with joint-angle "
      "targets (docs/imu-corpus.md)"};
  app.add_option("--out", o.out_dir, "output directory (complete or absent)")
      ->type_name("DIR")
      ->capture_default_str();
  app.add_flag("--overwrite", o.overwrite, "replace an earlier corpus in --out");
  app.add_option("--recordings", o.recordings, "number of recordings")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--duration-s", o.script.duration_s, "length of each recording in s")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 36000.0));
  app.add_option("--seed", o.seed, "corpus seed (recording seeds derive from it)")
      ->capture_default_str();
  app.add_option("--rate-hz", o.imu.sample_rate_hz, "nominal IMU sample rate in Hz")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 200.0));
  app.add_option("--test-recording", o.test_recording,
                 "index of the held-out test file (-1 = the last one)")
      ->capture_default_str();
  app.add_flag("--split", split, "print the train/test split per file (samples, 32-windows)");
  CLI11_PARSE(app, argc, argv);

  const auto start = std::chrono::steady_clock::now();
  try {
    const auto bank = phasesync_sim::build_paper_bank();
    const phasesync_sim::KinematicHuman human(bank->view());
    phasesync_sim::ImuCorpusSummary summary;
    std::string error;
    if (!phasesync_sim::write_imu_corpus(human, o, summary, &error)) {
      std::fprintf(stderr, "phasesync-imu-corpus: %s\n", error.c_str());
      return 1;
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("wrote %d recordings, %zu samples, to %s in %.2f s (test file: %s)\n", o.recordings,
                summary.total_samples, o.out_dir.c_str(), seconds,
                summary.recordings[std::size_t(summary.test_recording)].file.c_str());
    if (split) {
      // The model consumes trailing 32-sample windows (Section IV); a window never crosses a
      // file, so a whole-file hold-out shares no sample between train and test.
      constexpr std::size_t kWindow = 32;
      std::size_t windows[2] = {0, 0}, samples[2] = {0, 0};
      std::printf("%-18s %-5s %8s %8s\n", "file", "split", "samples", "windows");
      for (const auto& r : summary.recordings) {
        const std::size_t w = r.samples >= kWindow ? r.samples - kWindow + 1 : 0;
        const int k = r.split == "test" ? 1 : 0;
        windows[k] += w;
        samples[k] += r.samples;
        std::printf("%-18s %-5s %8zu %8zu\n", r.file.c_str(), r.split.c_str(), r.samples, w);
      }
      std::printf("train: %zu samples, %zu windows; test: %zu samples, %zu windows\n", samples[0],
                  windows[0], samples[1], windows[1]);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "phasesync-imu-corpus: %s\n", e.what());
    return 1;
  }
  return 0;
}
