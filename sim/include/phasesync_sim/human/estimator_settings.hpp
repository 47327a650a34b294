// "--set name=value" on the human-phase estimator's configuration, shared by phasesync-real-eval
// and the simulator's human-side studies (docs/human-phase.md, "Defaults and why").
#pragma once

#include <string>

#include "phasesync/human_phase_estimator.hpp"

namespace phasesync_sim {

// Sets one field from "name=value" and validates the result; false with `error` (naming the
// accepted fields for an unknown name) otherwise, the configuration then partly changed.
bool set_estimator_field(phasesync::HumanPhaseEstimatorConfig<double>& c, const std::string& kv,
                         std::string& error);

}  // namespace phasesync_sim
