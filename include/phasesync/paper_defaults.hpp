// Every figure of the PhaseSync-Exo paper, as a named constant. Configuration structs take their
// default member values from here, so a reader can trace any default back to the paper, and a user
// can override any of them. Section and equation numbers refer to ../shared/paper/PhaseSync-Exo.md
// (mirrored in docs/decisions.md).
#pragma once

namespace phasesync::paper {

// --- Section VI-A / III: motion bank timing ------------------------------------------------------
inline constexpr int kFramesPerCycle = 62;       // "The motion bank contains 62 frames per cycle."
inline constexpr double kFrameRateHz = 60.0;     // library sampled at 60 Hz (Section III)
inline constexpr double kControlRateHz = 60.0;   // policy / synchronizer step (Section VI-F)
inline constexpr double kPhysicsRateHz = 240.0;  // joint PD and physics (Section VI-F, VII-A)
inline constexpr int kPreviewSteps[2] = {2, 5};  // previews at +2 and +5 policy steps (VI-D)

// --- Section VI-B: proprioceptive robot-phase estimator
// -------------------------------------------
inline constexpr int kEstimatorCandidates = 29;                  // 29 candidate offsets ...
inline constexpr double kEstimatorSearchHalfWidthCycles = 0.22;  // ... within +-0.22 cycle
inline constexpr double kEstimatorHipWeight = 1.0;  // hip/knee/ankle weights 1.0/1.25/0.5
inline constexpr double kEstimatorKneeWeight = 1.25;
inline constexpr double kEstimatorAnkleWeight = 0.5;
inline constexpr double kEstimatorPositionScaleRad = 0.30;      // 0.30 rad normalisation
inline constexpr double kEstimatorVelocityScaleRadPerS = 2.50;  // 2.50 rad/s normalisation
inline constexpr double kEstimatorEmaCoefficient = 0.2;         // EMA coefficient 0.2

// --- Section VI-C: reference-rate rules (Eqs. 1-5) -----------------------------------------------
inline constexpr double kRrcGain = 1.5;                // Eq. 1: delta = clip(1.5 * e_r_bar, -b, b)
inline constexpr double kHcaHumanGain = 6.0;           // Eq. 5: k_h
inline constexpr double kHcaRobotGain = 1.5;           // Eq. 5: k_r
inline constexpr double kBoundWfcDynamics = 0.10;      // b = 0.10 in WFC dynamics and for HCA
inline constexpr double kBoundAccAndKinematic = 0.25;  // b = 0.25 in ACC and the kinematic test

// --- Section V / Table II: exact-FK motion family ------------------------------------------------
inline constexpr int kNumAmplitudeVariants = 17;    // IDs 0-16
inline constexpr int kNumAccTrainingVariants = 13;  // IDs 0-12 train ACC, 13-16 held out
inline constexpr double kHipScaleMin = 0.85, kHipScaleMax = 1.15;
inline constexpr double kKneeScaleMin = 0.80, kKneeScaleMax = 1.20;
inline constexpr double kAnkleScaleMin = 0.90, kAnkleScaleMax = 1.10;
inline constexpr double kRootForwardHipShare = 0.6;  // root x scaled by 0.6*s_h + 0.4*s_k
inline constexpr double kRootForwardKneeShare = 0.4;
inline constexpr double kEvaluationCadences[7] = {0.50, 0.65, 0.80, 1.00, 1.20, 1.40, 1.60};
inline constexpr int kGridStartFrames[3] = {0, 20, 41};  // Section VIII-B starting offsets

// --- Section VI-F: actuators (torque-speed envelope figures) ------------------------------------
inline constexpr double kHipKneeRatedTorqueNm = 10.0;
inline constexpr double kHipKneeStallTorqueNm = 36.0;
inline constexpr double kHipKneeRatedSpeedRpm = 50.0;
inline constexpr double kHipKneeNoLoadSpeedRpm = 60.0;
inline constexpr double kAnkleRatedTorqueNm = 3.5;
inline constexpr double kAnkleStallTorqueNm = 12.0;
inline constexpr double kAnkleRatedSpeedRpm = 250.0;
inline constexpr double kAnkleNoLoadSpeedRpm = 270.0;
inline constexpr double kActionScaleRad = 0.5;  // Eq. 7: q_des = clip(q0 + 0.5 a, q_min, q_max)
// Bound of the actor output before Eq. 7. Not a paper figure: the paper says only "actor outputs
// are clipped". With q0 the upright pose and the 0.5-rad scale, a bound of 1 caps every target at
// q0 +- 28.6 deg while the reference flexes the knee to 62 deg in swing (74 deg in the knee x1.2
// variants); a policy trained that way held its knee action at the bound 30 % of the time and
// reached 60-70 % of the knee excursion. 4 lets q0 + 0.5 a reach every joint limit (+-2 rad), so
// Eq. 7's joint-limit clip is the one that binds (docs/actuation.md). A policy file records its
// bound in the metadata key "action_clip"; files without it were trained with kLegacyActionClip.
inline constexpr double kActionClip = 4.0;
inline constexpr double kLegacyActionClip = 1.0;
inline constexpr double kMinActionClip = 0.01, kMaxActionClip = 100.0;  // accepted range

// --- Section VI-E: networks ---------------------------------------------------------------------
inline constexpr int kActorObservationDim = 70;
inline constexpr int kActorBaseObservationDim = 39;
inline constexpr int kCriticObservationDim = 139;
inline constexpr int kGruHiddenSize = 256;
inline constexpr int kMlpHiddenSizes[3] = {512, 256, 128};
inline constexpr int kNumActions = 6;

}  // namespace phasesync::paper
