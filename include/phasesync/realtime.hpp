// phasesync's real-time umbrella: every header outside phasesync/io/, i.e. everything one control
// step needs and nothing that reads a file. For firmware and controller loops; desktop users who
// also load files include phasesync.hpp (this header plus phasesync/io/).
//
// None of the headers below includes <fstream>, <iostream>, <filesystem>, <string> or <memory>
// (the realtime_umbrella_headers test, firmware/tests/realtime_headers.cmake, checks every header
// outside io/, every header this one pulls in, and that the Cortex-M7 build reads nothing from
// io/). Eigen/Core itself includes <string> and <sstream>; only its declarations are used, so
// nothing of them is linked. The loaders live in phasesync/io/: the source gait, the motion bank
// and family, IMU recordings, safetensors, RecurrentActor (load) and JointAngleReconstructor (load;
// a firmware binds flash weights to JointAngleReconstructorView instead, which needs neither heap
// nor file).
#pragma once

// The order below is the data flow, not the alphabet.
// clang-format off

// Foundations: result codes, the paper's figures, circular phase math.
#include "phasesync/result.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/circular_phase.hpp"

// The robot, its reference library, and building the bank from a loaded source gait (Sections III
// and V; set-up, allocation-free).
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/source_gait.hpp"
#include "phasesync/motion_family.hpp"

// The human side (Section IV): the causal CNN-Transformer that reconstructs hip, knee and ankle
// angles from the 18 IMU channels (over weights the caller owns), and the online human-phase
// estimator.
#include "phasesync/joint_angle_reconstructor_view.hpp"
#include "phasesync/human_phase_estimator.hpp"

// One control step (Section VI): cursor, robot-phase estimate, rate rule, frame query, the
// synchronizer, the actor observation, the actor's forward pass, Eq. 7, and the composed step.
#include "phasesync/phase_cursor.hpp"
#include "phasesync/robot_phase_estimator.hpp"
#include "phasesync/reference_rate.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/phase_synchronizer.hpp"
#include "phasesync/actor_observation.hpp"
#include "phasesync/linear_layer.hpp"
#include "phasesync/recurrent_actor_view.hpp"
#include "phasesync/joint_targets.hpp"
#include "phasesync/gait_controller.hpp"

// Data compiled into the program (flash): views without copy, heap or file system.
#include "phasesync/flash_data.hpp"

// clang-format on
