#include "phasesync_sim/trials/evaluation_options.hpp"

#include <stdexcept>

#include "phasesync_sim/human/real_eval.hpp"

namespace phasesync_sim {

void load_sensing_models(EvaluationOptions& o, const phasesync::MotionBankView<double>& bank) {
  if (!o.real_human.empty() && o.real_human_replays.empty()) {
    if (o.sensed_human)
      throw std::invalid_argument("--real-human and --sensed-human exclude each other");
    const std::string path = o.reconstructor.empty() ? real_reconstructor_path() : o.reconstructor;
    o.real_human_replays = load_real_human_replays(
        o.real_human, sibling_recordings(o.real_human.front()), path, o.real_human_offset_cycles);
  }
  if (!o.sensed_human) return;
  const std::string path = o.reconstructor.empty() ? default_reconstructor_path() : o.reconstructor;
  o.human_sensing_models = load_human_sensing_models(bank, path);
}

}  // namespace phasesync_sim
