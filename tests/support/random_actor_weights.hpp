// Random recurrent-actor weights of any size (uniform in [-0.1, 0.1]), for tests that need an
// actor of a given shape rather than a trained one.
#pragma once

#include <random>
#include <vector>

#include "phasesync/io/recurrent_actor.hpp"

namespace phasesync_test {

template <typename S>
phasesync::RecurrentActorWeights<S> random_weights(int obs, int hidden,
                                                   const std::vector<int>& layers, unsigned seed,
                                                   bool with_normalizer = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  auto fill = [&](auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = S(u(rng));
  };
  phasesync::RecurrentActorWeights<S> w;
  w.weight_ih.resize(3 * hidden, obs);
  w.weight_hh.resize(3 * hidden, hidden);
  w.bias_ih.resize(3 * hidden);
  w.bias_hh.resize(3 * hidden);
  fill(w.weight_ih);
  fill(w.weight_hh);
  fill(w.bias_ih);
  fill(w.bias_hh);
  int in = hidden;
  for (int d : layers) {
    w.layer_weights.emplace_back(d, in);
    w.layer_biases.emplace_back(d);
    fill(w.layer_weights.back());
    fill(w.layer_biases.back());
    in = d;
  }
  if (with_normalizer) {
    w.normalizer_mean.resize(obs);
    w.normalizer_std.resize(obs);
    fill(w.normalizer_mean);
    fill(w.normalizer_std);
    w.normalizer_std = w.normalizer_std.cwiseAbs().array() + S(0.05);
  }
  return w;
}

}  // namespace phasesync_test
