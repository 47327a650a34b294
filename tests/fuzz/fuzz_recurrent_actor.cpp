// libFuzzer harness: RecurrentActor<double>::load on arbitrary bytes taken as a safetensors file
// (docs/fuzzing.md). A rejection needs a located one-line message and leaves the actor unloaded
// (the documented failure state, also when it held a policy before); an accepted policy must run
// one step on a zero observation without touching memory it does not own.
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "phasesync/io/recurrent_actor.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string label = "input.safetensors";
  phasesync::SafetensorsFile f;
  if (!phasesync_fuzz::parse_safetensors(data, size, label, f)) return 0;
  phasesync::RecurrentActorLoadOptions any;
  any.expected_action_size = -1;
  static phasesync::RecurrentActor<double> actor;  // keeps the last accepted policy
  std::string error;
  const bool ok = actor.load(f, &error, any);
  phasesync_fuzz::check_message(ok, error, label);
  if (!ok) {
    if (actor.is_loaded() || actor.observation_size() != 0 || actor.action_size() != 0) {
      phasesync_fuzz::fail("a rejected policy left the actor loaded");
    }
    return 0;
  }
  phasesync::VectorX<double> obs = phasesync::VectorX<double>::Zero(actor.observation_size());
  phasesync::VectorX<double> action = phasesync::VectorX<double>::Zero(actor.action_size());
  const phasesync::Result r = actor.act(obs, action);
  if (r != phasesync::Result::Ok && r != phasesync::Result::ErrorNonFinite) {
    phasesync_fuzz::fail("a loaded actor refused a well-formed step");
  }
  if (r == phasesync::Result::Ok && !action.allFinite()) phasesync_fuzz::fail("Ok with NaN/Inf");
  return 0;
}
