#include "phasesync_sim/report/report.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

void write_reports(const TrialStudy& study, const std::string& out_dir, const RunInfo& info,
                   const std::vector<TrialRecord>& records,
                   const phasesync::MotionBankView<double>& bank,
                   const std::vector<std::string>& series_dirs) {
  std::filesystem::create_directories(out_dir);
  write_json_file(out_dir + "/summary.json", summary(study, info, records));
  std::vector<std::string> notes;
  study.write_figures({out_dir, info, records, bank, series_dirs}, notes);
  std::ofstream f(out_dir + "/table.md");
  if (!f) throw std::runtime_error("cannot write " + out_dir + "/table.md");
  f << study.table(info, records);
  if (!notes.empty()) {
    f << "\nNotes:\n";
    for (const std::string& n : notes) f << "- " << n << '\n';
  }
  f << "\n"
    << records.size() << " trials; wall time " << fixed(info.wall_time_s, 1) << " s"
    << (info.shards_merged > 1 ? " (sum over " + std::to_string(info.shards_merged) + " shards)"
                               : "")
    << "; " << info.version << ".\n";
}

}  // namespace phasesync_sim
