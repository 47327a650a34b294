#include "process_group.hpp"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <cerrno>
#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace phasesync_train {

namespace {

// A whole-text integer in [lo, hi] from the environment variable name; "" or the reason.
std::string env_int(const char* name, long lo, long hi, int& out) {
  const char* v = std::getenv(name);
  if (v == nullptr) return std::string(name) + " is not set";
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || errno != 0 || x < lo || x > hi) {
    return std::string(name) + "='" + v + "': expected an integer in [" + std::to_string(lo) +
           ", " + std::to_string(hi) + "]";
  }
  out = int(x);
  return "";
}

// c10d's messages carry a C++ backtrace after the first line.
std::string first_line(const char* what) {
  std::string s(what);
  const std::size_t nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

}  // namespace

std::string distributed_config_from_env(DistributedConfig& c) {
  // torchrun's names first; srun sets SLURM_PROCID and SLURM_NTASKS for each task.
  const bool torchrun = std::getenv("RANK") != nullptr || std::getenv("WORLD_SIZE") != nullptr;
  const char* rank_name = torchrun ? "RANK" : "SLURM_PROCID";
  const char* size_name = torchrun ? "WORLD_SIZE" : "SLURM_NTASKS";
  if (!torchrun && std::getenv("SLURM_PROCID") == nullptr) {
    return "--distributed: set RANK and WORLD_SIZE (or run under srun, which sets SLURM_PROCID "
           "and SLURM_NTASKS)";
  }
  if (std::string e = env_int(size_name, 1, 65536, c.world_size); !e.empty()) return e;
  if (std::string e = env_int(rank_name, 0, 65535, c.rank); !e.empty()) return e;
  if (c.rank >= c.world_size) {
    return std::string(rank_name) + "=" + std::to_string(c.rank) + " is not below " + size_name +
           "=" + std::to_string(c.world_size);
  }
  const char* addr = std::getenv("MASTER_ADDR");
  if (addr == nullptr || *addr == '\0') {
    return "MASTER_ADDR is not set (the host name or address of rank 0)";
  }
  c.master_addr = addr;
  if (std::getenv("MASTER_PORT") != nullptr) {
    if (std::string e = env_int("MASTER_PORT", 1, 65535, c.master_port); !e.empty()) return e;
  }
  return "";
}

struct ProcessGroup::Impl {
  c10::intrusive_ptr<c10d::TCPStore> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg;
};

ProcessGroup::ProcessGroup(const DistributedConfig& c) : rank_(c.rank), world_(c.world_size) {
  if (world_ <= 1) return;
  impl_ = std::make_unique<Impl>();
  try {
    c10d::TCPStoreOptions so;
    so.port = std::uint16_t(c.master_port);
    so.isServer = rank_ == 0;
    so.numWorkers = std::size_t(world_);
    so.waitWorkers = true;
    so.timeout = c.timeout;
    impl_->store = c10::make_intrusive<c10d::TCPStore>(c.master_addr, so);
    auto opts = c10d::ProcessGroupGloo::Options::create(c.timeout);
    // The interface that reaches MASTER_ADDR's network: the hostname's own address, or loopback.
    opts->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    impl_->pg = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, rank_, world_, opts);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot join the process group at " + c.master_addr + ":" +
                             std::to_string(c.master_port) + " as rank " + std::to_string(rank_) +
                             " of " + std::to_string(world_) + ": " + first_line(e.what()));
  }
}

ProcessGroup::~ProcessGroup() = default;

namespace {

template <class F>
void run_collective(ProcessGroup::Impl* impl, torch::Tensor& t, CommStats& stats, F&& start) {
  if (impl == nullptr) return;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<at::Tensor> v{t};
  try {
    start(*impl->pg, v)->wait();
  } catch (const std::exception& e) {
    throw std::runtime_error(
        "a collective across the ranks failed (a peer stopped, or the Gloo "
        "timeout passed): " +
        first_line(e.what()));
  }
  stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats.bytes += double(t.numel() * t.element_size());
  ++stats.calls;
}

void reduce(ProcessGroup::Impl* impl, torch::Tensor& t, CommStats& stats, c10d::ReduceOp op) {
  run_collective(impl, t, stats, [op](c10d::ProcessGroupGloo& pg, std::vector<at::Tensor>& v) {
    c10d::AllreduceOptions o;
    o.reduceOp = op;
    return pg.allreduce(v, o);
  });
}

}  // namespace

void ProcessGroup::all_reduce_sum(torch::Tensor& t) {
  reduce(impl_.get(), t, stats_, c10d::ReduceOp::SUM);
}
void ProcessGroup::all_reduce_min(torch::Tensor& t) {
  reduce(impl_.get(), t, stats_, c10d::ReduceOp::MIN);
}
void ProcessGroup::all_reduce_max(torch::Tensor& t) {
  reduce(impl_.get(), t, stats_, c10d::ReduceOp::MAX);
}

void ProcessGroup::broadcast(torch::Tensor& t) {
  run_collective(impl_.get(), t, stats_,
                 [](c10d::ProcessGroupGloo& pg, std::vector<at::Tensor>& v) {
                   return pg.broadcast(v, c10d::BroadcastOptions{});
                 });
}

void ProcessGroup::require_same(std::uint64_t value, const std::string& what) {
  if (!distributed()) return;
  // int64 min and max: the bit pattern, so every hash value compares exactly.
  torch::Tensor lo = torch::full({1}, std::int64_t(value), torch::kInt64);
  torch::Tensor hi = lo.clone();
  all_reduce_min(lo);
  all_reduce_max(hi);
  if (lo.item<std::int64_t>() != hi.item<std::int64_t>()) {
    throw std::runtime_error("the ranks differ in " + what);
  }
}

CommStats ProcessGroup::take_stats() {
  const CommStats s = stats_;
  stats_ = CommStats{};
  return s;
}

std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

}  // namespace phasesync_train
