// Set-up, not real-time: the paper's bank from the source gait CSV in one call (the loader half of
// motion_family.hpp, which itself reads no file).
#pragma once

#include <string>

#include "phasesync/io/source_gait.hpp"
#include "phasesync/motion_family.hpp"

namespace phasesync {

// Set-up in one call: load the source gait CSV (io/source_gait.hpp) and build the paper's
// 17-variant bank from it. Not real-time. On failure returns false with a message naming the file
// (and line and field for a malformed CSV); `bank` may then hold a partial build.
template <typename S>
bool load_paper_motion_bank(const std::string& gait_csv_path, PaperMotionBank<S>& bank,
                            std::string* error, const ExoskeletonModel<S>& model = {},
                            const MotionFamilyConfig<S>& config = {}) {
  SourceGait<S> source;
  if (!load_nominal_gait_csv(gait_csv_path, source, error)) return false;
  if (const Validation v = build_paper_motion_bank(model, source, bank, config); !v) {
    if (error != nullptr) *error = gait_csv_path + ": motion family: " + v.message;
    return false;
  }
  return true;
}

}  // namespace phasesync
