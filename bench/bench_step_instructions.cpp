// Callgrind driver for the synchronizer step: runs the optimized
// PhaseSynchronizer<S>::step and the pre-optimisation reference on the same input ring as
// bench_step, each in its own non-inlined function, so that
//   valgrind --tool=callgrind build/bench/bench_step_instructions 4096
//   callgrind_annotate --inclusive=yes callgrind.out.<pid> | grep run_steps
// gives instructions per step (inclusive count / steps) that do not depend on the machine's load.
// The last outputs of the two paths are compared (see same()); the program fails if they differ,
// so the counts are of two computations of the same thing.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "pre_issue17_reference.hpp"
#include "step_inputs.hpp"

namespace {

using namespace phasesync;
using namespace phasesync_bench;

template <typename Sync, typename S>
__attribute__((noinline)) void run_steps(Sync& sync, int steps, SynchronizerOutput<S>* outs) {
  for (int k = 0; k < steps; ++k) {
    sync.step(ring<S>().inputs[std::size_t(k & (kRingSize - 1))], outs[k & 1]);
  }
}

template <typename S>
__attribute__((noinline)) void run_steps_new(int steps, SynchronizerOutput<S>* outs) {
  static PhaseSynchronizer<S> sync;
  sync.init(paper_bank<S>().view(), SynchronizerConfig<S>{});
  run_steps(sync, steps, outs);
}

template <typename S>
__attribute__((noinline)) void run_steps_pre_issue17(int steps, SynchronizerOutput<S>* outs) {
  static pre_issue17::PhaseSynchronizer<S> sync;
  sync.init(paper_bank<S>().view(), SynchronizerConfig<S>{});
  run_steps(sync, steps, outs);
}

// A spot check of the last outputs (tests/test_step_equivalence.cpp compares every field): the
// state and the joints bit-identical, an orientation within the tolerance of the one-division
// nlerp (1e-12 in double, 4 float epsilons in float).
template <typename S>
bool same(const SynchronizerOutput<S>& a, const SynchronizerOutput<S>& b) {
  const double tolerance =
      sizeof(S) == sizeof(double) ? 1e-12 : 4.0 * double(std::numeric_limits<float>::epsilon());
  const auto orientation_difference =
      (a.current.bodies[6].orientation.coeffs() - b.current.bodies[6].orientation.coeffs())
          .cwiseAbs()
          .maxCoeff();
  return a.current.joint_position_rad == b.current.joint_position_rad &&
         a.previews[1].joint_velocity_radps == b.previews[1].joint_velocity_radps &&
         double(orientation_difference) <= tolerance &&
         a.next_cursor.frame == b.next_cursor.frame && a.estimator_cost == b.estimator_cost &&
         a.filtered_robot_error_cycles == b.filtered_robot_error_cycles;
}

template <typename S>
bool run(int steps) {
  static SynchronizerOutput<S> a[2], b[2];
  run_steps_new<S>(steps, a);
  run_steps_pre_issue17<S>(steps, b);
  return same(a[0], b[0]) && same(a[1], b[1]);
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 4096;
  ring<double>();
  ring<float>();
  const bool ok = run<double>(steps) && run<float>(steps);
  std::printf("%d steps each, new and pre-issue-17, double and float: outputs %s\n", steps,
              ok ? "identical" : "DIFFER");
  return ok ? 0 : 1;
}
