// phasesync: human-clock-anchored reference synchronization for exoskeleton gait
// (PhaseSync-Exo, Sections III, V and VI). The headers are listed in the order data flows
// through one control step; docs/architecture.md walks through it. This umbrella is
// phasesync/realtime.hpp (everything outside io/: no file I/O, no <string>; what firmware
// includes) plus the file loaders of phasesync/io/, each beside the data it loads.
#pragma once

// The order below is the data flow, not the alphabet.
// clang-format off

// Foundations: result codes, the paper's figures, circular phase math.
#include "phasesync/result.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/circular_phase.hpp"

// The robot and its reference library (Sections III and V).
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/motion_bank.hpp"

// Set-up, not real-time: the source gait and its CSV loader, the exact-FK motion family that
// builds the bank from it, and the bank's CSV format (Section V). The loaders allocate only while
// loading and never throw.
#include "phasesync/source_gait.hpp"
#include "phasesync/io/source_gait.hpp"
#include "phasesync/motion_family.hpp"
#include "phasesync/io/motion_family.hpp"
#include "phasesync/io/motion_bank.hpp"

// The human side (Section IV): the two-IMU recording format (set-up, not real-time), the causal
// CNN-Transformer that reconstructs hip, knee and ankle angles from the 18 IMU channels (its
// computation, then its loader), and the online human-phase estimator that turns the hip angle
// into phi_h.
#include "phasesync/io/imu_recording.hpp"
#include "phasesync/joint_angle_reconstructor_view.hpp"
#include "phasesync/io/joint_angle_reconstructor.hpp"
#include "phasesync/human_phase_estimator.hpp"
#include "phasesync/heel_contact_calibration.hpp"

// One control step (Section VI): cursor, robot-phase estimate, rate rule, frame query, and the
// per-step object that ties them together.
#include "phasesync/phase_cursor.hpp"
#include "phasesync/robot_phase_estimator.hpp"
#include "phasesync/reference_rate.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/phase_synchronizer.hpp"

// Deployable policy (Section VI-E): the 70-D actor observation, the recurrent actor (GRU -> MLP)
// that turns it into the six actions, its loader, and the safetensors reader its weights come
// from.
#include "phasesync/actor_observation.hpp"
#include "phasesync/linear_layer.hpp"
#include "phasesync/recurrent_actor_view.hpp"
#include "phasesync/io/recurrent_actor.hpp"
#include "phasesync/io/safetensors.hpp"

// The whole deployable step (Sections VI-A to VI-F): Eq. 7 and the composed control step, and
// views over data compiled into the program (flash).
#include "phasesync/joint_targets.hpp"
#include "phasesync/gait_controller.hpp"
#include "phasesync/flash_data.hpp"

// clang-format on
