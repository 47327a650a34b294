// summary.json of a trial study (docs/summary-schema.md): the run's identity and configuration,
// every rule's summary, then the study's own sections (TrialStudy::add_summary).
#pragma once

#include <string>
#include <vector>

#include "phasesync_sim/report/json_output.hpp"
#include "phasesync_sim/report/report_vocabulary.hpp"

namespace phasesync_sim {

class TrialStudy;

// The summary of a study's records as JSON, and as the text written to summary.json.
Json summary(const TrialStudy& study, const RunInfo& info, const std::vector<TrialRecord>& records);
std::string summary_json(const TrialStudy& study, const RunInfo& info,
                         const std::vector<TrialRecord>& records);

// One rule's entry ("rules", "shams"); the primary figures, then the secondary ones.
Json rule_json(const RuleSummary& s);
// The grid's tracking figures of a set of trials (conditions, cadence rows, totals), added to `j`.
void add_tracking_json(Json& j, const RuleSummary& s);

}  // namespace phasesync_sim
