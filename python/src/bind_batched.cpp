// BatchedSynchronizer: N PhaseSynchronizers stepped by one C++ loop with the GIL released, for a
// vectorized training environment (docs/python.md, "Batched synchronizer"). Inputs are (N, ...)
// arrays, outputs fresh (N, ...) arrays. A rejected row does not raise: its code (< 0) is in
// out["result"], its output rows are NaN (never a stale or partial value) and its synchronizer's
// state is unchanged, as for a single step.
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "phasesync/phase_synchronizer.hpp"

namespace phasesync_python {

namespace {

using namespace phasesync;

template <typename S>
using Array = py::array_t<S, py::array::c_style | py::array::forcecast>;

// A per-environment input: an (N, tail...) array, or (for scalars) a single value broadcast.
template <typename T>
struct Column {
  Array<T> array;
  const T* data = nullptr;
  bool broadcast = false;
  T at(py::ssize_t i, py::ssize_t k = 0, py::ssize_t width = 1) const {
    return broadcast ? data[k] : data[i * width + k];
  }
};

template <typename T>
Column<T> column(const py::object& value, const char* name, py::ssize_t n, py::ssize_t width,
                 T fallback) {
  Column<T> c;
  if (value.is_none()) {
    c.array = Array<T>(width);
    for (py::ssize_t k = 0; k < width; ++k) c.array.mutable_data()[k] = fallback;
    c.broadcast = true;
  } else {
    c.array = Array<T>::ensure(value);
    if (!c.array) throw py::type_error(std::string(name) + ": not convertible to an array");
    const bool scalar = c.array.ndim() == 0 && width == 1;
    const bool rows = c.array.ndim() == (width == 1 ? 1 : 2) && c.array.shape(0) == n &&
                      (width == 1 || c.array.shape(1) == width);
    if (!scalar && !rows) {
      throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(n) +
                            (width == 1 ? ",)" : ", " + std::to_string(width) + ")") +
                            (width == 1 ? " or a scalar" : ""));
    }
    c.broadcast = scalar;
  }
  c.data = c.array.data();
  return c;
}

template <typename S>
class BatchedSynchronizer {
 public:
  // Room for 32 estimator candidates (the paper uses 29) instead of the default 64: each state is
  // 256 B (double) smaller, and 4,096 of them are streamed through the cache every step. A
  // configuration with more candidates is rejected with the estimator's message.
  static constexpr int kMaxCandidates = 32;
  using Sync = PhaseSynchronizer<S, kMaxCandidates>;

  BatchedSynchronizer(BankPtr<S> bank, const SynchronizerConfig<S>& config, int num_envs)
      : bank_(std::move(bank)) {
    if (num_envs <= 0) throw py::value_error("num_envs must be positive");
    check(Sync::validate(bank_->view(), config), "BatchedSynchronizer");
    syncs_.resize(std::size_t(num_envs));
    for (auto& s : syncs_) check(s.init(bank_->view(), config), "BatchedSynchronizer.init");
  }

  int num_envs() const { return int(syncs_.size()); }

  py::dict step(const py::object& human_phase, const py::object& cadence, const py::object& q,
                const py::object& qd, const py::object& valid, const py::object& variant,
                const py::object& dt, const py::object& human_age, const py::object& encoder_age) {
    const py::ssize_t n = num_envs();
    const auto phi = column<S>(human_phase, "human_phase_cycles", n, 1, S(0));
    const auto cad = column<S>(cadence, "cadence_scale", n, 1, S(1));
    const auto pos = column<S>(q, "joint_position_rad", n, kNumJoints, S(0));
    const auto vel = column<S>(qd, "joint_velocity_radps", n, kNumJoints, S(0));
    const auto ok = column<bool>(valid, "human_phase_valid", n, 1, true);
    const auto var = column<int>(variant, "variant", n, 1, 0);
    const auto step_dt = column<S>(dt, "dt_s", n, 1, S(1) / S(paper::kControlRateHz));
    const auto hage = column<S>(human_age, "human_phase_age_s", n, 1, S(0));
    const auto eage = column<S>(encoder_age, "encoder_age_s", n, 1, S(0));

    py::array_t<std::int8_t> result(n);
    std::vector<py::array_t<S>> scalars;
    for (int k = 0; k < kScalars; ++k) scalars.emplace_back(n);
    py::array_t<bool> used(n), jumped(n), saturated(n);
    py::array_t<S> ref_q({n, py::ssize_t(kNumJoints)}), ref_qd({n, py::ssize_t(kNumJoints)});
    py::array_t<S> prev_q({n, py::ssize_t(kNumPreviews), py::ssize_t(kNumJoints)});
    py::array_t<S> prev_qd({n, py::ssize_t(kNumPreviews), py::ssize_t(kNumJoints)});
    py::array_t<S> torso({n, py::ssize_t(4)}), amplitude({n, py::ssize_t(3)});

    std::int8_t* r = result.mutable_data();
    S* sc[kScalars];
    for (int k = 0; k < kScalars; ++k) sc[k] = scalars[std::size_t(k)].mutable_data();
    bool *u = used.mutable_data(), *j = jumped.mutable_data(), *sa = saturated.mutable_data();
    S *rq = ref_q.mutable_data(), *rqd = ref_qd.mutable_data(), *pq = prev_q.mutable_data(),
      *pqd = prev_qd.mutable_data(), *tq = torso.mutable_data(), *am = amplitude.mutable_data();
    {
      py::gil_scoped_release release;
      SynchronizerInput<S> in;
      SynchronizerOutput<S> out;
      const S nan = std::numeric_limits<S>::quiet_NaN();
      for (py::ssize_t i = 0; i < n; ++i) {
        in.human_phase_cycles = phi.at(i);
        in.human_phase_valid = ok.at(i);
        in.human_phase_age_s = hage.at(i);
        in.cadence_scale = cad.at(i);
        in.variant = var.at(i);
        for (int k = 0; k < kNumJoints; ++k) {
          in.joint_position_rad[k] = pos.at(i, k, kNumJoints);
          in.joint_velocity_radps[k] = vel.at(i, k, kNumJoints);
        }
        in.encoder_age_s = eage.at(i);
        in.dt_s = step_dt.at(i);
        const Result res = syncs_[std::size_t(i)].step(in, out);
        r[i] = static_cast<std::int8_t>(res);
        if (is_error(res)) {
          for (int k = 0; k < kScalars; ++k) sc[k][i] = nan;
          u[i] = j[i] = sa[i] = false;
          for (int k = 0; k < kNumJoints; ++k)
            rq[i * kNumJoints + k] = rqd[i * kNumJoints + k] = nan;
          for (int k = 0; k < kNumPreviews * kNumJoints; ++k) {
            pq[i * kNumPreviews * kNumJoints + k] = pqd[i * kNumPreviews * kNumJoints + k] = nan;
          }
          for (int k = 0; k < 4; ++k) tq[4 * i + k] = nan;
          for (int k = 0; k < 3; ++k) am[3 * i + k] = nan;
          continue;
        }
        sc[0][i] = out.delta;
        sc[1][i] = out.playback_scale;
        sc[2][i] = out.delivered_phase_cycles;
        sc[3][i] = out.robot_phase_cycles;
        sc[4][i] = out.human_error_cycles;
        sc[5][i] = out.filtered_robot_error_cycles;
        sc[6][i] = out.descriptor.cadence_scale;
        sc[7][i] = out.jump_cycles;
        u[i] = out.human_phase_used;
        j[i] = out.jumped;
        sa[i] = out.saturated;
        for (int k = 0; k < kNumJoints; ++k) {
          rq[i * kNumJoints + k] = out.current.joint_position_rad[k];
          rqd[i * kNumJoints + k] = out.current.joint_velocity_radps[k];
        }
        for (int p = 0; p < kNumPreviews; ++p) {
          const PreviewFrame<S>& f = out.previews[std::size_t(p)];
          for (int k = 0; k < kNumJoints; ++k) {
            pq[(i * kNumPreviews + p) * kNumJoints + k] = f.joint_position_rad[k];
            pqd[(i * kNumPreviews + p) * kNumJoints + k] = f.joint_velocity_radps[k];
          }
        }
        const auto q4 = quat_wxyz(out.current.torso_orientation);
        for (int k = 0; k < 4; ++k) tq[4 * i + k] = q4[k];
        am[3 * i + 0] = out.descriptor.amplitude.hip;
        am[3 * i + 1] = out.descriptor.amplitude.knee;
        am[3 * i + 2] = out.descriptor.amplitude.ankle;
      }
    }
    py::dict d;
    d["result"] = result;
    const char* names[kScalars] = {"delta",
                                   "playback_scale",
                                   "delivered_phase_cycles",
                                   "robot_phase_cycles",
                                   "human_error_cycles",
                                   "filtered_robot_error_cycles",
                                   "cadence_scale",
                                   "jump_cycles"};
    for (int k = 0; k < kScalars; ++k) d[names[k]] = scalars[std::size_t(k)];
    d["human_phase_used"] = used;
    d["jumped"] = jumped;
    d["saturated"] = saturated;
    d["joint_position_rad"] = ref_q;
    d["joint_velocity_radps"] = ref_qd;
    d["preview_joint_position_rad"] = prev_q;
    d["preview_joint_velocity_radps"] = prev_qd;
    d["torso_orientation_wxyz"] = torso;
    d["amplitude_scales"] = amplitude;
    return d;
  }

  // Restarts the environments where mask is true at their phase (scalar or (N,)).
  void reset(const py::object& mask, const py::object& phase) {
    const py::ssize_t n = num_envs();
    const auto m = column<bool>(mask, "mask", n, 1, true);
    const auto p = column<S>(phase, "phase_cycles", n, 1, S(0));
    for (py::ssize_t i = 0; i < n; ++i) {
      if (!std::isfinite(p.at(i))) throw py::value_error("phase_cycles: NaN or Inf");
    }
    for (py::ssize_t i = 0; i < n; ++i) {
      if (m.at(i)) syncs_[std::size_t(i)].reset(p.at(i));
    }
  }

  py::dict state() const {
    const py::ssize_t n = num_envs();
    py::array_t<std::int64_t> cycle(n), steps(n);
    py::array_t<S> frame(n), filtered(n), held(n);
    for (py::ssize_t i = 0; i < n; ++i) {
      const auto& s = syncs_[std::size_t(i)];
      cycle.mutable_data()[i] = s.cursor().cycle;
      frame.mutable_data()[i] = s.cursor().frame;
      filtered.mutable_data()[i] = s.estimator().filtered_offset_cycles();
      held.mutable_data()[i] = s.held_cadence_scale();
      steps.mutable_data()[i] = s.diagnostics().steps;
    }
    py::dict d;
    d["cursor_cycle"] = cycle;
    d["cursor_frame"] = frame;
    d["filtered_robot_error_cycles"] = filtered;
    d["held_cadence_scale"] = held;
    d["steps"] = steps;
    return d;
  }

 private:
  static constexpr int kScalars = 8;
  BankPtr<S> bank_;
  std::vector<Sync> syncs_;
};

}  // namespace

template <typename S>
void bind_batched(py::module_& m) {
  using B = BatchedSynchronizer<S>;
  py::class_<B>(m, "BatchedSynchronizer",
                "N synchronizers stepped in one C++ loop with the GIL released (docs/python.md).")
      .def(py::init<BankPtr<S>, const SynchronizerConfig<S>&, int>(), py::arg("bank"),
           py::arg("config"), py::arg("num_envs"))
      .def_property_readonly("num_envs", &B::num_envs)
      .def("step", &B::step, py::arg("human_phase_cycles"), py::arg("cadence_scale") = py::none(),
           py::arg("joint_position_rad") = py::none(), py::arg("joint_velocity_radps") = py::none(),
           py::arg("human_phase_valid") = py::none(), py::arg("variant") = py::none(),
           py::arg("dt_s") = py::none(), py::arg("human_phase_age_s") = py::none(),
           py::arg("encoder_age_s") = py::none(),
           "One step of every environment; inputs (N,) / (N, 6) arrays or scalars; returns a "
           "dict of (N, ...) arrays with 'result' the per-environment Result code.")
      .def("reset", &B::reset, py::arg("mask") = py::none(), py::arg("phase_cycles") = py::none(),
           "Restarts the environments where mask (N,) is true (all when None).")
      .def("state", &B::state, "Cursor, filtered robot error, held cadence and step count");
}

template void bind_batched<double>(py::module_& m);
template void bind_batched<float>(py::module_& m);

}  // namespace phasesync_python
