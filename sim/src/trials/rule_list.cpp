#include "phasesync_sim/trials/rule_list.hpp"

#include <cctype>
#include <sstream>
#include <stdexcept>

namespace phasesync_sim {

using phasesync::RateRule;

std::string lowercase(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

std::vector<RuleSpec> parse_rules(const std::string& list) {
  std::vector<RuleSpec> rules;
  for (const std::string& item : split_list(list)) {
    const std::string l = lowercase(item);
    if (l == "fc" || l == "fc-cont" || l == "fixed-clock") {
      rules.push_back({"FC", RateRule::FixedClock});
    } else if (l == "fc-reset" || l == "reset") {
      rules.push_back({"FC-reset", RateRule::FixedClockReset});
    } else if (l == "rrc") {
      rules.push_back({"RRC", RateRule::RobotRelative});
    } else if (l == "hca") {
      rules.push_back({"HCA", RateRule::HumanClockAnchored});
    } else {
      throw std::invalid_argument("unknown rule '" + item + "' (FC, FC-reset, RRC, HCA)");
    }
  }
  if (rules.empty()) throw std::invalid_argument("empty rule list");
  return rules;
}

}  // namespace phasesync_sim
