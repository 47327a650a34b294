// Real-time factor of full closed-loop rollouts (synchronizer + observation + policy + Bullet):
// the reference feed-through policy and a recurrent actor of the paper's size (70-D -> GRU 256 ->
// ELU 512-256-128 -> 6, random weights: the cost does not depend on the values), 2 s warm-up +
// 20 s evaluation, harness mode, one thread. The actor runs one rollout at a time (run_rollout) and
// in lockstep batches (batched_rollouts.hpp) in double and in float. Two more rows
// separate the actor's arithmetic from what its actions do to the physics: random weights make
// actions that drive the harnessed robot into more contacts, and Bullet's contact solver then costs
// more than the actor (docs/results.md):
//   compute: the same float batch, computed every step, with its actions replaced by the
//            feed-through's, so the physics is the feed-through's and the difference is the
//            actor's cost alone;
//   shipped: the shipped WFC policy (trained, the same sizes) in a float batch.
// Prints wall and CPU seconds and the real-time factor (simulated seconds per CPU second).
// Usage: phasesync_sim_bench_rollout [rollouts=8] [batch=8] [only]
//   only: all (default), feed, single, double, float, compute or shipped: one row, for a profiler.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/control/batch_policy.hpp"
#include "phasesync_sim/rollout/batched_rollouts.hpp"
#include "phasesync_sim/rollout/rollout.hpp"

namespace {

using phasesync::MatrixX;
using phasesync::VectorX;

phasesync::RecurrentActor<double> paper_size_actor() {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 0.05);
  auto mat = [&](int r, int c) {
    MatrixX<double> m(r, c);
    for (int i = 0; i < m.size(); ++i) m.data()[i] = n(rng);
    return m;
  };
  auto vec = [&](int r) {
    VectorX<double> v(r);
    for (int i = 0; i < r; ++i) v[i] = n(rng);
    return v;
  };
  const int obs = phasesync::paper::kActorObservationDim, h = phasesync::paper::kGruHiddenSize;
  phasesync::RecurrentActorWeights<double> w;
  w.weight_ih = mat(3 * h, obs);
  w.weight_hh = mat(3 * h, h);
  w.bias_ih = vec(3 * h);
  w.bias_hh = vec(3 * h);
  int in = h;
  for (int width : {512, 256, 128, phasesync::paper::kNumActions}) {
    w.layer_weights.push_back(mat(width, in));
    w.layer_biases.push_back(vec(width));
    in = width;
  }
  phasesync::RecurrentActor<double> actor;
  std::string error;
  if (!actor.load_weights(std::move(w), &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    std::exit(1);
  }
  return actor;
}

phasesync_sim::RolloutConfig bench_config(int i) {
  phasesync_sim::RolloutConfig c;
  c.synchronizer.rate.rule = phasesync::RateRule::HumanClockAnchored;
  c.sim.harness.enabled = true;
  c.record = false;
  c.start_phase_cycles = 0.1 * i;
  return c;
}

// Times `body` (which runs `rollouts` rollouts of bench_config) and prints the real-time factors.
template <typename Body>
void timed(const char* name, int rollouts, Body body) {
  const phasesync_sim::RolloutConfig c = bench_config(0);
  const auto w0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  body();
  const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  const double simulated = rollouts * (c.warmup_s + c.duration_s);
  std::printf(
      "%-40s %2d rollouts x %.0f s: wall %.2f s, CPU %.2f s, real-time factor %.1f (CPU), "
      "%.1f (wall)\n",
      name, rollouts, c.warmup_s + c.duration_s, wall, cpu, simulated / cpu, simulated / wall);
}

void run(const char* name, phasesync_sim::Policy& policy,
         const phasesync::MotionBankView<double>& bank, int rollouts) {
  timed(name, rollouts, [&] {
    for (int i = 0; i < rollouts; ++i) phasesync_sim::run_rollout(bank, policy, bench_config(i));
  });
}

void run_batched(const char* name, phasesync_sim::BatchPolicy& policy,
                 const phasesync::MotionBankView<double>& bank, int rollouts) {
  std::vector<phasesync_sim::RolloutConfig> configs;
  for (int i = 0; i < rollouts; ++i) configs.push_back(bench_config(i));
  timed(name, rollouts, [&] {
    std::size_t next = 0;
    phasesync_sim::run_batched_rollouts(
        bank, policy,
        [&](std::size_t& id) -> const phasesync_sim::RolloutConfig* {
          id = next;
          return next < configs.size() ? &configs[next++] : nullptr;
        },
        [](std::size_t, phasesync_sim::RolloutResult&&) {});
  });
}

// A batch policy that runs `inner` and then applies the feed-through's action instead of its
// own: the actor's cost, the feed-through's physics.
class FeedThroughPhysicsBatch final : public phasesync_sim::BatchPolicy {
 public:
  explicit FeedThroughPhysicsBatch(std::unique_ptr<phasesync_sim::BatchPolicy> inner)
      : inner_(std::move(inner)) {}
  int capacity() const override { return inner_->capacity(); }
  double action_clip() const override { return feed_.action_clip(); }  // the feed-through's bound
  void reset(int slot) override { inner_->reset(slot); }
  void act(const int* slots, int count, const phasesync_sim::ObservationBatch& obs,
           phasesync_sim::ActionBatch& actions, bool* ok) override {
    inner_->act(slots, count, obs, actions, ok);
    for (int j = 0; j < count; ++j) {
      phasesync_sim::JointVector a;
      ok[j] = feed_.act(obs.col(j), a);
      actions.col(j) = a;
    }
  }

 private:
  std::unique_ptr<phasesync_sim::BatchPolicy> inner_;
  phasesync_sim::FeedThroughPolicy feed_;
};

}  // namespace

int main(int argc, char** argv) {
  const int rollouts = argc > 1 ? std::atoi(argv[1]) : 8;
  const int batch = argc > 2 ? std::atoi(argv[2]) : 8;
  const std::string only = argc > 3 ? argv[3] : "all";
  const bool known = only == "all" || only == "feed" || only == "single" || only == "double" ||
                     only == "float" || only == "compute" || only == "shipped";
  if (rollouts < 1 || batch < 1 || !known) {
    std::fprintf(stderr,
                 "usage: phasesync_sim_bench_rollout [rollouts >= 1] [batch >= 1] "
                 "[all|feed|single|double|float|compute|shipped]\n");
    return 2;
  }
  auto wanted = [&](const char* row) { return only == "all" || only == row; };
  const auto bank = phasesync_sim::build_paper_bank();
  phasesync_sim::FeedThroughPolicy feed;
  if (wanted("feed")) run("feed-through", feed, bank->view(), rollouts);
  using phasesync_sim::ActorPrecision;
  phasesync_sim::ActorPolicy gru(paper_size_actor(), "paper-size GRU actor");
  if (wanted("single")) run("GRU 256 + 512-256-128 actor, one by one", gru, bank->view(), rollouts);
  for (const ActorPrecision precision : {ActorPrecision::Double, ActorPrecision::Float}) {
    if (!wanted(phasesync_sim::to_string(precision))) continue;
    phasesync_sim::ActorPolicy actor(paper_size_actor(), "paper-size GRU actor", precision);
    const std::string name = std::string("same, lockstep batch ") + std::to_string(batch) + ", " +
                             phasesync_sim::to_string(precision);
    run_batched(name.c_str(), *actor.make_batch(batch), bank->view(), rollouts);
  }
  const std::string batch_text = std::to_string(batch);
  if (wanted("compute")) {
    phasesync_sim::ActorPolicy actor(paper_size_actor(), "paper-size GRU actor",
                                     ActorPrecision::Float);
    FeedThroughPhysicsBatch compute_only(actor.make_batch(batch));
    run_batched(("same, batch " + batch_text + ", float, feed-through's a applied").c_str(),
                compute_only, bank->view(), rollouts);
  }
  if (wanted("shipped")) {
    phasesync_sim::ActorPolicy shipped(phasesync_sim::shipped_policy_path(), ActorPrecision::Float);
    run_batched(("shipped WFC policy, batch " + batch_text + ", float").c_str(),
                *shipped.make_batch(batch), bank->view(), rollouts);
  }
  return 0;
}
