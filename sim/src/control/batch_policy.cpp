#include "phasesync_sim/control/batch_policy.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace phasesync_sim {

namespace {

// The weights of a double actor as S. Weights read from a float32 file and widened to double
// narrow back to the file's values exactly, so a float actor made here equals one loaded as float.
template <typename S>
phasesync::RecurrentActorWeights<S> weights_as(const phasesync::RecurrentActorWeights<double>& w) {
  phasesync::RecurrentActorWeights<S> out;
  out.weight_ih = w.weight_ih.cast<S>();
  out.weight_hh = w.weight_hh.cast<S>();
  out.bias_ih = w.bias_ih.cast<S>();
  out.bias_hh = w.bias_hh.cast<S>();
  for (const auto& m : w.layer_weights) out.layer_weights.push_back(m.cast<S>());
  for (const auto& b : w.layer_biases) out.layer_biases.push_back(b.cast<S>());
  out.normalizer_mean = w.normalizer_mean.cast<S>();
  out.normalizer_std = w.normalizer_std.cast<S>();
  out.action_clip = w.action_clip;
  out.activation = w.activation;
  return out;
}

}  // namespace

template <typename S>
ActorBatchPolicy<S>::ActorBatchPolicy(const phasesync::RecurrentActor<double>& actor, int capacity)
    : capacity_(capacity) {
  if (capacity < 1) throw std::invalid_argument("batch policy: capacity must be >= 1");
  std::string error;
  if (!actor_.load_weights(weights_as<S>(actor.weights()), &error)) {
    throw std::runtime_error("batch policy: " + error);
  }
  const int n_obs = actor_.observation_size(), n = actor_.hidden_size();
  hidden_.setZero(n, capacity);
  obs_.resize(n_obs, capacity);
  h_.resize(n, capacity);
  action_.resize(actor_.action_size(), capacity);
  x_.resize(n_obs, capacity);
  gi_.resize(3 * n, capacity);
  gh_.resize(3 * n, capacity);
  h_next_.resize(n, capacity);
  for (int rows : actor_.layer_sizes()) layer_out_.emplace_back(rows, capacity);
  result_.resize(std::size_t(capacity));
  scratch_.capacity = capacity;
  scratch_.x = x_.data();
  scratch_.gi = gi_.data();
  scratch_.gh = gh_.data();
  scratch_.h_next = h_next_.data();
  for (std::size_t l = 0; l < layer_out_.size(); ++l) scratch_.layer_out[l] = layer_out_[l].data();
  packed_storage_.resize(std::size_t(phasesync::packed_actor_weights_size(actor_.view())));
  packed_ = phasesync::pack_actor_weights(actor_.view(), packed_storage_.data());
}

template <typename S>
void ActorBatchPolicy<S>::gather(const int* slots, int count, const ObservationBatch& obs) {
  for (int j = 0; j < count; ++j) {
    obs_.col(j) = obs.col(j).template cast<S>();
    h_.col(j) = hidden_.col(slots[j]);
  }
}

template <typename S>
void ActorBatchPolicy<S>::scatter(const int* slots, int count, ActionBatch& actions, bool* ok) {
  for (int j = 0; j < count; ++j) {
    ok[j] = !phasesync::is_error(result_[std::size_t(j)]);
    if (!ok[j]) continue;  // the slot keeps its GRU state (recurrent_actor_forward's rule)
    hidden_.col(slots[j]) = h_.col(j);
    actions.col(j) = action_.col(j).template cast<double>();
  }
}

template <typename S>
void ActorBatchPolicy<S>::act(const int* slots, int count, const ObservationBatch& obs,
                              ActionBatch& actions, bool* ok) {
  if (count < 1 || count > capacity_ || obs.cols() < count || actions.cols() < count) {
    throw std::invalid_argument("batch policy: step of " + std::to_string(count) + " columns");
  }
  gather(slots, count, obs);
  phasesync::recurrent_actor_forward_batch(actor_.view(), scratch_, count, obs_.data(), h_.data(),
                                           action_.data(), result_.data(), &packed_);
  scatter(slots, count, actions, ok);
}

template class ActorBatchPolicy<double>;
template class ActorBatchPolicy<float>;

IndependentBatchPolicy::IndependentBatchPolicy(const PolicyFactory& factory, int capacity) {
  if (capacity < 1) throw std::invalid_argument("batch policy: capacity must be >= 1");
  for (int k = 0; k < capacity; ++k) slots_.push_back(factory());
}

void IndependentBatchPolicy::act(const int* slots, int count, const ObservationBatch& obs,
                                 ActionBatch& actions, bool* ok) {
  for (int j = 0; j < count; ++j) {
    const ActorObservation o = obs.col(j);
    JointVector a = JointVector::Zero();
    ok[j] = slots_[std::size_t(slots[j])]->act(o, a);
    actions.col(j) = a;
  }
}

std::unique_ptr<BatchPolicy> make_batch_policy(const PolicyFactory& factory, int capacity) {
  if (std::unique_ptr<BatchPolicy> own = factory()->make_batch(capacity)) return own;
  return std::make_unique<IndependentBatchPolicy>(factory, capacity);
}

}  // namespace phasesync_sim
