// phasesync-real-eval: the human-phase estimator, the reconstruction chain and the time-based
// baseline on recordings from people, scored against their heel-strike truth
// (docs/real-data.md). Writes summary.json, table.md, samples.csv and one SVG per recording.
//
//   phasesync-real-eval data/real/*.csv --out out/real            (the committed TUM walks)
//   phasesync-real-eval my_walk.csv --out /tmp/mine                (a user's gait-signal CSV)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/human/estimator_settings.hpp"
#include "phasesync_sim/human/human_sensing.hpp"
#include "phasesync_sim/human/real_eval.hpp"
#include "phasesync_sim/human/time_based_phase.hpp"
#include "phasesync_sim/report/output_directory.hpp"

int main(int argc, char** argv) {
  std::vector<std::string> files;
  std::string out_dir = "out/real";
  std::string reconstructor = phasesync_sim::real_reconstructor_path();
  phasesync_sim::RealEvalConfig cfg;
  bool no_chain = false, quiet = false, overwrite = false;
  CLI::App app{"phasesync-real-eval: the human phase on real recordings (docs/real-data.md)"};
  app.add_option("files", files, "recording CSVs (docs/imu-corpus.md) or gait-signal CSVs")
      ->type_name("CSV...")
      ->required();
  app.add_option("--out", out_dir, "output directory (complete or absent)")
      ->type_name("DIR")
      ->capture_default_str();
  app.add_flag("--overwrite", overwrite, "replace an earlier run in --out");
  app.add_option(
         "--reconstructor", reconstructor,
         "joint-angle reconstructor for the chain (default: the one trained on the real walks; "
         "the synthetic-trained one is data/models/joint_angle_reconstructor.safetensors)")
      ->type_name("FILE")
      ->capture_default_str();
  app.add_flag("--no-chain", no_chain, "skip the 18-channel reconstruction chain");
  app.add_option("--skip-s", cfg.skip_s, "unscored start of every recording, s")
      ->type_name("SECONDS")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--use-thigh-rate", cfg.use_thigh_rate,
                 "feed the thigh gyro to the estimator's phase portrait (true/false)")
      ->type_name("BOOL")
      ->capture_default_str();
  std::vector<std::string> sets;
  // One value per --set, so a recording after it is not taken for a second override.
  app.add_option("--set", sets, "override an estimator field, name=value (repeatable)")
      ->type_name("NAME=VALUE")
      ->allow_extra_args(false)
      ->take_all();
  app.add_flag("--quiet", quiet, "do not print the table");
  CLI11_PARSE(app, argc, argv);
  if (!no_chain) cfg.reconstructor_path = reconstructor;
  for (const std::string& kv : sets) {
    std::string error;
    if (!phasesync_sim::set_estimator_field(cfg.estimator, kv, error)) {
      std::fprintf(stderr, "phasesync-real-eval: %s\n", error.c_str());
      return 2;
    }
  }
  // The baseline's event phase: the paper bank's left hip crossing (as in `phasesync-sim human`).
  const auto bank = phasesync_sim::build_paper_bank();
  cfg.baseline_event_phase_cycles = phasesync_sim::upward_mean_crossing_phase_cycles(
      bank->view(), 0, phasesync::index(phasesync::Joint::LeftHip));
  cfg.baseline_time_constant_s = cfg.estimator.normalizer_time_constant_s;

  std::vector<phasesync_sim::GaitSignal> signals;
  for (const std::string& f : files) {
    phasesync_sim::GaitSignal s;
    std::string error;
    if (!phasesync_sim::load_gait_signal(f, s, &error)) {
      std::fprintf(stderr, "phasesync-real-eval: %s\n", error.c_str());
      return 1;
    }
    signals.push_back(std::move(s));
  }
  try {
    // Refused before the evaluation, not after it (output_directory.hpp).
    phasesync_sim::require_replaceable_output(out_dir, overwrite);
    const phasesync_sim::RealEvalResult result = phasesync_sim::evaluate_real(signals, cfg);
    phasesync_sim::write_real_eval(result, signals, out_dir, overwrite);
    if (!quiet)
      std::printf("%s\nwrote %s\n", phasesync_sim::real_eval_table(result).c_str(),
                  out_dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "phasesync-real-eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
