#include "phasesync_sim/policy.hpp"

#include <cstdlib>
#include <stdexcept>
#include <utility>

namespace phasesync_sim {

namespace obs = phasesync::actor_obs;

bool FeedThroughPolicy::act(const ActorObservation& o, JointVector& action) {
  // o[kReferenceJointPosition ...] holds q_ref - q0, so the inverse of Eq. 7 is a division.
  action = (o.segment<phasesync::kNumJoints>(obs::kReferenceJointPosition) / action_scale_rad_)
               .cwiseMax(-action_clip_)
               .cwiseMin(action_clip_);
  return true;
}

ActorPolicy::ActorPolicy(const std::string& path) : path_(path) {
  std::string error;
  phasesync::RecurrentActorLoadOptions options;
  options.expected_observation_size = phasesync::paper::kActorObservationDim;
  if (!actor_.load(path, &error, options)) throw std::runtime_error(error);
  obs_.resize(actor_.observation_size());
  action_.resize(actor_.action_size());
}

ActorPolicy::ActorPolicy(phasesync::RecurrentActor<double> actor, std::string label)
    : path_(std::move(label)), actor_(std::move(actor)) {
  if (actor_.observation_size() != phasesync::paper::kActorObservationDim) {
    throw std::runtime_error(path_ + ": actor is not loaded or does not take the 70-D observation");
  }
  obs_.resize(actor_.observation_size());
  action_.resize(actor_.action_size());
}

bool ActorPolicy::act(const ActorObservation& o, JointVector& action) {
  obs_ = o;
  if (phasesync::is_error(actor_.act(obs_, action_))) return false;
  action = action_;
  return true;
}

std::string shipped_policy_path() {
  if (const char* env = std::getenv("PHASESYNC_POLICY_DIR")) {
    return std::string(env) + "/wfc_policy.safetensors";
  }
  // sim/src/policy.cpp -> <repo>/sim/policies
  const std::string here = __FILE__;
  const std::size_t cut = here.rfind("/src/policy.cpp");
  return (cut == std::string::npos ? std::string("sim") : here.substr(0, cut)) +
         "/policies/wfc_policy.safetensors";
}

std::string resolve_policy_spec(const std::string& spec, bool harness) {
  if (spec == "auto") return harness ? "feed-through" : shipped_policy_path();
  if (spec == "wfc") return shipped_policy_path();
  return spec;
}

PolicyFactory make_policy_factory(const std::string& spec_in) {
  const std::string spec = resolve_policy_spec(spec_in, false);
  if (spec == "feed-through") {
    return [] { return std::make_unique<FeedThroughPolicy>(); };
  }
  // Validate once (clear message for a bad file), then load per worker.
  ActorPolicy probe(spec);
  return [spec] { return std::make_unique<ActorPolicy>(spec); };
}

}  // namespace phasesync_sim
