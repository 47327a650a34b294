// The paper's 17-variant bank built from the shipped source gait, once per scalar type, for tests
// that need real gait data rather than the analytic bank.
#pragma once

#include <catch2/catch.hpp>
#include <memory>
#include <string>

#include "phasesync/io/motion_family.hpp"

namespace phasesync_test {

template <typename S>
const phasesync::PaperMotionBank<S>& paper_bank() {
  static const std::unique_ptr<phasesync::PaperMotionBank<S>> bank = [] {
    auto b = std::make_unique<phasesync::PaperMotionBank<S>>();
    std::string error;
    const std::string path = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";
    if (!phasesync::load_paper_motion_bank(path, *b, &error)) FAIL(error);
    return b;
  }();
  return *bank;
}

}  // namespace phasesync_test
