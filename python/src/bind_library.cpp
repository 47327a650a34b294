// The library's objects for one scalar type (docs/python.md): motion bank, synchronizer with its
// config/input/output, robot-phase estimator, human-phase estimator, recurrent actor, circular
// phase helpers. Each class keeps the C++ names; `phasesync.X` is the double version and
// `phasesync.f32.X` the float one.
#include <memory>
#include <string>

#include "common.hpp"
#include "phasesync/phasesync.hpp"

namespace phasesync_python {

namespace {

using namespace phasesync;

template <typename S>
BankPtr<S> paper_bank(const std::string& gait_csv) {
  auto b = std::make_shared<Bank<S>>();
  std::string error;
  if (!load_paper_motion_bank(gait_csv, *b->bank, &error)) throw py::value_error(error);
  return b;
}

template <typename S>
BankPtr<S> bank_from_csv(const std::string& path) {
  auto b = std::make_shared<Bank<S>>();
  std::string error;
  if (!load_motion_bank_csv(path, *b->bank, &error)) throw py::value_error(error);
  return b;
}

template <typename S>
void require_variant(const Bank<S>& b, int v) {
  if (!b.view().has_variant(v)) {
    throw py::index_error("variant " + std::to_string(v) + " outside [0, " +
                          std::to_string(b.view().num_variants()) + ")");
  }
}

// Frames of one variant as arrays: joint positions/velocities (N, 6), torso (N, 4) w x y z,
// body positions (N, 7, 3).
template <typename S, typename F>
py::array_t<S> per_frame(const Bank<S>& b, int v, std::vector<py::ssize_t> tail, F&& fill) {
  require_variant(b, v);
  const int n = b.view().frames_per_cycle();
  std::vector<py::ssize_t> shape{n};
  shape.insert(shape.end(), tail.begin(), tail.end());
  py::array_t<S> out(shape);
  S* p = out.mutable_data();
  py::ssize_t stride = 1;
  for (py::ssize_t t : tail) stride *= t;
  for (int i = 0; i < n; ++i) fill(b.view().frame(v, i), p + i * stride);
  return out;
}

template <typename S>
struct StepOutput {
  SynchronizerOutput<S> out{};
  Result result = Result::Ok;
};

template <typename S>
py::array_t<S> body_array(const BodyStates<S>& bodies, int what) {
  py::array_t<S> a({py::ssize_t(kNumBodies), py::ssize_t(what == 1 ? 4 : 3)});
  S* p = a.mutable_data();
  for (int k = 0; k < kNumBodies; ++k) {
    const BodyState<S>& b = bodies[std::size_t(k)];
    if (what == 0) {
      for (int i = 0; i < 3; ++i) p[3 * k + i] = b.position_m[i];
    } else if (what == 1) {
      const auto q = quat_wxyz(b.orientation);
      for (int i = 0; i < 4; ++i) p[4 * k + i] = q[i];
    } else if (what == 2) {
      for (int i = 0; i < 3; ++i) p[3 * k + i] = b.linear_velocity_mps[i];
    } else {
      for (int i = 0; i < 3; ++i) p[3 * k + i] = b.angular_velocity_radps[i];
    }
  }
  return a;
}

template <typename S>
void bind_bank(py::module_& m) {
  py::class_<Bank<S>, BankPtr<S>>(m, "MotionBank",
                                  "The reference motion library M (Section III): a cycle of "
                                  "frames per amplitude variant.")
      .def_static("paper", &paper_bank<S>, py::arg("gait_csv"),
                  "The paper's 17-variant family built from a source gait CSV "
                  "(phasesync.default_gait_csv() is the shipped one).")
      .def_static("load_csv", &bank_from_csv<S>, py::arg("path"),
                  "A bank in the project's CSV format (docs/motion-format.md).")
      .def_property_readonly("num_variants",
                             [](const Bank<S>& b) { return b.view().num_variants(); })
      .def_property_readonly("frames_per_cycle",
                             [](const Bank<S>& b) { return b.view().frames_per_cycle(); })
      .def_property_readonly("frame_rate_hz",
                             [](const Bank<S>& b) { return b.view().frame_rate_hz(); })
      .def_property_readonly("nominal_cycle_frequency_hz",
                             [](const Bank<S>& b) { return b.view().nominal_cycle_frequency_hz(); })
      .def(
          "amplitude_scales",
          [](const Bank<S>& b, int v) {
            require_variant(b, v);
            const auto& s = b.view().variant(v).scales;
            return Eigen::Matrix<S, 3, 1>(s.hip, s.knee, s.ankle);
          },
          py::arg("variant"), "(hip, knee, ankle) scales of a variant")
      .def(
          "stride_length_m",
          [](const Bank<S>& b, int v) {
            require_variant(b, v);
            return b.view().variant(v).stride_length_m;
          },
          py::arg("variant"))
      .def(
          "joint_positions_rad",
          [](const Bank<S>& b, int v) {
            return per_frame(b, v, {kNumJoints}, [](const MotionFrame<S>& f, S* p) {
              for (int j = 0; j < kNumJoints; ++j) p[j] = f.joint_position_rad[j];
            });
          },
          py::arg("variant"), "(N, 6) joint positions of one cycle")
      .def(
          "joint_velocities_radps",
          [](const Bank<S>& b, int v) {
            return per_frame(b, v, {kNumJoints}, [](const MotionFrame<S>& f, S* p) {
              for (int j = 0; j < kNumJoints; ++j) p[j] = f.joint_velocity_radps[j];
            });
          },
          py::arg("variant"), "(N, 6) joint velocities at cadence scale 1")
      .def(
          "torso_orientations_wxyz",
          [](const Bank<S>& b, int v) {
            return per_frame(b, v, {4}, [](const MotionFrame<S>& f, S* p) {
              const auto q = quat_wxyz(f.torso_orientation);
              for (int i = 0; i < 4; ++i) p[i] = q[i];
            });
          },
          py::arg("variant"))
      .def(
          "body_positions_m",
          [](const Bank<S>& b, int v) {
            return per_frame(b, v, {kNumBodies, 3}, [](const MotionFrame<S>& f, S* p) {
              for (int k = 0; k < kNumBodies; ++k)
                for (int i = 0; i < 3; ++i) p[3 * k + i] = f.bodies[std::size_t(k)].position_m[i];
            });
          },
          py::arg("variant"), "(N, 7, 3) body positions of the stored cycle")
      .def(
          "query",
          [](const BankPtr<S>& b, int variant, S frame, std::int64_t cycle, S playback_scale,
             QuaternionInterpolation mode) {
            PhaseCursor<S> c;
            c.cycle = cycle;
            c.frame = frame;
            ReferenceFrame<S> f;
            check(query_frame(b->view(), variant, c, playback_scale, f, mode), "MotionBank.query");
            return f;
          },
          py::arg("variant"), py::arg("frame"), py::arg("cycle") = 0,
          py::arg("playback_scale") = S(1),
          py::arg("interpolation") = QuaternionInterpolation::Nlerp,
          "The synchronized frame query (Eq. 6) at cursor (cycle, frame)");
}

template <typename S>
void bind_frame(py::module_& m) {
  py::class_<PhaseCursor<S>>(m, "PhaseCursor")
      .def(py::init<>())
      .def_readwrite("cycle", &PhaseCursor<S>::cycle)
      .def_readwrite("frame", &PhaseCursor<S>::frame)
      .def("phase_cycles", &PhaseCursor<S>::phase_cycles, py::arg("frames_per_cycle"));
  py::class_<ReferenceFrame<S>>(m, "ReferenceFrame")
      .def_readonly("cursor", &ReferenceFrame<S>::cursor)
      .def_readonly("phase_cycles", &ReferenceFrame<S>::phase_cycles)
      .def_readonly("playback_scale", &ReferenceFrame<S>::playback_scale)
      .def_readonly("joint_position_rad", &ReferenceFrame<S>::joint_position_rad)
      .def_readonly("joint_velocity_radps", &ReferenceFrame<S>::joint_velocity_radps)
      .def_property_readonly(
          "torso_orientation_wxyz",
          [](const ReferenceFrame<S>& f) { return quat_wxyz(f.torso_orientation); })
      .def_property_readonly("body_positions_m",
                             [](const ReferenceFrame<S>& f) { return body_array(f.bodies, 0); })
      .def_property_readonly("body_orientations_wxyz",
                             [](const ReferenceFrame<S>& f) { return body_array(f.bodies, 1); })
      .def_property_readonly("body_linear_velocities_mps",
                             [](const ReferenceFrame<S>& f) { return body_array(f.bodies, 2); })
      .def_property_readonly("body_angular_velocities_radps",
                             [](const ReferenceFrame<S>& f) { return body_array(f.bodies, 3); });
  // A preview: the joint states of the frame at its cursor (MotionBank.query gives the whole
  // frame).
  py::class_<PreviewFrame<S>>(m, "PreviewFrame")
      .def_readonly("cursor", &PreviewFrame<S>::cursor)
      .def_readonly("phase_cycles", &PreviewFrame<S>::phase_cycles)
      .def_readonly("playback_scale", &PreviewFrame<S>::playback_scale)
      .def_readonly("joint_position_rad", &PreviewFrame<S>::joint_position_rad)
      .def_readonly("joint_velocity_radps", &PreviewFrame<S>::joint_velocity_radps);
}

template <typename S>
void bind_synchronizer(py::module_& m) {
  using RC = RateRuleConfig<S>;
  py::class_<RC>(m, "RateRuleConfig")
      .def(py::init<>())
      .def_readwrite("rule", &RC::rule)
      .def_readwrite("human_gain", &RC::human_gain)
      .def_readwrite("robot_gain", &RC::robot_gain)
      .def_readwrite("rrc_gain", &RC::rrc_gain)
      .def_readwrite("bound", &RC::bound)
      .def_readwrite("reset_threshold_cycles", &RC::reset_threshold_cycles);
  using EC = RobotPhaseEstimatorConfig<S>;
  py::class_<EC>(m, "RobotPhaseEstimatorConfig")
      .def(py::init<>())
      .def_readwrite("num_candidates", &EC::num_candidates)
      .def_readwrite("search_half_width_cycles", &EC::search_half_width_cycles)
      .def_readwrite("hip_weight", &EC::hip_weight)
      .def_readwrite("knee_weight", &EC::knee_weight)
      .def_readwrite("ankle_weight", &EC::ankle_weight)
      .def_readwrite("position_scale_rad", &EC::position_scale_rad)
      .def_readwrite("velocity_scale_radps", &EC::velocity_scale_radps)
      .def_readwrite("ema_coefficient", &EC::ema_coefficient)
      .def_readwrite("scale_reference_velocity", &EC::scale_reference_velocity)
      .def_readwrite("refine_parabolic", &EC::refine_parabolic);
  using C = SynchronizerConfig<S>;
  py::class_<C>(m, "SynchronizerConfig")
      .def(py::init([](RateRule rule) {
             C c;
             c.rate.rule = rule;
             return c;
           }),
           py::arg("rule") = RateRule::HumanClockAnchored)
      .def_readwrite("rate", &C::rate)
      .def_readwrite("estimator", &C::estimator)
      .def_readwrite("preview_steps", &C::preview_steps)
      .def_readwrite("quaternion_interpolation", &C::quaternion_interpolation)
      .def_readwrite("human_phase_loss", &C::human_phase_loss)
      .def_readwrite("hold_cadence_on_loss", &C::hold_cadence_on_loss)
      .def_readwrite("max_human_phase_age_s", &C::max_human_phase_age_s)
      .def_readwrite("max_encoder_age_s", &C::max_encoder_age_s)
      .def_readwrite("initial_phase_cycles", &C::initial_phase_cycles)
      .def_readwrite("initial_cadence_scale", &C::initial_cadence_scale);

  using In = SynchronizerInput<S>;
  py::class_<In>(m, "SynchronizerInput")
      .def(py::init([](S phase, bool valid, S age, S cadence, int variant, const JointVector<S>& q,
                       const JointVector<S>& qd, S encoder_age, S dt) {
             In in;
             in.human_phase_cycles = phase;
             in.human_phase_valid = valid;
             in.human_phase_age_s = age;
             in.cadence_scale = cadence;
             in.variant = variant;
             in.joint_position_rad = q;
             in.joint_velocity_radps = qd;
             in.encoder_age_s = encoder_age;
             in.dt_s = dt;
             return in;
           }),
           py::arg("human_phase_cycles") = S(0), py::arg("human_phase_valid") = true,
           py::arg("human_phase_age_s") = S(0), py::arg("cadence_scale") = S(1),
           py::arg("variant") = 0, py::arg("joint_position_rad") = JointVector<S>::Zero().eval(),
           py::arg("joint_velocity_radps") = JointVector<S>::Zero().eval(),
           py::arg("encoder_age_s") = S(0), py::arg("dt_s") = S(1) / S(paper::kControlRateHz))
      .def_readwrite("human_phase_cycles", &In::human_phase_cycles)
      .def_readwrite("human_phase_valid", &In::human_phase_valid)
      .def_readwrite("human_phase_age_s", &In::human_phase_age_s)
      .def_readwrite("cadence_scale", &In::cadence_scale)
      .def_readwrite("variant", &In::variant)
      .def_readwrite("joint_position_rad", &In::joint_position_rad)
      .def_readwrite("joint_velocity_radps", &In::joint_velocity_radps)
      .def_readwrite("encoder_age_s", &In::encoder_age_s)
      .def_readwrite("dt_s", &In::dt_s);

  using D = SynchronizerDiagnostics<S>;
  py::class_<D>(m, "SynchronizerDiagnostics")
      .def_readonly("steps", &D::steps)
      .def_readonly("jumps", &D::jumps)
      .def_readonly("backward_jumps", &D::backward_jumps)
      .def_readonly("human_phase_unavailable_steps", &D::human_phase_unavailable_steps)
      .def_readonly("saturated_steps", &D::saturated_steps);

  using O = StepOutput<S>;
  py::class_<O>(m, "SynchronizerOutput")
      .def_readonly("result", &O::result)
      .def_property_readonly("current", [](const O& o) { return o.out.current; })
      .def_property_readonly("previews",
                             [](const O& o) {
                               return std::vector<PreviewFrame<S>>(o.out.previews.begin(),
                                                                   o.out.previews.end());
                             })
      .def_property_readonly("cadence_scale",
                             [](const O& o) { return o.out.descriptor.cadence_scale; })
      .def_property_readonly("amplitude_scales",
                             [](const O& o) {
                               const auto& a = o.out.descriptor.amplitude;
                               return Eigen::Matrix<S, 3, 1>(a.hip, a.knee, a.ankle);
                             })
      .def_property_readonly("applied_rule", [](const O& o) { return o.out.applied_rule; })
      .def_property_readonly("human_phase_used", [](const O& o) { return o.out.human_phase_used; })
      .def_property_readonly("delta", [](const O& o) { return o.out.delta; })
      .def_property_readonly("playback_scale", [](const O& o) { return o.out.playback_scale; })
      .def_property_readonly("delivered_phase_cycles",
                             [](const O& o) { return o.out.delivered_phase_cycles; })
      .def_property_readonly("robot_phase_cycles",
                             [](const O& o) { return o.out.robot_phase_cycles; })
      .def_property_readonly("human_error_cycles",
                             [](const O& o) { return o.out.human_error_cycles; })
      .def_property_readonly("filtered_robot_error_cycles",
                             [](const O& o) { return o.out.filtered_robot_error_cycles; })
      .def_property_readonly("raw_robot_offset_cycles",
                             [](const O& o) { return o.out.raw_robot_offset_cycles; })
      .def_property_readonly("estimator_cost", [](const O& o) { return o.out.estimator_cost; })
      .def_property_readonly("saturated", [](const O& o) { return o.out.saturated; })
      .def_property_readonly("jumped", [](const O& o) { return o.out.jumped; })
      .def_property_readonly("jump_cycles", [](const O& o) { return o.out.jump_cycles; })
      .def_property_readonly("next_cursor", [](const O& o) { return o.out.next_cursor; })
      .def_property_readonly("diagnostics", [](const O& o) { return o.out.diagnostics; });

  struct Sync {
    BankPtr<S> bank;
    PhaseSynchronizer<S> sync;
  };
  py::class_<Sync>(m, "Synchronizer",
                   "The per-step synchronizer (Sections VI-A to VI-D). step() raises "
                   "RejectedInput (a ValueError) for a rejected input and changes nothing.")
      .def(py::init([](BankPtr<S> bank, const C& config) {
             check(PhaseSynchronizer<S>::validate(bank->view(), config), "Synchronizer");
             auto s = std::make_unique<Sync>();
             s->bank = std::move(bank);
             check(s->sync.init(s->bank->view(), config), "Synchronizer.init");
             return s;
           }),
           py::arg("bank"), py::arg("config") = C{})
      .def(
          "step",
          [](Sync& s, const In& in) {
            O o;
            o.result = check(s.sync.step(in, o.out), "Synchronizer.step");
            return o;
          },
          py::arg("input"))
      .def(
          "check_input", [](const Sync& s, const In& in) { return s.sync.check_input(in); },
          py::arg("input"), "The Result step() would give, without stepping")
      .def(
          "reset", [](Sync& s, S phase) { s.sync.reset(phase); }, py::arg("phase_cycles") = S(0))
      .def_property_readonly("cursor", [](const Sync& s) { return s.sync.cursor(); })
      .def_property_readonly("diagnostics", [](const Sync& s) { return s.sync.diagnostics(); })
      .def_property_readonly("held_cadence_scale",
                             [](const Sync& s) { return s.sync.held_cadence_scale(); })
      .def_property_readonly(
          "filtered_robot_error_cycles",
          [](const Sync& s) { return s.sync.estimator().filtered_offset_cycles(); })
      .def_property_readonly("config", [](const Sync& s) { return s.sync.config(); })
      .def_property_readonly("bank", [](const Sync& s) { return s.bank; });
}

template <typename S>
void bind_robot_estimator(py::module_& m) {
  using Est = ProprioceptiveRobotPhaseEstimator<S>;
  using Out = RobotPhaseEstimatorOutput<S>;
  py::class_<Out>(m, "RobotPhaseEstimatorOutput")
      .def_readonly("raw_offset_cycles", &Out::raw_offset_cycles)
      .def_readonly("filtered_offset_cycles", &Out::filtered_offset_cycles)
      .def_readonly("robot_phase_cycles", &Out::robot_phase_cycles)
      .def_readonly("best_cost", &Out::best_cost)
      .def_readonly("best_candidate", &Out::best_candidate);
  struct Robot {
    BankPtr<S> bank;
    Est est;
  };
  py::class_<Robot>(m, "RobotPhaseEstimator",
                    "The proprioceptive robot-phase estimator (Section VI-B) on a bank.")
      .def(py::init([](BankPtr<S> bank, const RobotPhaseEstimatorConfig<S>& config) {
             check(Est::validate(config), "RobotPhaseEstimator");
             auto r = std::make_unique<Robot>();
             r->bank = std::move(bank);
             check(r->est.configure(config), "RobotPhaseEstimator.configure");
             return r;
           }),
           py::arg("bank"), py::arg("config") = RobotPhaseEstimatorConfig<S>{})
      .def(
          "update",
          [](Robot& r, int variant, const PhaseCursor<S>& cursor, S playback_scale,
             const JointVector<S>& q, const JointVector<S>& qd) {
            RobotPhaseEstimatorInput<S> in;
            in.variant = variant;
            in.delivered_cursor = cursor;
            in.playback_scale = playback_scale;
            in.joint_position_rad = q;
            in.joint_velocity_radps = qd;
            Out out;
            check(r.est.update(r.bank->view(), in, out), "RobotPhaseEstimator.update");
            return out;
          },
          py::arg("variant"), py::arg("delivered_cursor"), py::arg("playback_scale"),
          py::arg("joint_position_rad"), py::arg("joint_velocity_radps"))
      .def(
          "reset", [](Robot& r, S offset) { r.est.reset(offset, false); },
          py::arg("filtered_offset_cycles") = S(0))
      .def_property_readonly("filtered_offset_cycles",
                             [](const Robot& r) { return r.est.filtered_offset_cycles(); });
}

template <typename S>
void bind_human_estimator(py::module_& m) {
  using Est = HumanPhaseEstimator<S>;
  using C = HumanPhaseEstimatorConfig<S>;
  py::class_<C> c(m, "HumanPhaseEstimatorConfig");
  c.def(py::init<>());
#define PHASESYNC_FIELD(name) c.def_readwrite(#name, &C::name)
  PHASESYNC_FIELD(nominal_frequency_hz);
  PHASESYNC_FIELD(reference_fundamental_phase_cycles);
  PHASESYNC_FIELD(normalizer_time_constant_s);
  PHASESYNC_FIELD(integral_leak_time_constant_s);
  PHASESYNC_FIELD(coupling_gain);
  PHASESYNC_FIELD(frequency_gain);
  PHASESYNC_FIELD(min_cadence_scale);
  PHASESYNC_FIELD(max_cadence_scale);
  PHASESYNC_FIELD(reseed_ratio);
  PHASESYNC_FIELD(period_pull_gain);
  PHASESYNC_FIELD(change_gain_boost);
  PHASESYNC_FIELD(change_boost_hold_s);
  PHASESYNC_FIELD(shape_learning_rate);
  PHASESYNC_FIELD(calibration_time_constant_s);
  PHASESYNC_FIELD(portrait_calibration_time_constant_s);
  PHASESYNC_FIELD(crossing_hysteresis);
  PHASESYNC_FIELD(min_cycles);
  PHASESYNC_FIELD(frequency_stability_tolerance);
  PHASESYNC_FIELD(frequency_average_time_constant_s);
  PHASESYNC_FIELD(blend_time_s);
  PHASESYNC_FIELD(portrait_min_calibration_s);
  PHASESYNC_FIELD(disagreement_cycles);
  PHASESYNC_FIELD(max_disagreement_s);
  PHASESYNC_FIELD(min_amplitude_rad);
  PHASESYNC_FIELD(standstill_timeout_s);
  PHASESYNC_FIELD(max_gap_s);
  PHASESYNC_FIELD(portrait_fallback);
#undef PHASESYNC_FIELD
  using D = HumanPhaseDiagnostics<S>;
  py::class_<D>(m, "HumanPhaseDiagnostics")
      .def_readonly("mode", &D::mode)
      .def_readonly("oscillator_phase_cycles", &D::oscillator_phase_cycles)
      .def_readonly("portrait_phase_cycles", &D::portrait_phase_cycles)
      .def_readonly("blend_weight", &D::blend_weight)
      .def_readonly("amplitude_rad", &D::amplitude_rad)
      .def_readonly("mean_rad", &D::mean_rad)
      .def_readonly("lock_coherence", &D::lock_coherence)
      .def_readonly("crossing_period_s", &D::crossing_period_s)
      .def_readonly("cycles_since_start", &D::cycles_since_start)
      .def_readonly("restarts", &D::restarts)
      .def_readonly("standstill", &D::standstill)
      .def_readonly("gap", &D::gap);
  using Out = HumanPhaseEstimatorOutput<S>;
  py::class_<Out>(m, "HumanPhaseEstimatorOutput")
      .def_readonly("phase_cycles", &Out::phase_cycles)
      .def_readonly("cadence_scale", &Out::cadence_scale)
      .def_readonly("frequency_hz", &Out::frequency_hz)
      .def_readonly("valid", &Out::valid)
      .def_readonly("confidence", &Out::confidence)
      .def_readonly("diagnostics", &Out::diagnostics);
  py::class_<Est>(m, "HumanPhaseEstimator",
                  "The online human-phase estimator (Section IV) on the sagittal hip angle.")
      .def(py::init([](const C& config) {
             check(config.validate(), "HumanPhaseEstimator");
             auto e = std::make_unique<Est>();
             check(e->configure(config), "HumanPhaseEstimator.configure");
             return e;
           }),
           py::arg("config") = C{})
      .def(
          "step",
          [](Est& e, S hip, S dt, py::object thigh) {
            HumanPhaseEstimatorInput<S> in;
            in.hip_angle_rad = hip;
            in.dt_s = dt;
            if (!thigh.is_none()) {
              in.thigh_angular_velocity_radps = thigh.cast<S>();
              in.has_thigh_angular_velocity = true;
            }
            Out out;
            check(e.step(in, out), "HumanPhaseEstimator.step");
            return out;
          },
          py::arg("hip_angle_rad"), py::arg("dt_s") = S(1) / S(paper::kControlRateHz),
          py::arg("thigh_angular_velocity_radps") = py::none())
      .def("reset", &Est::reset)
      .def("same_state", &Est::same_state, py::arg("other"));
  m.def(
      "reference_fundamental_phase_cycles",
      [](const BankPtr<S>& b, int variant, int joint) {
        return reference_fundamental_phase_cycles(b->view(), variant, joint);
      },
      py::arg("bank"), py::arg("variant") = 0, py::arg("joint") = index(Joint::LeftHip));
}

template <typename S>
void bind_actor(py::module_& m) {
  using A = RecurrentActor<S>;
  py::class_<A>(m, "RecurrentActor",
                "The deployable recurrent actor (Section VI-E) from a safetensors policy "
                "(docs/policy-format.md).")
      .def(py::init([](const std::string& path, int obs, int actions) {
             auto a = std::make_unique<A>();
             RecurrentActorLoadOptions o;
             o.expected_observation_size = obs;
             o.expected_action_size = actions;
             std::string error;
             if (!a->load(path, &error, o)) throw py::value_error(error);
             return a;
           }),
           py::arg("path"), py::arg("expected_observation_size") = -1,
           py::arg("expected_action_size") = paper::kNumActions)
      .def(
          "act",
          [](A& a, const Eigen::Ref<const VectorX<S>>& obs) {
            VectorX<S> action(a.action_size());
            check(a.act(obs, action), "RecurrentActor.act");
            return action;
          },
          py::arg("observation"), "One policy step; returns the (clipped) action.")
      .def("reset", &A::reset, "Zeroes the GRU state (start of an episode).")
      .def_property(
          "hidden_state", [](const A& a) { return VectorX<S>(a.hidden_state()); },
          [](A& a, const Eigen::Ref<const VectorX<S>>& h) {
            check(a.set_hidden_state(h), "RecurrentActor.hidden_state");
          })
      .def_property_readonly("last_mean_action",
                             [](const A& a) { return VectorX<S>(a.last_mean_action()); })
      .def_property_readonly("observation_size", &A::observation_size)
      .def_property_readonly("action_size", &A::action_size)
      .def_property_readonly("hidden_size", &A::hidden_size)
      .def_property_readonly("layer_sizes", &A::layer_sizes)
      .def_property_readonly("has_normalizer", &A::has_normalizer)
      .def_property_readonly("action_clip", &A::action_clip, "inf when the file says none")
      .def_property_readonly("activation", &A::activation);
}

template <typename S>
void bind_phase_helpers(py::module_& m) {
  m.def("wrap_unit_cycles", py::vectorize([](S x) { return wrap_unit_cycles(x); }),
        "wrap to [0, 1) cycles");
  m.def("wrap_signed_cycles", py::vectorize([](S x) { return wrap_signed_cycles(x); }),
        "wrap to [-0.5, 0.5) cycles");
  m.def("circular_difference_cycles",
        py::vectorize([](S a, S b) { return circular_difference_cycles(a, b); }),
        "wrap(a - b) to [-0.5, 0.5) cycles (Eq. 3)");
  m.def("cycles_to_deg", py::vectorize([](S c) { return cycles_to_deg(c); }));
  m.def("cycles_to_rad", py::vectorize([](S c) { return cycles_to_rad(c); }));
}

}  // namespace

template <typename S>
void bind_library(py::module_& m) {
  m.attr("dtype") = py::dtype::of<S>();
  bind_bank<S>(m);
  bind_frame<S>(m);
  bind_synchronizer<S>(m);
  bind_robot_estimator<S>(m);
  bind_human_estimator<S>(m);
  bind_actor<S>(m);
  bind_phase_helpers<S>(m);
}

template void bind_library<double>(py::module_& m);
template void bind_library<float>(py::module_& m);

}  // namespace phasesync_python
