// Checkpoints: model.pt (parameters and normalizer buffers), optim.pt, state.txt, in one
// generation directory <dir>/gen-<iteration>/, and the symlink <dir>/current naming the complete
// one. A save writes a new generation, then replaces `current` with one rename (atomic), then
// deletes the older generations; a kill at any point leaves `current` on the old or on the new
// generation, never on a mix of the two. (A checkpoint of the earlier layout, the three files in
// <dir> itself, still loads.)
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <string>

#include "../modules/actor_critic.hpp"

namespace phasesync_train {

// The counters a run resumes from (state.txt).
struct TrainState {
  long iteration = 0;
  long samples = 0;
  double wall_s = 0;
  double lr = 0;
};

// Writes a new generation of dir's checkpoint and switches `current` to it.
void save_checkpoint(const std::filesystem::path& dir, ActorCritic& net, torch::optim::Adam& opt,
                     const TrainState& st);
// Loads the checkpoint `current` names in dir_or_run (or the earlier layout's files in it); false
// when there is none. Throws when the network sizes differ from the file's.
bool load_checkpoint(const std::filesystem::path& dir_or_run, ActorCritic& net,
                     torch::optim::Adam& opt, TrainState& st);
// The trainer deletes (--fresh), prunes (save_checkpoint) and rewrites (the log) only what it
// wrote itself: a checkpoint folder holding nothing but checkpoint generations and the `current`
// link (or the earlier layout's files), and a log.csv with its own header. Anything else in their
// place is a user's, and the run is refused before it touches it (docs/decisions.md, "What
// --overwrite may replace"). Returns "" or the refusal.
std::string foreign_run_files(const std::filesystem::path& out, const std::filesystem::path& ckpt);
// Sets the learning rate of every parameter group.
void set_lr(torch::optim::Adam& opt, double lr);

}  // namespace phasesync_train
