// The reports of a trial study's run (docs/summary-schema.md): summary.json, table.md and the
// figures, written from the trial records. The parts live by concern: the shared vocabulary
// (report_vocabulary.hpp), the trials files and merge (trial_records.hpp), the summary
// (summary.hpp), table building blocks (tables.hpp) and shared figures (figures.hpp); what is
// particular to a study is in its file in sim/src/studies/.
#pragma once

#include <string>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/report/figures.hpp"
#include "phasesync_sim/report/report_vocabulary.hpp"
#include "phasesync_sim/report/summary.hpp"
#include "phasesync_sim/report/tables.hpp"
#include "phasesync_sim/report/trial_records.hpp"

namespace phasesync_sim {

class TrialStudy;

// Writes summary.json, table.md and the study's figures into out_dir. Time series for figures are
// read from <dir>/rollouts/<name>.csv for the first of `series_dirs` that has them (figures whose
// series are missing are skipped with a note in table.md).
void write_reports(const TrialStudy& study, const std::string& out_dir, const RunInfo& info,
                   const std::vector<TrialRecord>& records,
                   const phasesync::MotionBankView<double>& bank,
                   const std::vector<std::string>& series_dirs);

}  // namespace phasesync_sim
