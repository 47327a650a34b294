#include "phasesync_sim/control/policy.hpp"

#include <cstdlib>
#include <stdexcept>
#include <utility>

#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/control/batch_policy.hpp"

namespace phasesync_sim {

namespace obs = phasesync::actor_obs;

bool FeedThroughPolicy::act(const ActorObservation& o, JointVector& action) {
  // o[kReferenceJointPosition ...] holds q_ref - q0, so the inverse of Eq. 7 is a division.
  action = (o.segment<phasesync::kNumJoints>(obs::kReferenceJointPosition) / action_scale_rad_)
               .cwiseMax(-action_clip_)
               .cwiseMin(action_clip_);
  return true;
}

const char* to_string(ActorPrecision precision) noexcept {
  return precision == ActorPrecision::Float ? "float" : "double";
}

ActorPrecision parse_actor_precision(const std::string& text) {
  if (text == "double") return ActorPrecision::Double;
  if (text == "float") return ActorPrecision::Float;
  throw std::invalid_argument("actor precision must be double or float, got '" +
                              text.substr(0, 64) + "'");
}

std::unique_ptr<BatchPolicy> Policy::make_batch(int) const {
  return nullptr;
}

ActorPolicy::ActorPolicy(const std::string& path, ActorPrecision precision)
    : path_(path), precision_(precision) {
  std::string error;
  phasesync::RecurrentActorLoadOptions options;
  options.expected_observation_size = phasesync::paper::kActorObservationDim;
  if (!actor_.load(path, &error, options)) throw std::runtime_error(error);
  single_ = make_batch(1);
}

ActorPolicy::ActorPolicy(phasesync::RecurrentActor<double> actor, std::string label,
                         ActorPrecision precision)
    : path_(std::move(label)), actor_(std::move(actor)), precision_(precision) {
  check_loaded();
  single_ = make_batch(1);
}

ActorPolicy::~ActorPolicy() = default;

void ActorPolicy::check_loaded() const {
  if (actor_.observation_size() != phasesync::paper::kActorObservationDim) {
    throw std::runtime_error(path_ + ": actor is not loaded or does not take the 70-D observation");
  }
}

void ActorPolicy::reset() {
  single_->reset(0);
}

bool ActorPolicy::act(const ActorObservation& o, JointVector& action) {
  const int slot = 0;
  ObservationBatch obs = o;
  ActionBatch a(phasesync::kNumJoints, 1);
  bool ok = false;
  single_->act(&slot, 1, obs, a, &ok);
  if (ok) action = a.col(0);
  return ok;
}

std::unique_ptr<BatchPolicy> ActorPolicy::make_batch(int capacity) const {
  if (precision_ == ActorPrecision::Float) {
    return std::make_unique<ActorBatchPolicy<float>>(actor_, capacity);
  }
  return std::make_unique<ActorBatchPolicy<double>>(actor_, capacity);
}

std::string shipped_policy_path() {
  if (const char* env = std::getenv("PHASESYNC_POLICY_DIR")) {
    return std::string(env) + "/wfc_policy.safetensors";
  }
  // Shipped models live in data/models/, installed with data/.
  return default_data_dir() + "/models/wfc_policy.safetensors";
}

std::string resolve_policy_spec(const std::string& spec, bool harness) {
  if (spec == "auto") return harness ? "feed-through" : shipped_policy_path();
  if (spec == "wfc") return shipped_policy_path();
  // Anything else must be an actor file; a mistyped name ("feedthrough") would otherwise be
  // reported as a missing file.
  const std::string suffix = ".safetensors";
  if (spec != "feed-through" &&
      (spec.size() <= suffix.size() ||
       spec.compare(spec.size() - suffix.size(), suffix.size(), suffix))) {
    throw std::invalid_argument("--policy: unknown policy '" + spec.substr(0, 64) +
                                "' (expected auto, wfc, feed-through or an actor .safetensors "
                                "file)");
  }
  return spec;
}

PolicyFactory make_policy_factory(const std::string& spec_in, ActorPrecision precision) {
  const std::string spec = resolve_policy_spec(spec_in, false);
  if (spec == "feed-through") {
    return [] { return std::make_unique<FeedThroughPolicy>(); };
  }
  // Validate once (clear message for a bad file), then load per worker.
  ActorPolicy probe(spec, precision);
  return [spec, precision] { return std::make_unique<ActorPolicy>(spec, precision); };
}

}  // namespace phasesync_sim
