#include "phasesync_sim/human/estimator_settings.hpp"

#include <cstdlib>
#include <map>

namespace phasesync_sim {

bool set_estimator_field(phasesync::HumanPhaseEstimatorConfig<double>& c, const std::string& kv,
                         std::string& error) {
  const std::size_t eq = kv.find('=');
  if (eq == std::string::npos) {
    error = "--set " + kv + ": expected name=value";
    return false;
  }
  const std::string name = kv.substr(0, eq), value = kv.substr(eq + 1);
  const std::map<std::string, double*> fields = {
      {"normalizer_time_constant_s", &c.normalizer_time_constant_s},
      {"integral_leak_time_constant_s", &c.integral_leak_time_constant_s},
      {"coupling_gain", &c.coupling_gain},
      {"frequency_gain", &c.frequency_gain},
      {"reseed_ratio", &c.reseed_ratio},
      {"period_pull_gain", &c.period_pull_gain},
      {"change_gain_boost", &c.change_gain_boost},
      {"change_boost_hold_s", &c.change_boost_hold_s},
      {"shape_learning_rate", &c.shape_learning_rate},
      {"calibration_time_constant_s", &c.calibration_time_constant_s},
      {"portrait_calibration_time_constant_s", &c.portrait_calibration_time_constant_s},
      {"crossing_hysteresis", &c.crossing_hysteresis},
      {"frequency_stability_tolerance", &c.frequency_stability_tolerance},
      {"frequency_average_time_constant_s", &c.frequency_average_time_constant_s},
      {"blend_time_s", &c.blend_time_s},
      {"portrait_min_calibration_s", &c.portrait_min_calibration_s},
      {"disagreement_cycles", &c.disagreement_cycles},
      {"max_disagreement_s", &c.max_disagreement_s},
      {"min_amplitude_rad", &c.min_amplitude_rad},
      {"standstill_timeout_s", &c.standstill_timeout_s},
      {"max_gap_s", &c.max_gap_s}};
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (name == "portrait_fallback" && (value == "true" || value == "false")) {
    c.portrait_fallback = value == "true";
  } else if (name == "min_cycles" && end != value.c_str() && *end == '\0') {
    c.min_cycles = int(v);
  } else if (fields.count(name) && end != value.c_str() && *end == '\0') {
    *fields.at(name) = v;
  } else {
    const bool known = fields.count(name) || name == "portrait_fallback" || name == "min_cycles";
    if (known) {
      error = "--set " + kv + ": bad value for " + name + " (expected " +
              (name == "portrait_fallback" ? "true or false"
               : name == "min_cycles"      ? "an integer"
                                           : "a number") +
              ")";
    } else {
      std::string names = "portrait_fallback, min_cycles";
      for (const auto& f : fields) names += ", " + f.first;
      error = "--set " + kv + ": unknown field '" + name + "' (expected one of " + names + ")";
    }
    return false;
  }
  if (const phasesync::Validation val = c.validate(); !val) {
    error = "--set " + kv + ": " + val.message;
    return false;
  }
  return true;
}

}  // namespace phasesync_sim
