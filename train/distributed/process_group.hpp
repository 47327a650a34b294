// The data-parallel trainer's process group (docs/scale-out.md): c10d's ProcessGroupGloo over a
// TCPStore, set up from the torchrun and Slurm conventions. Only this file's .cpp includes c10d
// and Gloo; the rest of the trainer sees sums, broadcasts and a consistency check.
#pragma once

#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

namespace phasesync_train {

// Where this process sits in the job: RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT (torchrun), or,
// under srun, SLURM_PROCID and SLURM_NTASKS in place of RANK and WORLD_SIZE.
struct DistributedConfig {
  int rank = 0;
  int world_size = 1;
  std::string master_addr;
  int master_port = 29500;
  std::chrono::seconds timeout{60};
};

// Reads the environment into c; "" or a one-line reason (a missing MASTER_ADDR, RANK >=
// WORLD_SIZE, a number that is not one).
std::string distributed_config_from_env(DistributedConfig& c);

// What the collectives moved and how long they took, since the last take().
struct CommStats {
  double bytes = 0;  // tensor bytes passed to the collectives on this rank
  double seconds = 0;
  long calls = 0;
};

class ProcessGroup {
 public:
  // World size 1: no store, no Gloo; every collective returns at once. Else rank 0 serves the
  // TCPStore at MASTER_ADDR:MASTER_PORT and every rank joins within c.timeout. Throws
  // std::runtime_error with a one-line message.
  explicit ProcessGroup(const DistributedConfig& c);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const { return rank_; }
  int world_size() const { return world_; }
  bool distributed() const { return world_ > 1; }

  // In place, over every rank: the sum (float or double tensors), or min and max (int64).
  // Each throws std::runtime_error with a one-line message when a peer is gone or the Gloo
  // timeout passes.
  void all_reduce_sum(torch::Tensor& t);
  void all_reduce_min(torch::Tensor& t);
  void all_reduce_max(torch::Tensor& t);
  // Rank 0's values into t on every rank.
  void broadcast(torch::Tensor& t);
  // Throws unless every rank passes the same value; `what` names it in the message.
  void require_same(std::uint64_t value, const std::string& what);

  CommStats take_stats();

  struct Impl;  // the store and Gloo (the .cpp)

 private:
  int rank_ = 0, world_ = 1;
  std::unique_ptr<Impl> impl_;
  CommStats stats_;
};

// FNV-1a of bytes, continued from h: the configuration hash and the parameters' checksum.
std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = 14695981039346656037ull);

}  // namespace phasesync_train
