// phasesync._core: the pybind11 extension behind the `phasesync` package (docs/python.md).
// The double-precision objects are at the top level, the float ones in the submodule f32;
// enumerations, Eq. 7 and the model's constants are shared.
#include "common.hpp"
#include "phasesync/phasesync.hpp"
#include "phasesync_sim/physics/actuator.hpp"

namespace phasesync_python {

namespace {

void bind_enums(py::module_& m) {
  using namespace phasesync;
  py::enum_<Result>(m, "Result")
      .value("Ok", Result::Ok)
      .value("HumanPhaseUnavailable", Result::HumanPhaseUnavailable)
      .value("ResumedAfterHold", Result::ResumedAfterHold)
      .value("ErrorNonFinite", Result::ErrorNonFinite)
      .value("ErrorNonPositiveTimeStep", Result::ErrorNonPositiveTimeStep)
      .value("ErrorNonPositiveCadence", Result::ErrorNonPositiveCadence)
      .value("ErrorIndexOutOfRange", Result::ErrorIndexOutOfRange)
      .value("ErrorMagnitudeOutOfRange", Result::ErrorMagnitudeOutOfRange)
      .value("ErrorStaleSensor", Result::ErrorStaleSensor)
      .value("ErrorInvalidConfig", Result::ErrorInvalidConfig)
      .value("ErrorNotInitialized", Result::ErrorNotInitialized)
      .value("ErrorWatchdogTripped", Result::ErrorWatchdogTripped);
  py::enum_<RateRule>(m, "RateRule")
      .value("FC", RateRule::FixedClock)
      .value("FC_RESET", RateRule::FixedClockReset)
      .value("RRC", RateRule::RobotRelative)
      .value("HCA", RateRule::HumanClockAnchored);
  py::enum_<HumanPhaseLossPolicy>(m, "HumanPhaseLossPolicy")
      .value("ContinueRobotRelative", HumanPhaseLossPolicy::ContinueRobotRelative)
      .value("ContinueFixedClock", HumanPhaseLossPolicy::ContinueFixedClock);
  py::enum_<QuaternionInterpolation>(m, "QuaternionInterpolation")
      .value("Nlerp", QuaternionInterpolation::Nlerp)
      .value("Slerp", QuaternionInterpolation::Slerp);
  py::enum_<HumanPhaseMode>(m, "HumanPhaseMode")
      .value("Invalid", HumanPhaseMode::Invalid)
      .value("Oscillator", HumanPhaseMode::Oscillator)
      .value("PhasePortrait", HumanPhaseMode::PhasePortrait);
  py::enum_<Activation>(m, "Activation")
      .value("ELU", Activation::Elu)
      .value("TANH", Activation::Tanh)
      .value("RELU", Activation::Relu);
}

// Eq. 7 over (6,) or (N, 6) actions, through the simulator's actuator.hpp today (one place to
// repoint when the library carries its own).
Eigen::MatrixXd eq7(const Eigen::MatrixXd& actions, double scale, double clip, bool inverse) {
  if (actions.cols() != phasesync::kNumJoints) {
    throw py::value_error("expected (6,) or (N, 6) values");
  }
  const phasesync::ExoskeletonModel<double> model;
  Eigen::MatrixXd out(actions.rows(), actions.cols());
  for (Eigen::Index i = 0; i < actions.rows(); ++i) {
    const phasesync::JointVector<double> a = actions.row(i).transpose();
    out.row(i) = (inverse ? phasesync_sim::joint_targets_to_action(model, a, scale, clip)
                          : phasesync_sim::action_to_joint_targets(model, a, scale, clip))
                     .transpose();
  }
  return out;
}

void bind_model(py::module_& m) {
  using namespace phasesync;
  const ExoskeletonModel<double> model;
  m.attr("NUM_JOINTS") = kNumJoints;
  m.attr("ACTOR_OBSERVATION_DIM") = paper::kActorObservationDim;
  m.attr("CRITIC_OBSERVATION_DIM") = paper::kCriticObservationDim;
  m.attr("CONTROL_RATE_HZ") = paper::kControlRateHz;
  m.attr("ACTION_SCALE_RAD") = paper::kActionScaleRad;
  m.attr("ACTION_CLIP") = paper::kActionClip;
  m.attr("NEUTRAL_POSE_RAD") = JointVector<double>(model.neutral_pose_rad);
  m.attr("JOINT_LOWER_RAD") = JointVector<double>(model.joint_lower_rad);
  m.attr("JOINT_UPPER_RAD") = JointVector<double>(model.joint_upper_rad);
  py::list names;
  for (int j = 0; j < kNumJoints; ++j) names.append(joint_name(j));
  m.attr("JOINT_NAMES") = py::tuple(names);
  m.def(
      "action_to_joint_targets",
      [](const Eigen::MatrixXd& a, double scale, double clip) {
        return eq7(a, scale, clip, false);
      },
      py::arg("action"), py::arg("action_scale") = paper::kActionScaleRad,
      py::arg("action_clip") = paper::kActionClip,
      "Eq. 7: q_des = clip(q0 + scale * clip(a, -bound, bound), q_min, q_max); (N, 6) -> (N, 6)");
  m.def(
      "joint_targets_to_action",
      [](const Eigen::MatrixXd& q, double scale, double clip) { return eq7(q, scale, clip, true); },
      py::arg("q_des"), py::arg("action_scale") = paper::kActionScaleRad,
      py::arg("action_clip") = paper::kActionClip,
      "Inverse of Eq. 7 without the joint-limit clip (the feed-through policy)");
}

}  // namespace

}  // namespace phasesync_python

PYBIND11_MODULE(_core, m) {
  namespace psp = phasesync_python;
  m.doc() = "phasesync C++ core (docs/python.md); import phasesync instead.";
  m.attr("__version__") = PHASESYNC_VERSION;
  m.attr("SOURCE_DATA_DIR") = PHASESYNC_SOURCE_DATA_DIR;
  m.attr("INSTALL_DATA_DIR") = PHASESYNC_INSTALL_DATA_DIR;
  pybind11::register_exception<psp::RejectedInput>(m, "RejectedInput", PyExc_ValueError);
  psp::bind_enums(m);
  psp::bind_model(m);
  psp::bind_library<double>(m);
  psp::bind_batched<double>(m);
  pybind11::module_ f32 = m.def_submodule("f32", "The same objects in single precision.");
  psp::bind_library<float>(f32);
  psp::bind_batched<float>(f32);
#ifdef PHASESYNC_PYTHON_WITH_SIM
  psp::bind_sim(m);
  m.attr("HAS_SIM") = true;
#else
  m.attr("HAS_SIM") = false;
#endif
}
