// Per-step cost of the paper-size recurrent actor (GRU 256 on the 70-D observation, MLP
// 512-256-128-6: 0.546 M multiply-adds per step), old and new in one run:
//   EigenGemv      the forward pass before linear_layer.hpp: Eigen's matrix-vector product per
//   layer
//                  (kept here only as the reference it was);
//   Single         recurrent_actor_forward (linear_layer.hpp: register-tiled, in-order sums);
//   Batch/B        recurrent_actor_forward_batch on B observations at once, per observation;
//   BatchPacked/B  the same over pack_actor_weights' copy of the weights (same bits; the weights
//                  stream through memory in the order the kernel reads them);
//   PeakMulAdd     this core's measured peak of independent multiply-adds in registers (the
//                  same SIMD width and mul + add instructions the kernels may use), the ceiling
//                  the fraction-of-peak counter is read against.
// Counters per actor step: macs, flops (2 per multiply-add), weight_bytes (every weight read
// once per step, or once per batch: the memory floor), gmacs (achieved, 1e9 multiply-adds per
// second). bench/actor_report.py turns the JSON into a table with the old/new ratio and the
// fraction of PeakMulAdd reached, all from the same run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "phasesync/io/recurrent_actor.hpp"

namespace {

using namespace phasesync;

constexpr int kObs = 70, kHidden = 256;
const std::vector<int> kLayers = {512, 256, 128, 6};

template <typename S>
RecurrentActor<S> paper_actor() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.06, 0.06);
  auto fill = [&](auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = S(u(rng));
  };
  RecurrentActorWeights<S> w;
  w.weight_ih.resize(3 * kHidden, kObs);
  w.weight_hh.resize(3 * kHidden, kHidden);
  w.bias_ih.resize(3 * kHidden);
  w.bias_hh.resize(3 * kHidden);
  for (auto* m : {&w.weight_ih, &w.weight_hh}) fill(*m);
  for (auto* v : {&w.bias_ih, &w.bias_hh}) fill(*v);
  int in = kHidden;
  for (int rows : kLayers) {
    w.layer_weights.emplace_back(rows, in);
    w.layer_biases.emplace_back(rows);
    fill(w.layer_weights.back());
    fill(w.layer_biases.back());
    in = rows;
  }
  RecurrentActor<S> actor;
  std::string error;
  if (!actor.load_weights(std::move(w), &error)) std::abort();
  return actor;
}

double macs_per_step() {
  double macs = 3.0 * kHidden * (kObs + kHidden);
  int in = kHidden;
  for (int rows : kLayers) {
    macs += double(rows) * in;
    in = rows;
  }
  return macs;
}

template <typename S>
void set_counters(benchmark::State& state, double steps_per_iteration, double batch) {
  const double macs = macs_per_step();
  state.SetItemsProcessed(int64_t(double(state.iterations()) * steps_per_iteration));
  state.counters["macs"] = macs;
  state.counters["flops"] = 2.0 * macs;
  state.counters["weight_bytes"] = macs * double(sizeof(S)) / batch;
  state.counters["gmacs"] = benchmark::Counter(
      double(state.iterations()) * steps_per_iteration * macs * 1e-9, benchmark::Counter::kIsRate);
}

// The forward pass as it was before linear_layer.hpp: Eigen's general matrix-vector product.
template <typename S>
struct EigenGemvActor {
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  const RecurrentActorWeights<S>& w;
  Vec h = Vec::Zero(kHidden), gi, gh, hn, x;
  std::vector<Vec> out;
  explicit EigenGemvActor(const RecurrentActorWeights<S>& weights) : w(weights) {
    for (int rows : kLayers) out.emplace_back(rows);
  }
  void act(const Vec& obs) {
    x = obs;
    gi.noalias() = w.weight_ih * x;
    gi += w.bias_ih;
    gh.noalias() = w.weight_hh * h;
    gh += w.bias_hh;
    hn.resize(kHidden);
    detail::gru_update(Eigen::Index(kHidden), gi.data(), gh.data(), h.data(), hn.data());
    for (std::size_t l = 0; l < out.size(); ++l) {
      out[l].noalias() = w.layer_weights[l] * (l == 0 ? hn : out[l - 1]);
      out[l] += w.layer_biases[l];
      if (l + 1 < out.size()) detail::actor_activate(w.activation, out[l]);
    }
    h = hn;
  }
};

template <typename S>
void BM_EigenGemv(benchmark::State& state) {
  const RecurrentActor<S> actor = paper_actor<S>();
  EigenGemvActor<S> old(actor.weights());
  const Eigen::Matrix<S, Eigen::Dynamic, 1> obs =
      Eigen::Matrix<S, Eigen::Dynamic, 1>::Constant(kObs, S(0.2));
  for (auto _ : state) {
    old.act(obs);
    benchmark::DoNotOptimize(old.out.back().data());
  }
  set_counters<S>(state, 1.0, 1.0);
}

template <typename S>
void BM_Single(benchmark::State& state) {
  RecurrentActor<S> actor = paper_actor<S>();
  const VectorX<S> obs = VectorX<S>::Constant(kObs, S(0.2));
  VectorX<S> action(6);
  for (auto _ : state) {
    benchmark::DoNotOptimize(actor.act(obs, action));
  }
  set_counters<S>(state, 1.0, 1.0);
}

template <typename S>
struct BatchBuffers {
  std::vector<S> x, gi, gh, hn, obs, h, action;
  std::vector<std::vector<S>> out;
  std::vector<Result> result;
  RecurrentActorBatchScratch<S> scratch;
  explicit BatchBuffers(int b)
      : x(std::size_t(kObs * b)),
        gi(std::size_t(3 * kHidden * b)),
        gh(gi.size()),
        hn(std::size_t(kHidden * b)),
        obs(std::size_t(kObs * b), S(0.2)),
        h(hn.size(), S(0)),
        action(std::size_t(6 * b)),
        result(std::size_t(b)) {
    scratch.capacity = b;
    scratch.x = x.data();
    scratch.gi = gi.data();
    scratch.gh = gh.data();
    scratch.h_next = hn.data();
    for (int rows : kLayers) out.emplace_back(std::size_t(rows * b));
    for (std::size_t l = 0; l < out.size(); ++l) scratch.layer_out[l] = out[l].data();
  }
};

template <typename S>
void run_batch(benchmark::State& state, bool packed_weights) {
  const int b = int(state.range(0));
  const RecurrentActor<S> actor = paper_actor<S>();
  const RecurrentActorView<S> view = actor.view();
  std::vector<S> storage(std::size_t(packed_actor_weights_size(view)));
  const PackedActorWeights<S> packed = pack_actor_weights(view, storage.data());
  BatchBuffers<S> buf(b);
  for (auto _ : state) {
    recurrent_actor_forward_batch(view, buf.scratch, b, buf.obs.data(), buf.h.data(),
                                  buf.action.data(), buf.result.data(),
                                  packed_weights ? &packed : nullptr);
    benchmark::DoNotOptimize(buf.action.data());
  }
  set_counters<S>(state, double(b), double(b));
}

template <typename S>
void BM_Batch(benchmark::State& state) {
  run_batch<S>(state, false);
}

template <typename S>
void BM_BatchPacked(benchmark::State& state) {
  run_batch<S>(state, true);
}

void batch_sizes(benchmark::internal::Benchmark* b) {
  b->Arg(4)->Arg(8)->Arg(16)->Arg(64)->Repetitions(5)->DisplayAggregatesOnly(true);
}

// Twelve independent accumulator chains of Eigen packets (12 + 2 constants fit the 16 SIMD
// registers of x86-64 without spilling) (mul then add, as the kernels do):
// the ceiling of multiply-adds per second on this core with the build's instruction set.
template <typename S>
void BM_PeakMulAdd(benchmark::State& state) {
  using P = Eigen::Array<S, 12 * Eigen::internal::packet_traits<S>::size, 1>;
  P acc = P::Zero(), a = P::Constant(S(0.999999)), c = P::Constant(S(1e-7));
  constexpr int kInner = 256;
  for (auto _ : state) {
    for (int i = 0; i < kInner; ++i) acc = acc * a + c;
    benchmark::DoNotOptimize(acc.data());
  }
  const double per_iteration = double(kInner) * double(P::SizeAtCompileTime);
  state.counters["gmacs"] = benchmark::Counter(double(state.iterations()) * per_iteration * 1e-9,
                                               benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_TEMPLATE(BM_PeakMulAdd, float)->Repetitions(5)->DisplayAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_PeakMulAdd, double)->Repetitions(5)->DisplayAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_EigenGemv, float)->Repetitions(5)->DisplayAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_EigenGemv, double)->Repetitions(5)->DisplayAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_Single, float)->Repetitions(5)->DisplayAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_Single, double)->Repetitions(5)->DisplayAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_Batch, float)->Apply(batch_sizes);
BENCHMARK_TEMPLATE(BM_Batch, double)->Apply(batch_sizes);
BENCHMARK_TEMPLATE(BM_BatchPacked, float)->Apply(batch_sizes);
BENCHMARK_TEMPLATE(BM_BatchPacked, double)->Apply(batch_sizes);

BENCHMARK_MAIN();
