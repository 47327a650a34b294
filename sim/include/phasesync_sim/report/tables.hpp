// Building blocks of a study's table.md (Markdown laid out like the paper's tables).
#pragma once

#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "phasesync_sim/report/report_vocabulary.hpp"

namespace phasesync_sim {

// One line on the policy, free mode or harness, seed and the human phase the rules were given.
std::string harness_note(const RunInfo& info);

using RuleCell = std::function<std::string(const RuleSummary&)>;

// The head of a table with one column per rule: "| Metric | <rules> [| <paper>] |" and its rule
// line; `paper` (the header of a last column of the paper's figures) may be null.
void rule_table_head(std::ostringstream& md, const std::vector<RuleSummary>& rules,
                     bool reacquisition_labels, const char* paper);
// One row of such a table: the metric, `cell` of every rule and, when not null, the paper's.
void rule_table_row(std::ostringstream& md, const std::string& metric,
                    const std::vector<RuleSummary>& rules, const RuleCell& cell, const char* paper);
// A row given as data: its metric, the cell of a rule, the paper's figures (or null).
struct RuleRow {
  std::string metric;
  RuleCell cell;
  const char* paper = nullptr;
};
void rule_table_rows(std::ostringstream& md, const std::vector<RuleSummary>& rules,
                     const std::vector<RuleRow>& rows);
// The cell of a mean with fixed decimals.
RuleCell fixed_cell(double RuleSummary::*field, int decimals);
// "<completed> / <falls>".
std::string completed_and_falls(const RuleSummary& s);
// The rows of a run with --sensed-human (phi_h estimate, validity, reconstruction); none
// otherwise.
void sensed_human_rows(std::ostringstream& md, const std::vector<RuleSummary>& rules);

}  // namespace phasesync_sim
