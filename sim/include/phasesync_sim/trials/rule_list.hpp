// The rate rules a study runs (--rules) and the comma-separated lists its options take.
#pragma once

#include <string>
#include <vector>

#include "phasesync/phase_synchronizer.hpp"

namespace phasesync_sim {

// A rate rule under test: its table label ("FC", "FC-reset", "RRC", "HCA") and the library rule.
struct RuleSpec {
  std::string label;
  phasesync::RateRule rule = phasesync::RateRule::HumanClockAnchored;
};
// Parses a comma-separated list of labels (case-insensitive; "FC-cont" = "FC"); throws
// std::invalid_argument on an unknown label or an empty list.
std::vector<RuleSpec> parse_rules(const std::string& list);
// The items of a comma-separated list, trimmed of blanks; empty items are dropped.
std::vector<std::string> split_list(const std::string& list);
std::string lowercase(std::string text);

}  // namespace phasesync_sim
