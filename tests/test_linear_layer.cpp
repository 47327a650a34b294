// The Linear-layer kernels (linear_layer.hpp) and the batched actor forward pass: every output is
// the in-order sum the header documents, a column of a batch is bit-identical to the same column
// alone whatever the batch size (within rounding where the compiler contracts into fused
// multiply-adds, kMayContract), rejected columns change nothing, and neither allocates.
#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC before Eigen

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>
#include <vector>

#include "phasesync/io/recurrent_actor.hpp"
#include "phasesync/linear_layer.hpp"
#include "support/random_actor_weights.hpp"

using namespace phasesync;
using phasesync_test::NoAllocationScope;

namespace {

template <typename S>
std::vector<S> random_values(std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<S> v(count);
  for (S& x : v) x = S(u(rng));
  return v;
}

// The documented sum, one output at a time, written out plainly.
template <typename S>
S reference_output(const std::vector<S>& w, int rows, int cols, const S* x, const std::vector<S>& b,
                   int i) {
  S acc = S(0);
  for (int k = 0; k < cols; ++k)
    acc += w[std::size_t(k) * std::size_t(rows) + std::size_t(i)] * x[k];
  return acc + b[std::size_t(i)];
}

// Built for a core with fused multiply-adds, GCC contracts a * b + c into one by default
// (-ffp-contract=fast), and where it does so depends on each loop's shape: the one-column kernel, a
// batch tile and the reference below then round differently. The kernels' sums keep their order,
// so the outputs agree within a rounding per term; without FMA they are the same bits.
#if defined(__FMA__) || defined(__FMA4__) || defined(__ARM_FEATURE_FMA)
constexpr bool kMayContract = true;
#else
constexpr bool kMayContract = false;
#endif

// Sum of |terms| of output i: the scale of its rounding.
template <typename S>
S output_magnitude(const std::vector<S>& w, int rows, int cols, const S* x, const std::vector<S>& b,
                   int i) {
  S sum = std::fabs(b[std::size_t(i)]);
  for (int k = 0; k < cols; ++k)
    sum += std::fabs(w[std::size_t(k) * std::size_t(rows) + std::size_t(i)] * x[k]);
  return sum;
}

// Equal bits, or with contraction within one rounding per term of magnitude.
template <typename S>
bool same_sum(S a, S b, int terms, S magnitude) {
  if (!kMayContract) return a == b;
  return std::fabs(a - b) <= S(terms + 1) * std::numeric_limits<S>::epsilon() * magnitude;
}

// An actor output or state, batched against alone: equal bits, or with contraction close (40
// recurrent steps of products rounded differently; the states and actions are O(1)).
template <typename S>
bool same_value(S a, S b) {
  if (!kMayContract) return a == b;
  const S tolerance = std::is_same_v<S, float> ? S(1e-4) : S(1e-10);
  return std::fabs(a - b) <= tolerance * (S(1) + std::fabs(a));
}

}  // namespace

TEMPLATE_TEST_CASE("linear layer: every output is the in-order sum, one column or a batch",
                   "[linear_layer]", float, double) {
  using S = TestType;
  for (const auto& [rows, cols] :
       {std::pair{1, 1}, {6, 128}, {23, 5}, {24, 70}, {37, 9}, {768, 256}, {512, 256}, {3, 1000}}) {
    const std::vector<S> w =
        random_values<S>(std::size_t(rows) * std::size_t(cols), 11u + unsigned(rows));
    const std::vector<S> b = random_values<S>(std::size_t(rows), 5u);
    for (int batch : {1, 2, 3, 4, 5, 9, 33}) {
      INFO("rows " << rows << " cols " << cols << " batch " << batch);
      const std::vector<S> x =
          random_values<S>(std::size_t(cols) * std::size_t(batch), 7u + unsigned(batch));
      std::vector<S> y_batch(std::size_t(rows) * std::size_t(batch), S(-7));
      std::vector<S> y_packed(y_batch.size(), S(-7));
      std::vector<S> y_single(std::size_t(rows), S(-7));
      std::vector<S> packed(w.size(), S(0));
      pack_linear_weights(w.data(), rows, cols, packed.data());
      {
        NoAllocationScope guard;
        linear_layer_batch(w.data(), rows, cols, x.data(), cols, batch, b.data(), y_batch.data(),
                           rows);
        linear_layer_batch_packed(packed.data(), rows, cols, x.data(), cols, batch, b.data(),
                                  y_packed.data(), rows);
        CHECK(guard.allocations() == 0);
      }
      bool all_equal = true;
      for (int j = 0; j < batch; ++j) {
        const S* xj = x.data() + std::size_t(j) * std::size_t(cols);
        linear_layer(w.data(), rows, cols, xj, b.data(), y_single.data());
        for (int i = 0; i < rows; ++i) {
          const S ref = reference_output(w, rows, cols, xj, b, i);
          const S m = output_magnitude(w, rows, cols, xj, b, i);
          const std::size_t at = std::size_t(j) * std::size_t(rows) + std::size_t(i);
          const S yb = y_batch[at];
          all_equal = all_equal && same_sum(yb, y_packed[at], cols, m) &&
                      same_sum(yb, y_single[std::size_t(i)], cols, m) && same_sum(yb, ref, cols, m);
        }
      }
      CHECK(all_equal);
    }
  }
}

TEMPLATE_TEST_CASE("batched actor: each column is the single step, bit for bit, whatever the batch",
                   "[linear_layer][recurrent_actor]", float, double) {
  using S = TestType;
  RecurrentActor<S> single;
  std::string error;
  REQUIRE(
      single.load_weights(phasesync_test::random_weights<S>(70, 64, {96, 48, 6}, 3, true), &error));
  const RecurrentActorView<S> view = single.view();
  const int obs = 70, hidden = 64, actions = 6, capacity = 13;
  std::vector<S> x(std::size_t(obs * capacity)), gi(std::size_t(3 * hidden * capacity)),
      gh(gi.size()), h_next(std::size_t(hidden * capacity));
  std::vector<std::vector<S>> outs{std::vector<S>(std::size_t(96 * capacity)),
                                   std::vector<S>(std::size_t(48 * capacity)),
                                   std::vector<S>(std::size_t(6 * capacity))};
  RecurrentActorBatchScratch<S> scratch;
  scratch.capacity = capacity;
  scratch.x = x.data();
  scratch.gi = gi.data();
  scratch.gh = gh.data();
  scratch.h_next = h_next.data();
  for (std::size_t l = 0; l < outs.size(); ++l) scratch.layer_out[l] = outs[l].data();

  std::vector<S> packed_storage(std::size_t(packed_actor_weights_size(view)));
  const PackedActorWeights<S> packed = pack_actor_weights(view, packed_storage.data());
  for (const auto& [batch, use_packed] : {std::pair{1, false},
                                          {4, false},
                                          {5, false},
                                          {13, false},
                                          {1, true},
                                          {5, true},
                                          {13, true}}) {
    INFO("batch " << batch << (use_packed ? ", packed weights" : ""));
    std::vector<S> h(std::size_t(hidden * batch), S(0)), act(std::size_t(actions * batch), S(9));
    std::vector<RecurrentActor<S>> alone(std::size_t(batch), single);
    for (RecurrentActor<S>& a : alone) a.reset();
    std::vector<Result> result(static_cast<std::size_t>(batch));
    std::mt19937 rng(17);
    std::normal_distribution<double> g(0.0, 1.0);
    bool equal = true;
    for (int step = 0; step < 40; ++step) {
      std::vector<S> o(std::size_t(obs * batch));
      for (S& v : o) v = S(g(rng));
      // Column 2 gets a NaN every fifth step: it must keep its state; the others go on.
      if (batch > 2 && step % 5 == 3)
        o[std::size_t(2 * obs + 7)] = std::numeric_limits<S>::quiet_NaN();
      const std::vector<S> h_before = h, act_before = act;
      {
        NoAllocationScope guard;
        recurrent_actor_forward_batch(view, scratch, batch, o.data(), h.data(), act.data(),
                                      result.data(), use_packed ? &packed : nullptr);
        CHECK(guard.allocations() == 0);
      }
      for (int j = 0; j < batch; ++j) {
        VectorX<S> oj = Eigen::Map<const VectorX<S>>(o.data() + j * obs, obs);
        VectorX<S> aj = Eigen::Map<const VectorX<S>>(act_before.data() + j * actions, actions);
        const Result r = alone[std::size_t(j)].act(oj, aj);
        equal = equal && r == result[std::size_t(j)];
        for (int i = 0; i < actions; ++i)
          equal = equal && same_value(aj[i], act[std::size_t(j * actions + i)]);
        for (int i = 0; i < hidden; ++i) {
          equal = equal && same_value(alone[std::size_t(j)].hidden_state()[i],
                                      h[std::size_t(j * hidden + i)]);
        }
        if (batch > 2 && j == 2 && step % 5 == 3) {
          CHECK(r == Result::ErrorNonFinite);
          for (int i = 0; i < hidden; ++i)
            equal =
                equal && h[std::size_t(2 * hidden + i)] == h_before[std::size_t(2 * hidden + i)];
        }
      }
    }
    CHECK(equal);
  }
}

// The float activations (recurrent_actor_view.hpp) are computed in double where the FPU has it:
// they must round to the nearest float of the true value (within one unit in the last place),
// keep tanh odd, and carry the limits and NaN through.
TEST_CASE("actor activations: float expm1 and tanh within one ulp of the true value",
          "[recurrent_actor]") {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> exponent(-40.0, 4.5);
  int worst_ulps = 0;
  for (int i = 0; i < 200000; ++i) {
    const float x = float(-std::exp2(exponent(rng)));  // negative, 1e-12 ... 22
    const float e = detail::actor_expm1(x);
    const float e_true = float(std::expm1(static_cast<long double>(x)));
    const float t = detail::actor_tanh(-x), t_true = float(std::tanh(static_cast<long double>(-x)));
    for (const auto& [got, want] : {std::pair{e, e_true}, {t, t_true}}) {
      int ulps = 0;
      for (float v = want; v != got && ulps < 4; ++ulps) v = std::nextafter(v, got);
      worst_ulps = std::max(worst_ulps, ulps);
    }
    CHECK(detail::actor_tanh(x) == -t);
  }
  CHECK(worst_ulps <= 1);
  const float inf = std::numeric_limits<float>::infinity();
  CHECK(detail::actor_expm1(-inf) == -1.0f);
  CHECK(detail::actor_tanh(inf) == 1.0f);
  CHECK(detail::actor_tanh(-inf) == -1.0f);
  CHECK(detail::actor_tanh(0.0f) == 0.0f);
  CHECK(std::isnan(detail::actor_expm1(std::numeric_limits<float>::quiet_NaN())));
  CHECK(std::isnan(detail::actor_tanh(std::numeric_limits<float>::quiet_NaN())));
}
