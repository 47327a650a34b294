// Per-step cost of phasesync's real-time path, float and double, on the
// paper's 17-variant bank built from data/nominal_gait_fukuchi2018.csv:
//   Estimator   ProprioceptiveRobotPhaseEstimator::update (29 candidates, Section VI-B)
//   EstimatorAllCandidates  the same with none of the 29 pruned (its worst case)
//   RuleUpdate  rate_correction (HCA, Eq. 5) + cursor advance (Eq. 2)
//   FrameQuery  query_frame for the current frame, query_preview for the two previews (Eq. 6)
//   FrameQueryWhole  query_frame for all three: the previews as whole frames, as before
//   Step        the whole PhaseSynchronizer::step
//   StepPreIssue17  the same step before its optimisation (docs/history/step-optimisation.md)
//   (tests/support/pre_issue17_reference.hpp),
//               in the same run, so old/new is a ratio measured on the same machine state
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
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "pre_issue17_reference.hpp"
#include "step_inputs.hpp"

namespace {

using namespace phasesync;
using namespace phasesync_bench;

constexpr int kRepetitions = 10;
// ---- The four parts, each as "set up state, then call(i) once per control step" ----------------

template <typename S>
struct EstimatorPart {
  MotionBankView<S> view = paper_bank<S>().view();
  ProprioceptiveRobotPhaseEstimator<S> estimator;
  RobotPhaseEstimatorInput<S> in;
  RobotPhaseEstimatorOutput<S> out;
  S velocity_factor = S(1);  // of the encoder velocities
  void call(int i) noexcept {
    const SynchronizerInput<S>& s = ring<S>().inputs[std::size_t(i)];
    in.variant = s.variant;
    in.delivered_cursor = ring<S>().cursors[std::size_t(i)];
    in.playback_scale = s.cadence_scale;
    in.joint_position_rad = s.joint_position_rad;
    in.joint_velocity_radps = velocity_factor * s.joint_velocity_radps;
    estimator.update(view, in, out);
    benchmark::DoNotOptimize(out);
  }
};

// The estimator's worst case (for its pruning): the same walk with the encoder velocities 100x
// the reference's. Every candidate's position terms are then far below its velocity terms, so
// none is pruned and all 29 costs are computed.
template <typename S>
struct EstimatorAllCandidatesPart : EstimatorPart<S> {
  EstimatorAllCandidatesPart() { this->velocity_factor = S(100); }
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

// The step's frame work at ring cursor i: the current frame and previews at +2 and +5 steps, the
// previews as joint states (PreviewFrame) or, with Whole, as whole frames.
template <typename S, typename Preview>
struct FrameQueries {
  MotionBankView<S> view = paper_bank<S>().view();
  ReferenceFrame<S> current;
  std::array<Preview, 2> previews;
  void call(int i) noexcept {
    const int n = view.frames_per_cycle();
    const PhaseCursor<S>& c = ring<S>().cursors[std::size_t(i)];
    const S playback = S(kCadence) * S(1.03);
    const S advance = cursor_advance_frames(view.frame_rate_hz(), S(1) / S(60), playback, S(0));
    query_frame(view, kVariant, c, playback, current);
    query(c.advanced(S(2) * advance, n), playback, previews[0]);
    query(c.advanced(S(5) * advance, n), playback, previews[1]);
    benchmark::DoNotOptimize(current);
    benchmark::DoNotOptimize(previews);
  }
  void query(const PhaseCursor<S>& c, S playback, PreviewFrame<S>& p) noexcept {
    query_preview(view, kVariant, c, playback, p);
  }
  void query(const PhaseCursor<S>& c, S playback, ReferenceFrame<S>& p) noexcept {
    query_frame(view, kVariant, c, playback, p);
  }
};
template <typename S>
using FrameQueryPart = FrameQueries<S, PreviewFrame<S>>;
template <typename S>
using FrameQueryWholePart = FrameQueries<S, ReferenceFrame<S>>;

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

// The same step before its optimisation (tests/support/pre_issue17_reference.hpp), run in the
// same process on the same inputs, so that old/new is a ratio from one run.
template <typename S>
struct StepPreIssue17Part {
  pre_issue17::PhaseSynchronizer<S> sync;
  SynchronizerOutput<S> out;
  StepPreIssue17Part() { sync.init(paper_bank<S>().view(), SynchronizerConfig<S>{}); }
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

// ---- The physical floor of one step -----------------------------------------
//
// Floating-point operations of one PhaseSynchronizer::step, counted from the code (one per add,
// subtract, multiply, divide or square root of a scalar; comparisons, floor and conversions not
// counted), with the paper's defaults (29 candidates, two previews, nlerp, HCA):
//   estimator, per candidate: offset (k - centre) * spacing * N + frame 4, weight 2,
//     q_ref 6 x 3, qd_ref 6 x 4, cost 6 x 7 (2 differences, 2 squares, 2 weights, 1 add) + 5 for
//     the sum = 95;
//   frame query, per frame: weights and stride offset 6, phase 2, joints 6 x 3 + 6 x 4 = 42,
//     per body position 3 x 3 + 1, velocities 2 x 3 x 4, nlerp 32 (dot 7, lerp 4 x 3, norm 7,
//     sqrt 1, one division 1 / |q|, 4 products) = 66 x 7 bodies, torso nlerp 32: 544;
//   preview (joint states only), per preview: weights 2, phase 2, joints 42: 46;
//   the rest (EMA, Eq. 3 wrap, Eq. 5, Eq. 2 and four cursor advances): about 40.
// The estimator's count is that of all 29 costs, its worst case: with the pruning
// it computes every candidate's position terms, but on this ring the velocity terms of
// 1.5 candidates a step (BM_EstimatorAllCandidates times the worst case).
constexpr long kEstimatorFlopsPerCandidate = 4 + 2 + 6 * 3 + 6 * 4 + 6 * 7 + 5;
constexpr long kFrameFlops = 6 + 2 + 42 + 7 * (3 * 3 + 1 + 2 * 3 * 4 + 32) + 32;
constexpr long kPreviewFlops = 2 + 2 + 42;
constexpr long kStepFlops = paper::kEstimatorCandidates * kEstimatorFlopsPerCandidate +
                            kFrameFlops + kNumPreviews * kPreviewFlops + 40;

// Bytes one step must move at least, each counted once: the joint rows of the frames the 29
// candidates touch (+-0.22 cycle = 27.3 frames, so 29 rows of 12 scalars), the two whole frames
// of the current frame's query, the two joint rows of each preview, the input, the
// synchronizer's state and the output it writes.
template <typename S>
constexpr long step_bytes() {
  return 29L * 12 * long(sizeof(S)) + 2L * long(sizeof(MotionFrame<S>)) +
         2L * kNumPreviews * 12 * long(sizeof(S)) + long(sizeof(SynchronizerInput<S>)) +
         long(sizeof(PhaseSynchronizer<S>)) + long(sizeof(SynchronizerOutput<S>));
}

// The clock the core runs at while the benchmark runs (turbo included): a chain of dependent
// integer additions retires one per cycle whatever else shares the core, so additions per second
// of this thread's CPU time is the frequency. Best of five, in GHz; 0 where not x86-64.
double core_clock_ghz() {
#if defined(__x86_64__)
  double best = 0.0;
  for (int rep = 0; rep < 5; ++rep) {
    timespec t0{}, t1{};
    std::uint64_t x = 0;
    constexpr long kAdds = 100'000'000;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
    for (long i = 0; i < kAdds; i += 8) {
      asm volatile(
          "add $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\t"
          "add $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0"
          : "+r"(x));
    }
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
    const double s = double(t1.tv_sec - t0.tv_sec) + 1e-9 * double(t1.tv_nsec - t0.tv_nsec);
    if (s > 0 && double(kAdds) / s * 1e-9 > best) best = double(kAdds) / s * 1e-9;
    benchmark::DoNotOptimize(x);
  }
  return best;
#else
  return 0.0;
#endif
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
PHASESYNC_BENCH(EstimatorAllCandidatesPart, double);
PHASESYNC_BENCH(EstimatorAllCandidatesPart, float);
PHASESYNC_BENCH(RuleUpdatePart, double);
PHASESYNC_BENCH(RuleUpdatePart, float);
PHASESYNC_BENCH(FrameQueryPart, double);
PHASESYNC_BENCH(FrameQueryPart, float);
PHASESYNC_BENCH(FrameQueryWholePart, double);
PHASESYNC_BENCH(FrameQueryWholePart, float);
PHASESYNC_BENCH(StepPart, double);
PHASESYNC_BENCH(StepPart, float);
PHASESYNC_BENCH(StepPreIssue17Part, double);
PHASESYNC_BENCH(StepPreIssue17Part, float);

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
  benchmark::AddCustomContext("flops_per_step", std::to_string(kStepFlops));
  benchmark::AddCustomContext("bytes_per_step<double>", std::to_string(step_bytes<double>()));
  benchmark::AddCustomContext("bytes_per_step<float>", std::to_string(step_bytes<float>()));
  benchmark::AddCustomContext("core_clock_ghz", std::to_string(core_clock_ghz()));
  // Build both banks and input rings before anything is timed.
  ring<double>();
  ring<float>();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
