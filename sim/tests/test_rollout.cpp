// End-to-end rollouts in CI: harness mode with the reference feed-through policy must not fall,
// and HCA's human-clock error must come out below RRC's (docs/protocols.md).
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/rollout/rollout.hpp"

using namespace phasesync_sim;

namespace {
const phasesync::PaperMotionBank<double>& bank() {
  static const auto b = build_paper_bank();
  return *b;
}

RolloutConfig harness_config(phasesync::RateRule rule) {
  RolloutConfig c;
  c.warmup_s = 2.0;
  c.duration_s = 8.0;
  c.steady_window_s = 4.0;
  c.synchronizer.rate.rule = rule;
  c.cadence = {1.0, 1.1, 2.0};  // cadence step at onset, as in the consistency test
  c.onset_common_shift_cycles = 0.15;
  c.sim.harness.enabled = true;
  return c;
}
}  // namespace

TEST_CASE("harness feed-through rollouts complete and HCA beats RRC on the human clock",
          "[rollout][e2e]") {
  FeedThroughPolicy policy;
  const RolloutResult hca =
      run_rollout(bank().view(), policy, harness_config(phasesync::RateRule::HumanClockAnchored));
  const RolloutResult rrc =
      run_rollout(bank().view(), policy, harness_config(phasesync::RateRule::RobotRelative));
  const RolloutResult fc =
      run_rollout(bank().view(), policy, harness_config(phasesync::RateRule::FixedClock));
  for (const RolloutResult* r : {&hca, &rrc, &fc}) {
    INFO("fell: " << r->metrics.fall_reason << " at " << r->metrics.fall_time_s);
    CHECK(r->metrics.completed);
    CHECK(r->metrics.policy_failures == 0);
  }
  INFO("HCA " << hca.metrics.phase_mae_deg << " RRC " << rrc.metrics.phase_mae_deg << " FC "
              << fc.metrics.phase_mae_deg);
  CHECK(hca.metrics.phase_mae_deg < rrc.metrics.phase_mae_deg);
  CHECK(std::fabs(hca.metrics.final_lag_cycles) < std::fabs(rrc.metrics.final_lag_cycles));
  CHECK(hca.metrics.onset_jumps == 0);
  CHECK(hca.metrics.max_abs_delta <= 0.10 + 1e-12);
}

TEST_CASE("FC reset jumps once at a misaligned onset, and HCA does not", "[rollout][e2e]") {
  FeedThroughPolicy policy;
  RolloutConfig c = harness_config(phasesync::RateRule::FixedClockReset);
  c.onset_common_shift_cycles = 0.0;
  c.onset_human_offset_cycles = -0.25;
  c.cadence = {0.9, 0.9, 0.0};
  c.duration_s = 4.0;
  c.steady_window_s = 2.0;
  const RolloutResult reset = run_rollout(bank().view(), policy, c);
  c.synchronizer.rate.rule = phasesync::RateRule::HumanClockAnchored;
  const RolloutResult hca = run_rollout(bank().view(), policy, c);
  CHECK(reset.metrics.onset_jumps == 1);
  CHECK(reset.metrics.backward_jumps == 1);
  CHECK(hca.metrics.onset_jumps == 0);
  CHECK(std::fabs(reset.metrics.final_lag_cycles) < 0.02);
}

TEST_CASE("rollouts are deterministic", "[rollout]") {
  FeedThroughPolicy policy;
  RolloutConfig c = harness_config(phasesync::RateRule::HumanClockAnchored);
  c.duration_s = 2.0;
  const RolloutResult a = run_rollout(bank().view(), policy, c);
  const RolloutResult b = run_rollout(bank().view(), policy, c);
  REQUIRE(a.samples.size() == b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    REQUIRE(a.samples[i].q_robot == b.samples[i].q_robot);
    REQUIRE(a.samples[i].delivered_phase == b.samples[i].delivered_phase);
  }
}

TEST_CASE("the shipped safetensors GRU test policy loads and drives the exoskeleton",
          "[rollout][policy]") {
  const std::string here = __FILE__;
  const std::string path =
      here.substr(0, here.rfind("/sim/tests/")) + "/data/models/test_policy.safetensors";
  PolicyFactory factory = make_policy_factory(path);
  std::unique_ptr<Policy> policy = factory();
  RolloutConfig c = harness_config(phasesync::RateRule::HumanClockAnchored);
  c.duration_s = 2.0;
  const RolloutResult r = run_rollout(bank().view(), *policy, c);
  CHECK(r.metrics.policy_failures == 0);
  REQUIRE(r.samples.size() > 10);
  // The actor's actions reach the joints: they vary over time and differ from feed-through.
  double spread = 0.0;
  for (const RolloutSample& s : r.samples) {
    spread = std::max(spread, (s.action - r.samples.front().action).cwiseAbs().maxCoeff());
  }
  CHECK(spread > 1e-3);
  CHECK_THROWS_WITH(make_policy_factory(here),
                    Catch::Contains("safetensors") || Catch::Contains(here));
}

TEST_CASE("an installed program reads share/phasesync beside its bin/ once the source is gone",
          "[rollout][policy]") {
  namespace fs = std::filesystem;
  const std::string share = installed_share_dir();  // <this test's folder>/../share/phasesync
  REQUIRE_FALSE(share.empty());
  const std::string gone = "/nonexistent/phasesync-source/data";
  const std::string probe = "probe_" + std::to_string(::getpid());
  // Nothing installed either: the source path, so the loader's message names it.
  CHECK(source_or_installed(gone, probe) == gone);
  const bool had_share = fs::exists(share);
  fs::create_directories(share + "/" + probe);
  CHECK(source_or_installed(gone, probe) == share + "/" + probe);
  // A source tree that is there wins (a build next to its sources).
  const std::string here = __FILE__;
  CHECK(source_or_installed(here, probe) == here);
  fs::remove_all(share + "/" + probe);
  if (!had_share) {  // what this test made; remove() leaves a folder that is not empty
    std::error_code ec;
    fs::remove(share, ec);
    fs::remove(fs::path(share).parent_path(), ec);
  }
}

TEST_CASE("the shipped WFC policy: --policy auto/wfc resolve to it, and it walks in free mode",
          "[rollout][policy]") {
  const std::string here = __FILE__;
  const std::string shipped =
      here.substr(0, here.rfind("/sim/tests/")) + "/data/models/wfc_policy.safetensors";
  // The same file: this __FILE__ is relative under ccache's CCACHE_BASEDIR, the library's path
  // absolute (sim/CMakeLists.txt, PHASESYNC_SOURCE_DIR).
  const auto same_file = [](const std::string& a, const std::string& b) {
    return std::filesystem::equivalent(a, b);
  };
  CHECK(same_file(shipped_policy_path(), shipped));
  CHECK(resolve_policy_spec("auto", true) == "feed-through");
  CHECK(same_file(resolve_policy_spec("auto", false), shipped));
  CHECK(same_file(resolve_policy_spec("wfc", true), shipped));
  CHECK(resolve_policy_spec("feed-through", false) == "feed-through");
  CHECK(resolve_policy_spec("/x/p.safetensors", false) == "/x/p.safetensors");
  // Neither a name nor an actor file: refused with the allowed values.
  CHECK_THROWS_WITH(resolve_policy_spec("feedthrough", false),
                    "--policy: unknown policy 'feedthrough' (expected auto, wfc, feed-through or "
                    "an actor .safetensors file)");
  // It is the paper-size actor (GRU 256, 512-256-128) and keeps the exoskeleton up on its own
  // for 4 s at the nominal cadence, where feed-through falls within a second.
  std::unique_ptr<Policy> policy = make_policy_factory("wfc")();
  RolloutConfig c;  // free mode, constant nominal cadence, aligned clocks
  c.warmup_s = 2.0;
  c.duration_s = 4.0;
  c.steady_window_s = 2.0;
  c.synchronizer.rate.rule = phasesync::RateRule::HumanClockAnchored;
  REQUIRE_FALSE(c.sim.harness.enabled);
  const RolloutResult r = run_rollout(bank().view(), *policy, c);
  CHECK_FALSE(r.metrics.fell);
  CHECK(r.metrics.policy_failures == 0);
  CHECK(r.metrics.hip_rmse_to_ref_deg < 10.0);
  std::unique_ptr<Policy> feed_through = make_policy_factory("feed-through")();
  CHECK(run_rollout(bank().view(), *feed_through, c).metrics.fell);
}

namespace {
// A file name in the temporary folder that carries this process's id, so that two test runs at
// once do not share it.
std::string temp_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "_" + name))
      .string();
}

// Copy of a safetensors file with `entry` ("key":"value") added to its __metadata__ object.
std::string with_metadata(const std::string& from, const std::string& to,
                          const std::string& entry) {
  std::ifstream in(from, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[std::size_t(i)]);
  std::string header = bytes.substr(8, std::size_t(n));
  const std::string tag = "\"__metadata__\":{";
  const std::size_t at = header.find(tag);
  REQUIRE(at != std::string::npos);
  header.insert(at + tag.size(), entry + ",");
  std::ofstream out(to, std::ios::binary);
  std::uint64_t m = header.size();
  for (int i = 0; i < 8; ++i) out.put(static_cast<char>((m >> (8 * i)) & 0xff));
  out << header << bytes.substr(8 + std::size_t(n));
  return to;
}
}  // namespace

TEST_CASE("the action bound travels with the policy (actuator.hpp, kActionClip)",
          "[rollout][policy]") {
  const std::string here = __FILE__;
  const std::string dir = here.substr(0, here.rfind("/sim/tests/")) + "/data/models/";
  // Files without the key were trained with the legacy bound of 1; the shipped walking policy was
  // trained with 4 and says so (data/models/wfc_policy.md).
  CHECK(make_policy_factory(dir + "test_policy.safetensors")()->action_clip() == kLegacyActionClip);
  CHECK(make_policy_factory(dir + "wfc_policy.safetensors")()->action_clip() == kActionClip);
  const std::string four =
      with_metadata(dir + "test_policy.safetensors", temp_file("action_clip_4.safetensors"),
                    "\"action_clip\":\"4\"");
  CHECK(make_policy_factory(four)()->action_clip() == 4.0);
  for (const char* bad : {"\"four\"", "\"4x\"", "\"\"", "\"0\"", "\"1e9\"", "\"nan\""}) {
    INFO(bad);
    const std::string path =
        with_metadata(dir + "test_policy.safetensors", temp_file("action_clip_bad.safetensors"),
                      std::string("\"action_clip\":") + bad);
    CHECK_THROWS_WITH(make_policy_factory(path),
                      Catch::Contains(temp_file("action_clip_bad.safetensors")) &&
                          Catch::Contains("__metadata__.action_clip"));
  }
  // The rollout clips to the policy's bound: the reference knee flexes to 62 deg, which needs
  // a = 2.17 from the upright pose; with the bound of 1 the action stops at 1.
  RolloutConfig c = harness_config(phasesync::RateRule::FixedClock);
  c.duration_s = 2.0;
  double peak[2] = {0, 0};
  const double bounds[2] = {kLegacyActionClip, kActionClip};
  for (int k = 0; k < 2; ++k) {
    FeedThroughPolicy ft(phasesync::paper::kActionScaleRad, bounds[k]);
    const RolloutResult r = run_rollout(bank().view(), ft, c);
    for (const RolloutSample& s : r.samples) peak[k] = std::max(peak[k], s.action.maxCoeff());
  }
  CHECK(peak[0] == Approx(1.0));
  CHECK(peak[1] > 2.0);
  CHECK(peak[1] < kActionClip);
}
