// Shared pieces of the Python bindings (docs/python.md): the error convention and array helpers.
//
// Error convention: a call on one object (Synchronizer.step, Actor.act, ...) that the library
// rejects raises phasesync.RejectedInput (a ValueError) whose message starts with the Result name
// and says that nothing changed; the object's state is then exactly as before (the library's
// guarantee, tested in tests/python). Degraded-but-working codes (HumanPhaseUnavailable) do not
// raise: they come back in the output's `result`. The batched synchronizer cannot raise for one
// environment among thousands, so it returns the codes as an array instead.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/result.hpp"

namespace phasesync_python {

namespace py = pybind11;

// Thrown by the bindings; registered as phasesync.RejectedInput (subclass of ValueError).
struct RejectedInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What each code means (result.hpp), for the exception message.
inline const char* describe(phasesync::Result r) noexcept {
  using phasesync::Result;
  switch (r) {
    case Result::Ok:
      return "ok";
    case Result::HumanPhaseUnavailable:
      return "the human phase is flagged invalid or stale; the fallback rule ran";
    case Result::ResumedAfterHold:
      return "the step ran normally after rejected inputs the controller held through";
    case Result::ErrorNonFinite:
      return "NaN or Inf in an input field";
    case Result::ErrorNonPositiveTimeStep:
      return "the time step dt_s must be > 0";
    case Result::ErrorNonPositiveCadence:
      return "the cadence scale must be > 0";
    case Result::ErrorIndexOutOfRange:
      return "an index (motion variant, size) is out of range";
    case Result::ErrorMagnitudeOutOfRange:
      return "a magnitude (dt, cadence, joint angle or velocity) is beyond its documented limit";
    case Result::ErrorStaleSensor:
      return "the encoder sample is older than the configured limit (or its age is negative)";
    case Result::ErrorInvalidConfig:
      return "the configuration was rejected";
    case Result::ErrorNotInitialized:
      return "the object is not initialized";
    case Result::ErrorWatchdogTripped:
      return "too many consecutive rejected inputs: the controller holds until the caller decides";
  }
  return "unknown result";
}

// Raises RejectedInput for an error code; returns the code otherwise.
inline phasesync::Result check(phasesync::Result r, const char* call) {
  if (phasesync::is_error(r)) {
    throw RejectedInput(std::string(phasesync::to_string(r)) + ": " + call + ": " + describe(r) +
                        " (nothing changed)");
  }
  return r;
}

inline void check(const phasesync::Validation& v, const char* what) {
  if (!v) {
    throw RejectedInput(std::string(phasesync::to_string(v.result)) + ": " + what + ": " +
                        v.message);
  }
}

// An owning paper-capacity bank on the heap (~1 MB in double), shared by the objects that view
// it (a synchronizer keeps its bank alive).
template <typename S>
struct Bank {
  std::unique_ptr<phasesync::PaperMotionBank<S>> bank =
      std::make_unique<phasesync::PaperMotionBank<S>>();
  phasesync::MotionBankView<S> view() const { return bank->view(); }
};
template <typename S>
using BankPtr = std::shared_ptr<Bank<S>>;

// Quaternion <-> (w, x, y, z).
template <typename S>
Eigen::Matrix<S, 4, 1> quat_wxyz(const phasesync::Quat<S>& q) {
  return {q.w(), q.x(), q.y(), q.z()};
}

template <typename S>
const char* scalar_name();
template <>
inline const char* scalar_name<double>() {
  return "float64";
}
template <>
inline const char* scalar_name<float>() {
  return "float32";
}

// Binders, one per file; each takes the module (or the f32/f64 submodule) to fill.
template <typename S>
void bind_library(py::module_& m);
template <typename S>
void bind_batched(py::module_& m);
void bind_sim(py::module_& m);

}  // namespace phasesync_python
