#include "on_policy_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>

#include "../export/policy_export.hpp"
#include "../modules/gru_sequence.hpp"
#include "../modules/mlp.hpp"

namespace phasesync_train {

namespace fs = std::filesystem;
using phasesync_sim::WalkEnv;

namespace {

// CPU time of the process, all threads (on a shared machine the wall time of a phase says more
// about the other jobs than about the trainer).
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// ------------------------------------------------------------------------------------------------
// Conversions between the environment's Eigen matrices (column-major, double) and tensors.

// Each conversion reads the Eigen buffer in place (from_blob) and writes the float tensor in one
// pass: converting first and making the transpose contiguous afterwards copied twice.
torch::Tensor to_tensor(const Eigen::MatrixXd& m) {
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat32);
  t.copy_(
      torch::from_blob(const_cast<double*>(m.data()), {m.cols(), m.rows()}, torch::kFloat64).t());
  return t;
}
torch::Tensor to_tensor(const Eigen::VectorXd& v) {
  return torch::from_blob(const_cast<double*>(v.data()), {v.size()}, torch::kFloat64)
      .to(torch::kFloat32);
}
torch::Tensor to_tensor(const Eigen::VectorXi& v) {
  return torch::from_blob(const_cast<int*>(v.data()), {v.size()}, torch::kInt32)
      .to(torch::kFloat32);
}
// Writes t [N, K] into m (resized to N x K): the tensor is read through a column-major view of
// m's own buffer, so the float-to-double conversion and the transpose are one copy.
void to_eigen(const torch::Tensor& t, Eigen::MatrixXd& m) {
  m.resize(t.size(0), t.size(1));
  torch::from_blob(m.data(), {m.cols(), m.rows()}, torch::kFloat64).t().copy_(t);
}

void print_iteration(const OnPolicyRunner& trainer, const Options& o, const IterationLog& l,
                     bool bc, double std_mean) {
  std::cout << std::fixed << std::setprecision(4) << "it " << trainer.state().iteration
            << (bc ? " [bc]" : "") << " rew " << l.mean_reward << " eplen " << std::setprecision(1)
            << l.episode_length << " fall " << std::setprecision(2) << l.fall_rate << " pl "
            << std::setprecision(4) << l.losses.policy_loss << " vl " << l.losses.value_loss
            << " bc " << l.losses.bc_loss << " std " << std_mean << " prog " << trainer.progress()
            << " " << std::setprecision(0) << double(o.steps) * o.envs / (l.collect_s + l.learn_s)
            << " steps/s (rollout " << std::setprecision(2) << l.collect_s - l.gae_s << " s (env "
            << l.env_s << " s) + GAE " << l.gae_s << " s + update " << l.learn_s << " s; CPU "
            << l.rollout_cpu_s << " s (env " << l.env_cpu_s << " s) + " << l.learn_cpu_s << " s)";
  if (trainer.state().iteration > 0 && l.comm_bytes > 0) {
    std::cout << " comm " << std::setprecision(3) << l.comm_bytes / 1e6 << " MB in " << l.comm_s
              << " s";
  }
  std::cout << "\n" << std::defaultfloat << std::flush;
}

}  // namespace

ActorCritic make_actor_critic(const Options& o) {
  return ActorCritic(WalkEnv::kActorObsDim, WalkEnv::kCriticObsDim, WalkEnv::kActionDim, o.hidden,
                     o.mlp, o.init_std);
}

OnPolicyRunner::OnPolicyRunner(const Options& o, const phasesync_sim::WalkEnvConfig& env_cfg,
                               ProcessGroup& group)
    : opt_(o),
      group_(group),
      env_(env_cfg),
      net_(make_actor_critic(o)),
      adam_(net_->parameters(), torch::optim::AdamOptions(o.lr)),
      ppo_(o, net_, adam_, group) {
  state_.lr = o.lr;
  const int n = env_.num_envs();
  h_actor_ = torch::zeros({1, n, o.hidden});
  h_critic_ = torch::zeros({1, n, o.hidden});
}

void OnPolicyRunner::start() {
  env_.set_curriculum_progress(progress());
  env_.reset_all();
  h_actor_.zero_();
  h_critic_.zero_();
}

void OnPolicyRunner::broadcast_from_rank0() {
  if (!group_.distributed()) return;
  torch::NoGradGuard ng;
  for (torch::Tensor t : net_->parameters()) group_.broadcast(t);
  for (torch::Tensor t : net_->buffers()) group_.broadcast(t);
}

void OnPolicyRunner::require_same_parameters() {
  if (!group_.distributed()) return;
  std::uint64_t h = fnv1a(nullptr, 0);
  for (const auto& list : {net_->parameters(), net_->buffers()}) {
    for (const torch::Tensor& t : list) {
      const torch::Tensor c = t.detach().contiguous();
      h = fnv1a(c.data_ptr(), std::size_t(c.numel() * c.element_size()), h);
    }
  }
  // And the random generator's state: the ranks must draw the same minibatches and noise.
  const torch::Tensor gen = at::detail::getDefaultCPUGenerator().get_state();
  h = fnv1a(gen.data_ptr(), std::size_t(gen.numel()), h);
  group_.require_same(h, "their parameters or random generator after the update of iteration " +
                             std::to_string(state_.iteration + 1) + " (the ranks diverged)");
}

// Gaussian noise for this rank's rows of the actions: every rank draws the noise of all the
// ranks' environments and keeps its own rows, so the generators stay equal on every rank (the
// update's minibatches) and the noise of environment i does not depend on the world size.
torch::Tensor OnPolicyRunner::noise_like(const torch::Tensor& mean) {
  if (!group_.distributed()) return torch::randn_like(mean);
  const long n = mean.size(0);
  return torch::randn({n * group_.world_size(), mean.size(1)})
      .slice(0, n * group_.rank(), n * (group_.rank() + 1));
}

// The normalizers' running statistics over every rank's rows of the step: the global mean, then
// the squared deviations about it (two passes, as x.var), summed over the ranks in double.
void OnPolicyRunner::update_normalizers(const torch::Tensor& xa, const torch::Tensor& xc) {
  if (!group_.distributed()) {
    net_->actor_norm->update(xa);
    net_->critic_norm->update(xc);
    return;
  }
  const long da = xa.size(1);
  const double n = double(xa.size(0)) * group_.world_size();
  const torch::Tensor a = xa.to(torch::kFloat64), c = xc.to(torch::kFloat64);
  torch::Tensor sums = torch::cat({a.sum(0), c.sum(0)});
  group_.all_reduce_sum(sums);
  const torch::Tensor mean = sums / n;
  const torch::Tensor ma = mean.slice(0, 0, da), mc = mean.slice(0, da);
  torch::Tensor sq = torch::cat({(a - ma).pow(2).sum(0), (c - mc).pow(2).sum(0)});
  group_.all_reduce_sum(sq);
  const torch::Tensor var = (sq / n).to(torch::kFloat32);
  net_->actor_norm->update_moments(n, ma.to(torch::kFloat32), var.slice(0, 0, da));
  net_->critic_norm->update_moments(n, mc.to(torch::kFloat32), var.slice(0, da));
}

double OnPolicyRunner::progress() const {
  return std::min(1.0, double(state_.iteration) / std::max(1, opt_.curriculum_iterations));
}

IterationLog OnPolicyRunner::iterate(bool bc) {
  IterationLog log;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = process_cpu_s();
  env_.set_curriculum_progress(progress());
  net_->train();
  RolloutStorage r = collect(bc, log);
  const auto t1 = std::chrono::steady_clock::now();
  const double c1 = process_cpu_s();
  r.compute_returns(last_value(), opt_.gamma, opt_.lambda, &group_);
  const auto t2 = std::chrono::steady_clock::now();
  const double c2 = process_cpu_s();
  log.losses = ppo_.update(r, bc, state_.lr);
  require_same_parameters();
  const auto t3 = std::chrono::steady_clock::now();
  log.rollout_cpu_s = c1 - c0;
  log.learn_cpu_s = process_cpu_s() - c2;
  // collect_s (log.csv) keeps its meaning, rollout and GAE; the printed line splits them.
  log.collect_s = std::chrono::duration<double>(t2 - t0).count();
  log.gae_s = std::chrono::duration<double>(t2 - t1).count();
  log.learn_s = std::chrono::duration<double>(t3 - t2).count();
  finish_log(r, log);
  const CommStats comm = group_.take_stats();
  log.comm_bytes = comm.bytes;
  log.comm_s = comm.seconds;
  return log;
}

// One rollout: per step the normalized observations, the actions, their log-probabilities and the
// means that drew them, the values, rewards, dones and the behaviour-cloning targets.
RolloutStorage OnPolicyRunner::collect(bool bc, IterationLog& log) {
  const int T = opt_.steps, N = env_.num_envs(), A = WalkEnv::kActionDim;
  RolloutStorage r(T);
  r.actor_h0 = h_actor_.clone();
  r.critic_h0 = h_critic_.clone();
  r.reward_term_sum = Eigen::VectorXd::Zero(phasesync_sim::kNumRewardTerms);
  torch::NoGradGuard ng;
  r.action_std = net_->std().detach().clone();
  const torch::Tensor& sigma_old = r.action_std;
  for (int t = 0; t < T; ++t) {
    RolloutStorage::Step s;
    const torch::Tensor xa_raw = to_tensor(env_.actor_obs());
    const torch::Tensor xc_raw = to_tensor(env_.critic_obs());
    update_normalizers(xa_raw, xc_raw);
    s.actor_obs = net_->actor_norm->normalize(xa_raw);
    s.critic_obs = net_->critic_norm->normalize(xc_raw);
    auto [ya, ha] = gru_rollout_step(net_->actor_rnn, s.actor_obs, h_actor_);
    auto [yc, hc] = gru_rollout_step(net_->critic_rnn, s.critic_obs, h_critic_);
    h_actor_ = ha;
    h_critic_ = hc;
    s.action_mean = mlp_forward(net_->actor, ya);
    s.value = mlp_forward(net_->critic, yc).squeeze(-1);
    s.action = s.action_mean + sigma_old * noise_like(s.action_mean);
    // Behaviour cloning target: the reference feed-through action (q_ref - q0) / 0.5, i.e.
    // the first six raw observation entries divided by the action scale, within the bound.
    const double bound = env_.config().action_clip;
    s.bc_target = (xa_raw.slice(1, 0, A) / env_.config().action_scale_rad).clamp(-bound, bound);
    if (bc) s.action = s.bc_target + sigma_old * noise_like(s.action_mean);
    s.log_prob = gaussian_log_prob(s.action, s.action_mean, sigma_old);
    const auto te0 = std::chrono::steady_clock::now();
    const double ce0 = process_cpu_s();
    to_eigen(s.action, actions_);
    env_.step(actions_);
    log.env_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - te0).count();
    log.env_cpu_s += process_cpu_s() - ce0;
    const torch::Tensor rw = to_tensor(env_.rewards());
    s.done = to_tensor(env_.dones());
    const torch::Tensor tr = to_tensor(env_.truncated());
    r.reward_sum += rw.sum().item<double>();
    r.reward_term_sum += env_.reward_terms().colwise().sum().transpose();
    s.reward = rw + opt_.gamma * s.value * tr;  // time-out bootstrap (rsl_rl)
    const torch::Tensor keep = (1.0 - s.done).view({1, N, 1});
    h_actor_ = h_actor_ * keep;
    h_critic_ = h_critic_ * keep;
    r.add_step(t, std::move(s));
  }
  return r;
}

// The critic's value of the observation after the rollout's last step (GAE's bootstrap).
torch::Tensor OnPolicyRunner::last_value() {
  torch::NoGradGuard ng;
  const torch::Tensor xc = net_->critic_norm->normalize(to_tensor(env_.critic_obs()));
  auto [yc, hc] = gru_rollout_step(net_->critic_rnn, xc, h_critic_);
  return mlp_forward(net_->critic, yc).squeeze(-1);
}

// Rewards per step, reward terms, episode statistics; the iteration and sample counters.
void OnPolicyRunner::finish_log(const RolloutStorage& r, IterationLog& log) {
  const int T = opt_.steps, N = env_.num_envs() * group_.world_size();
  constexpr int K = phasesync_sim::kNumRewardTerms;
  phasesync_sim::EpisodeStats es = env_.take_episode_stats();
  // Every rank's sums, so that rank 0 logs the whole run's figures.
  torch::Tensor sums = torch::empty({K + 7}, torch::kFloat64);
  sums[0] = r.reward_sum;
  for (int k = 0; k < K; ++k) sums[k + 1] = r.reward_term_sum[k];
  const double counts[6] = {double(es.episodes), double(es.falls),    double(es.tracking_resets),
                            double(es.timeouts), es.sum_length_steps, es.sum_return};
  for (int i = 0; i < 6; ++i) sums[K + 1 + i] = counts[i];
  group_.all_reduce_sum(sums);
  const auto at = [&](int i) { return sums[i].item<double>(); };
  log.mean_reward = at(0) / double(T * N);
  for (int k = 0; k < K; ++k) log.terms[std::size_t(k)] = at(k + 1) / double(T * N);
  es.episodes = std::lround(at(K + 1));
  es.falls = std::lround(at(K + 2));
  es.tracking_resets = std::lround(at(K + 3));
  es.timeouts = std::lround(at(K + 4));
  es.sum_length_steps = at(K + 5);
  es.sum_return = at(K + 6);
  log.episodes = es.episodes;
  log.episode_length = es.mean_length_steps();
  log.episode_return = es.mean_return();
  log.fall_rate = es.fall_rate();
  if (es.episodes > 0) {
    log.tracking_rate = double(es.tracking_resets) / double(es.episodes);
    log.timeout_rate = double(es.timeouts) / double(es.episodes);
  }
  ++state_.iteration;
  state_.samples += long(T) * N;
  state_.wall_s += log.collect_s + log.learn_s;
}

bool export_and_check(OnPolicyRunner& trainer, const Options& o, const fs::path& path) {
  std::string err;
  Metadata m = export_metadata(o.curriculum, o.action_clip);
  m.push_back({"iteration", std::to_string(trainer.state().iteration)});
  m.push_back({"samples", std::to_string(trainer.state().samples)});
  if (!export_actor(trainer.net(), path.string(), m, &err)) {
    std::cerr << "export failed: " << err << "\n";
    return false;
  }
  const double diff = selfcheck_export(trainer.net(), path.string(), o.action_clip, 64, 7, &err);
  if (!(diff < 1e-4)) {
    std::cerr << "selfcheck FAILED: max |libtorch - RecurrentActor| = " << diff << " " << err
              << "\n";
    return false;
  }
  if (!o.quiet) std::cout << "exported " << path << " (selfcheck max diff " << diff << ")\n";
  return true;
}

bool learn(OnPolicyRunner& trainer, const Options& o, const fs::path& out, const fs::path& ckpt) {
  const bool writer = trainer.group().rank() == 0;
  std::ofstream csv;
  if (writer) {
    upgrade_log(out / "log.csv", csv_header());
    truncate_log(out / "log.csv", trainer.state().iteration);
    const bool new_log = !fs::exists(out / "log.csv");
    csv.open(out / "log.csv", std::ios::app);
    if (new_log) csv << csv_header() << "\n";
  }
  trainer.start();
  const auto wall0 = std::chrono::steady_clock::now();
  bool ok = true;
  while (trainer.state().iteration < o.iterations) {
    const bool bc = trainer.state().iteration < o.bc_iterations;
    const IterationLog l = trainer.iterate(bc);
    const double std_mean = trainer.net()->std().mean().item<double>();
    if (writer) {
      csv << csv_row(trainer.state(), l, trainer.progress(), std_mean, long(o.steps) * o.envs)
          << "\n";
      csv.flush();
    }
    const bool finite = std::isfinite(l.losses.policy_loss) && std::isfinite(l.losses.value_loss) &&
                        std::isfinite(l.losses.entropy) && std::isfinite(l.losses.bc_loss);
    if (writer && !o.quiet && (trainer.state().iteration % o.log_every == 0 || o.smoke)) {
      print_iteration(trainer, o, l, bc, std_mean);
    }
    if (!finite) {
      std::cerr << "non-finite loss at iteration " << trainer.state().iteration << "\n";
      return false;
    }
    const double minutes =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() / 60.0;
    bool stop = o.max_minutes > 0 && minutes >= o.max_minutes;
    if (trainer.group().distributed()) {  // the ranks' clocks differ: all stop when one does
      torch::Tensor any = torch::full({1}, std::int64_t(stop), torch::kInt64);
      trainer.group().all_reduce_max(any);
      stop = any.item<std::int64_t>() != 0;
    }
    if (!writer) {
      if (stop) break;
      continue;
    }
    if (trainer.state().iteration % o.checkpoint_every == 0 ||
        trainer.state().iteration >= o.iterations || stop) {
      save_checkpoint(ckpt, trainer.net(), trainer.adam(), trainer.state());
      if (trainer.state().iteration % (o.checkpoint_every * 10) == 0) {
        save_checkpoint(out / ("checkpoint_" + std::to_string(trainer.state().iteration)),
                        trainer.net(), trainer.adam(), trainer.state());
      }
      ok = export_and_check(trainer, o, out / "policy.safetensors") && ok;
      plot(out);
    }
    if (stop) break;
  }
  return ok;
}

}  // namespace phasesync_train
