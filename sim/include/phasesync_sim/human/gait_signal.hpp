// What the real-data evaluation (real_eval.hpp, docs/real-data.md) reads from a file: the
// estimator's inputs (a sagittal hip or thigh angle, optionally the thigh's sagittal angular
// velocity), an optional truth phase, and, for a full recording, its 18 IMU channels for the
// reconstruction chain. Two formats are accepted:
//
//   - the recording CSV of docs/imu-corpus.md (header "time_s,thigh_acc_x,..."): the angle is
//     hip_rad, the rate is the thigh gyro's sagittal axis turned into d(hip)/dt, the truth is
//     phase_cycles when present;
//   - the minimal gait-signal CSV: time_s, exactly one of hip_rad or thigh_rad, and optionally
//     thigh_gyro_radps and phase_cycles, in any order after time_s.
//
// NOT real-time (it allocates). A bad file gives false and "<file>:<line>: field '<name>':
// <reason>"; the output is untouched.
#pragma once

#include <string>
#include <vector>

#include "phasesync/imu_recording.hpp"

namespace phasesync_sim {

struct GaitSignal {
  std::string path;
  std::vector<double> time_s;
  std::vector<double> angle_rad;         // hip (or thigh) sagittal angle, + = flexion
  std::string angle_name;                // "hip_rad" or "thigh_rad"
  bool has_rate = false;                 // thigh_rate_radps present
  std::vector<double> thigh_rate_radps;  // d(angle)/dt from the thigh gyro, + = flexion
  bool has_truth = false;
  std::vector<double> truth_phase_cycles;  // [0, 1)
  // Heel contacts of the recorded leg (heel_contact column, 1 = a contact at that row's time),
  // used only for the calibration walk (docs/changing-gait.md). A full recording has none: its
  // heel strikes are recovered from the truth phase instead (real_eval.cpp).
  bool has_heel_contact = false;
  std::vector<char> heel_contact;
  bool has_imu = false;  // a full recording: the chain can run
  phasesync::ImuRecording imu;
  std::size_t size() const { return time_s.size(); }
};

// The minimal format's column names.
inline constexpr const char* kGaitSignalTime = "time_s";
inline constexpr const char* kGaitSignalHip = "hip_rad";
inline constexpr const char* kGaitSignalThigh = "thigh_rad";
inline constexpr const char* kGaitSignalRate = "thigh_gyro_radps";
inline constexpr const char* kGaitSignalTruth = "phase_cycles";
inline constexpr const char* kGaitSignalHeelContact = "heel_contact";

// Loads either format (decided by the header). A recording whose truth phase is missing, or a
// minimal file without phase_cycles, loads with has_truth = false.
bool load_gait_signal(const std::string& path, GaitSignal& out, std::string* error);

// The same from an already loaded recording CSV.
GaitSignal gait_signal_from_recording(const phasesync::ImuRecording& rec);

}  // namespace phasesync_sim
