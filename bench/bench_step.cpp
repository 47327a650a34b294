// Per-step cost of phasesync's real-time path (issue 2, "Benchmarks"), float and double, on the
// paper's 17-variant bank built from data/nominal_gait_fukuchi2018.csv:
//   Estimator   ProprioceptiveRobotPhaseEstimator::update (29 candidates, Section VI-B)
//   RuleUpdate  rate_correction (HCA, Eq. 5) + cursor advance (Eq. 2)
//   FrameQuery  query_frame for the current frame and the two previews (Eq. 6)
//   Step        the whole PhaseSynchronizer::step
// Inputs are realistic: the cursor advances at cadence 1.1 and the encoders are the reference at
// the cursor plus a small, varying phase offset (a precomputed ring of inputs, so producing them
// costs nothing in the timed loop).
//
// Two kinds of figures:
//  * BM_<part>: Google Benchmark's mean time per call over batches, repeated kRepetitions times;
//    the aggregates report the median and the max over the repetitions (a "max" statistic);
//  * BM_<part>Latency: every single call timed with steady_clock; counters p50_ns, p99_ns,
//    max_ns (worst single call seen) and clock_ns (the cost of one steady_clock::now(), which is
//    included in every single-call sample).
// sizeof figures go to the context header (console and JSON "context").
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "phasesync/motion_family.hpp"
#include "phasesync/nominal_gait.hpp"
#include "phasesync/phasesync.hpp"

#ifndef PHASESYNC_DATA_DIR
#define PHASESYNC_DATA_DIR "data"
#endif

namespace {

using namespace phasesync;

constexpr int kRepetitions = 10;
constexpr int kRingSize = 1024;  // distinct inputs, cycled through
constexpr double kCadence = 1.1;
constexpr int kVariant = 9;  // the paper's reported triple; any variant costs the same

std::string g_gait_csv = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";

template <typename S>
const PaperMotionBank<S>& paper_bank() {
  static const std::unique_ptr<PaperMotionBank<S>> bank = [] {
    auto b = std::make_unique<PaperMotionBank<S>>();
    SourceGait<S> source;
    std::string error;
    if (!load_nominal_gait_csv(g_gait_csv, source, &error)) {
      std::fprintf(stderr, "bench: %s\n", error.c_str());
      std::exit(1);
    }
    if (const Validation v = build_paper_motion_bank(ExoskeletonModel<S>{}, source, *b); !v) {
      std::fprintf(stderr, "bench: motion bank: %s\n", v.message);
      std::exit(1);
    }
    return b;
  }();
  return *bank;
}

// A ring of synchronizer inputs along a walk at kCadence: human phase slightly ahead of the
// cursor, encoders from the reference a small (+-0.03 cycle) varying offset behind.
template <typename S>
struct InputRing {
  std::vector<SynchronizerInput<S>> inputs;
  std::vector<PhaseCursor<S>> cursors;  // the cursor the encoders were generated around

  InputRing() {
    const MotionBankView<S> view = paper_bank<S>().view();
    const int n = view.frames_per_cycle();
    const S dt = S(1) / S(paper::kControlRateHz);
    const S advance = cursor_advance_frames(view.frame_rate_hz(), dt, S(kCadence), S(0));
    PhaseCursor<S> cursor;
    for (int k = 0; k < kRingSize; ++k) {
      SynchronizerInput<S> in;
      const S offset = S(-0.02) + S(0.03) * S(std::sin(0.05 * k));
      in.variant = kVariant;
      in.cadence_scale = S(kCadence);
      in.dt_s = dt;
      in.human_phase_cycles = cursor.phase_cycles(n) + S(0.01);
      interpolate_joints(view, kVariant, cursor.frame + offset * S(n), S(kCadence),
                         in.joint_position_rad, in.joint_velocity_radps);
      inputs.push_back(in);
      cursors.push_back(cursor);
      cursor.advance(advance, n);
    }
  }
};

template <typename S>
const InputRing<S>& ring() {
  static const InputRing<S> r;
  return r;
}

// ---- The four parts, each as "set up state, then call(i) once per control step" ----------------

template <typename S>
struct EstimatorPart {
  MotionBankView<S> view = paper_bank<S>().view();
  ProprioceptiveRobotPhaseEstimator<S> estimator;
  RobotPhaseEstimatorInput<S> in;
  RobotPhaseEstimatorOutput<S> out;
  void call(int i) noexcept {
    const SynchronizerInput<S>& s = ring<S>().inputs[std::size_t(i)];
    in.variant = s.variant;
    in.delivered_cursor = ring<S>().cursors[std::size_t(i)];
    in.playback_scale = s.cadence_scale;
    in.joint_position_rad = s.joint_position_rad;
    in.joint_velocity_radps = s.joint_velocity_radps;
    estimator.update(view, in, out);
    benchmark::DoNotOptimize(out);
  }
};

template <typename S>
struct RuleUpdatePart {
  RateRuleConfig<S> config;
  PhaseCursor<S> cursor;
  S frame_rate = S(paper::kFrameRateHz);
  void call(int i) noexcept {
    const SynchronizerInput<S>& s = ring<S>().inputs[std::size_t(i)];
    const int n = paper::kFramesPerCycle;
    const S e_h = circular_difference_cycles(s.human_phase_cycles, cursor.phase_cycles(n));
    const S e_r = S(-0.02) + S(0.001) * S(i & 31);
    const S delta = rate_correction(config, RateRule::HumanClockAnchored, e_h, e_r);
    cursor.advance(cursor_advance_frames(frame_rate, s.dt_s, s.cadence_scale, delta), n);
    benchmark::DoNotOptimize(cursor);
  }
};

template <typename S>
struct FrameQueryPart {
  MotionBankView<S> view = paper_bank<S>().view();
  std::array<ReferenceFrame<S>, 3> frames;
  void call(int i) noexcept {
    const int n = view.frames_per_cycle();
    const PhaseCursor<S>& c = ring<S>().cursors[std::size_t(i)];
    const S playback = S(kCadence) * S(1.03);
    const S advance = cursor_advance_frames(view.frame_rate_hz(), S(1) / S(60), playback, S(0));
    query_frame(view, kVariant, c, playback, frames[0]);
    query_frame(view, kVariant, c.advanced(S(2) * advance, n), playback, frames[1]);
    query_frame(view, kVariant, c.advanced(S(5) * advance, n), playback, frames[2]);
    benchmark::DoNotOptimize(frames);
  }
};

template <typename S>
struct StepPart {
  PhaseSynchronizer<S> sync;
  SynchronizerOutput<S> out;
  StepPart() { sync.init(paper_bank<S>().view(), SynchronizerConfig<S>{}); }
  void call(int i) noexcept {
    sync.step(ring<S>().inputs[std::size_t(i)], out);
    benchmark::DoNotOptimize(out);
  }
};

template <typename Part>
void BM_Throughput(benchmark::State& state) {
  auto part = std::make_unique<Part>();
  int i = 0;
  for (auto _ : state) {
    part->call(i);
    i = (i + 1) & (kRingSize - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

// Times every call on its own. Samples are kept in a preallocated vector; the percentiles are
// computed after the loop.
template <typename Part>
void BM_Latency(benchmark::State& state) {
  using clock = std::chrono::steady_clock;
  auto part = std::make_unique<Part>();
  std::vector<double> samples;
  samples.reserve(1 << 20);
  int i = 0;
  for (auto _ : state) {
    const auto t0 = clock::now();
    part->call(i);
    const auto t1 = clock::now();
    if (samples.size() < samples.capacity()) {
      samples.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
    i = (i + 1) & (kRingSize - 1);
  }
  // Cost of one clock read (the difference of two back-to-back reads), to read the figures by.
  std::vector<double> clock_cost(4096);
  for (double& c : clock_cost) {
    const auto t0 = clock::now();
    const auto t1 = clock::now();
    c = std::chrono::duration<double, std::nano>(t1 - t0).count();
  }
  auto percentile = [](std::vector<double>& v, double p) {
    if (v.empty()) return 0.0;
    const auto k = static_cast<std::size_t>(p * double(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return v[k];
  };
  state.counters["samples"] = double(samples.size());
  state.counters["p50_ns"] = percentile(samples, 0.50);
  state.counters["p99_ns"] = percentile(samples, 0.99);
  state.counters["p999_ns"] = percentile(samples, 0.999);
  state.counters["max_ns"] =
      samples.empty() ? 0.0 : *std::max_element(samples.begin(), samples.end());
  state.counters["clock_ns"] = percentile(clock_cost, 0.50);
}

double max_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

#define PHASESYNC_BENCH(Part, S)             \
  BENCHMARK_TEMPLATE(BM_Throughput, Part<S>) \
      ->Name("BM_" #Part "<" #S ">")         \
      ->Repetitions(kRepetitions)            \
      ->ComputeStatistics("max", max_of)     \
      ->DisplayAggregatesOnly(true);         \
  BENCHMARK_TEMPLATE(BM_Latency, Part<S>)->Name("BM_" #Part "Latency<" #S ">")

PHASESYNC_BENCH(EstimatorPart, double);
PHASESYNC_BENCH(EstimatorPart, float);
PHASESYNC_BENCH(RuleUpdatePart, double);
PHASESYNC_BENCH(RuleUpdatePart, float);
PHASESYNC_BENCH(FrameQueryPart, double);
PHASESYNC_BENCH(FrameQueryPart, float);
PHASESYNC_BENCH(StepPart, double);
PHASESYNC_BENCH(StepPart, float);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--gait-csv=", 0) == 0) {
      g_gait_csv = a.substr(11);
    } else {
      std::fprintf(stderr,
                   "bench_step: unknown option %s (known: --gait-csv=PATH and the "
                   "--benchmark_* options)\n",
                   a.c_str());
      return 1;
    }
  }
  benchmark::AddCustomContext("sizeof(PhaseSynchronizer<double>)",
                              std::to_string(sizeof(PhaseSynchronizer<double>)));
  benchmark::AddCustomContext("sizeof(PhaseSynchronizer<float>)",
                              std::to_string(sizeof(PhaseSynchronizer<float>)));
  benchmark::AddCustomContext("sizeof(PaperMotionBank<double>)",
                              std::to_string(sizeof(PaperMotionBank<double>)));
  benchmark::AddCustomContext("sizeof(PaperMotionBank<float>)",
                              std::to_string(sizeof(PaperMotionBank<float>)));
  benchmark::AddCustomContext("sizeof(SynchronizerOutput<double>)",
                              std::to_string(sizeof(SynchronizerOutput<double>)));
  benchmark::AddCustomContext("sizeof(SynchronizerOutput<float>)",
                              std::to_string(sizeof(SynchronizerOutput<float>)));
  // Build both banks and input rings before anything is timed.
  ring<double>();
  ring<float>();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
