// Per-sample cost of JointAngleReconstructor::step (Section IV; docs/reconstruction.md), float and
// double, on a model of the shipped architecture (default: tests/data/test_reconstructor.
// safetensors, random weights; the work per call does not depend on the weight values; pass
// --model=PATH for another file of the same architecture).
//
//   BM_ReconstructorStep<S>         mean time per step() over a batch, 10 repetitions (median, max)
//   BM_ReconstructorStepLatency<S>  every step() timed on its own: p50_ns, p99_ns, max_ns
//
// The input is a precomputed ring of 1024 gait-like IMU samples, and the window is full before
// timing starts, so every timed call runs the whole network (valid output).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "phasesync/io/joint_angle_reconstructor.hpp"

#ifndef PHASESYNC_RECONSTRUCTOR_MODEL
#define PHASESYNC_RECONSTRUCTOR_MODEL "tests/data/test_reconstructor.safetensors"
#endif

namespace {

using namespace phasesync;

constexpr int kRepetitions = 10;
constexpr int kRing = 1024;
std::string g_model = PHASESYNC_RECONSTRUCTOR_MODEL;

template <typename S>
struct Fixture {
  JointAngleReconstructor<S> model;
  std::vector<ReconstructorInput<S>> ring;
  ReconstructorOutput<S> out;
  int next = 0;

  Fixture() {
    std::string error;
    if (!model.load(g_model, &error)) {
      std::fprintf(stderr, "bench_reconstructor: %s\n", error.c_str());
      std::exit(1);
    }
    ring.resize(kRing);
    for (int k = 0; k < kRing; ++k) {
      const double phase = 2.0 * M_PI * 0.9 * double(k) / 19.75;
      for (int c = 0; c < ReconstructorDims::channels; ++c) {
        const double amp = c % 9 < 3 ? 3.0 : (c % 9 < 6 ? 2.0 : 0.4);
        ring[std::size_t(k)].imu[c] = S(amp * std::sin(phase + 0.37 * c));
      }
    }
    for (int k = 0; k < ReconstructorDims::window; ++k) call();
    if (!out.valid) std::exit(1);
  }
  void call() noexcept {
    model.step(ring[std::size_t(next)], out);
    next = (next + 1) & (kRing - 1);
    benchmark::DoNotOptimize(out);
  }
};

template <typename S>
void BM_ReconstructorStep(benchmark::State& state) {
  auto f = std::make_unique<Fixture<S>>();
  for (auto _ : state) f->call();
  state.SetItemsProcessed(state.iterations());
}

template <typename S>
void BM_ReconstructorStepLatency(benchmark::State& state) {
  using clock = std::chrono::steady_clock;
  auto f = std::make_unique<Fixture<S>>();
  std::vector<double> ns;
  ns.reserve(1 << 18);
  for (auto _ : state) {
    const auto begin = clock::now();
    f->call();
    const auto end = clock::now();
    if (ns.size() < ns.capacity()) {
      ns.push_back(std::chrono::duration<double, std::nano>(end - begin).count());
    }
  }
  if (ns.empty()) return;
  std::sort(ns.begin(), ns.end());
  const auto at = [&](double q) { return ns[std::size_t(q * double(ns.size() - 1))]; };
  state.counters["p50_ns"] = at(0.5);
  state.counters["p99_ns"] = at(0.99);
  state.counters["max_ns"] = ns.back();
}

double slowest(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

BENCHMARK_TEMPLATE(BM_ReconstructorStep, float)
    ->Name("BM_ReconstructorStep<float>")
    ->Repetitions(kRepetitions)
    ->ComputeStatistics("max", slowest)
    ->DisplayAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_ReconstructorStep, double)
    ->Name("BM_ReconstructorStep<double>")
    ->Repetitions(kRepetitions)
    ->ComputeStatistics("max", slowest)
    ->DisplayAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_ReconstructorStepLatency, float)->Name("BM_ReconstructorStepLatency<float>");
BENCHMARK_TEMPLATE(BM_ReconstructorStepLatency, double)
    ->Name("BM_ReconstructorStepLatency<double>");

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--model=", 0) != 0) {
      std::fprintf(stderr, "bench_reconstructor: unknown option %s (known: --model=PATH)\n",
                   a.c_str());
      return 1;
    }
    g_model = a.substr(8);
  }
  benchmark::AddCustomContext("model", g_model);
  benchmark::AddCustomContext("sizeof(JointAngleReconstructor<float>)",
                              std::to_string(sizeof(JointAngleReconstructor<float>)));
  benchmark::AddCustomContext("sizeof(ReconstructorWeights<float>)",
                              std::to_string(sizeof(ReconstructorWeights<float>)));
  benchmark::AddCustomContext("sizeof(ReconstructorWeights<double>)",
                              std::to_string(sizeof(ReconstructorWeights<double>)));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
