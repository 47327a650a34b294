// phasesync-model-export: the robot as files, a URDF and an MJCF written from ExoskeletonModel
// with the simulator's default gains, ground and physics step (docs/robot-files.md).
//
//   phasesync-model-export --out data/robot --overwrite      (the shipped copies)
//   phasesync-model-export --urdf /tmp/exo.urdf --mjcf /tmp/exo.xml
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "phasesync_sim/model/robot_file_output.hpp"
#include "phasesync_sim/model/robot_files.hpp"

int main(int argc, char** argv) {
  std::string urdf_path, mjcf_path, out_dir;
  bool overwrite = false, quiet = false;
  CLI::App app{
      "phasesync-model-export: the exoskeleton model as URDF and MJCF files "
      "(docs/robot-files.md)"};
  app.add_option("--urdf", urdf_path, "URDF file to write")->type_name("FILE");
  app.add_option("--mjcf", mjcf_path, "MJCF (MuJoCo XML) file to write")->type_name("FILE");
  app.add_option("--out", out_dir,
                 "folder to write phasesync_exo.urdf and phasesync_exo.xml into (instead of "
                 "--urdf and --mjcf)")
      ->type_name("DIR")
      ->excludes("--urdf", "--mjcf");
  app.add_flag("--overwrite", overwrite, "replace files an earlier export wrote (never others)");
  app.add_flag("--quiet", quiet, "print nothing on success");
  CLI11_PARSE(app, argc, argv);
  if (!out_dir.empty()) {
    urdf_path = out_dir + "/phasesync_exo.urdf";
    mjcf_path = out_dir + "/phasesync_exo.xml";
  }
  if (urdf_path.empty() && mjcf_path.empty()) {
    std::fprintf(stderr,
                 "phasesync-model-export: give --out DIR, or --urdf FILE and/or --mjcf FILE\n");
    return 2;
  }

  if (urdf_path == mjcf_path) {
    std::fprintf(stderr, "phasesync-model-export: --urdf and --mjcf name the same file %s\n",
                 urdf_path.c_str());
    return 2;
  }

  try {
    const phasesync_sim::Model model;
    std::vector<std::pair<std::string, std::string>> files;
    if (!urdf_path.empty()) files.emplace_back(urdf_path, phasesync_sim::export_urdf(model));
    if (!mjcf_path.empty()) files.emplace_back(mjcf_path, phasesync_sim::export_mjcf(model));
    // Every refusal before the first write, so a refused run leaves both files as they were.
    for (const auto& f : files) phasesync_sim::require_replaceable_robot_file(f.first, overwrite);
    for (const auto& f : files) {
      phasesync_sim::write_robot_file(f.first, f.second, overwrite);
      if (!quiet) std::printf("wrote %s (%zu bytes)\n", f.first.c_str(), f.second.size());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "phasesync-model-export: %s\n", e.what());
    return 1;
  }
  return 0;
}
