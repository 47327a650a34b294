// The README's C++ quick start as one complete program: its three snippets (set up, fill the
// input, step) with the names they leave to the reader defined here, as a firmware loop would
// have them: report(), a wearer's phase estimate (`human`), the encoders (`encoders`) and the
// actuator calls (send_reference, hold_last_reference). The CTest job phasesync_consumer_installed
// (tests/consumer.cmake) builds it against the installed package and runs it on the installed gait
// file: quickstart <PHASESYNC_DATA_DIR>/nominal_gait_fukuchi2018.csv. It exits 0 only when set-up
// succeeds and every step delivers a reference.
#include <array>
#include <cstdio>
#include <phasesync/phasesync.hpp>
#include <string>

namespace {

bool report(const std::string& message) {
  std::fprintf(stderr, "quickstart: %s\n", message.c_str());
  return false;
}

// What the device provides each step: the human-phase estimator's output, the encoders, and the
// actuators' interface. Here the wearer walks at the nominal cadence, 0.1 cycle ahead of the
// robot's start, and the encoders read back the previous step's reference.
struct HumanPhase {
  float phase = 0.1f;
  bool valid = true;
  float cadence = 1.0f;
} human;

struct Encoders {
  phasesync::JointVector<float> q = phasesync::JointVector<float>::Zero();
  phasesync::JointVector<float> qd = phasesync::JointVector<float>::Zero();
} encoders;

int sent = 0, held = 0;

void send_reference(
    const phasesync::ReferenceFrame<float>& current,
    const std::array<phasesync::PreviewFrame<float>, phasesync::kNumPreviews>& previews) {
  encoders.q = current.joint_position_rad;  // the robot reaches it by the next step
  encoders.qd = current.joint_velocity_radps;
  (void)previews;
  ++sent;
}

void hold_last_reference(const char* why) {
  std::fprintf(stderr, "quickstart: step refused: %s\n", why);
  ++held;
}

// --- README, step 1: set up once ----------------------------------------------------------------
static phasesync::PaperMotionBank<float> bank;  // fixed capacity, no heap
phasesync::PhaseSynchronizer<float> sync;

bool setup(const std::string& gait_csv) {  // e.g. <prefix>/share/phasesync/data/...
  phasesync::SourceGait<float> source;
  std::string error;
  if (!phasesync::load_nominal_gait_csv(gait_csv, source, &error)) return report(error);
  if (auto v =
          phasesync::build_paper_motion_bank(phasesync::ExoskeletonModel<float>{}, source, bank);
      !v)
    return report(v.message);
  phasesync::SynchronizerConfig<float> config;  // HCA, k_h = 6, k_r = 1.5, b = 0.10 by default
  if (auto v = decltype(sync)::validate(bank.view(), config); !v) return report(v.message);
  return sync.init(bank.view(), config) == phasesync::Result::Ok;
}

void control_step() {
  // --- README, step 2: fill the input ---------------------------------------------------------
  phasesync::SynchronizerInput<float> in;
  in.human_phase_cycles = human.phase;  // phi_h in cycles; any real, wrapped inside
  in.human_phase_valid = human.valid;   // false -> documented fallback, never a jump
  in.cadence_scale = human.cadence;     // s_omega > 0
  in.variant = 0;                       // amplitude variant of the bank
  in.joint_position_rad = encoders.q;   // L hip, R hip, L knee, R knee, L ankle, R ankle
  in.joint_velocity_radps = encoders.qd;
  in.dt_s = 1.0f / 60.0f;

  // --- README, step 3: step and act on the result -----------------------------------------------
  phasesync::SynchronizerOutput<float> out;
  switch (const phasesync::Result r = sync.step(in, out)) {
    case phasesync::Result::Ok:
    case phasesync::Result::HumanPhaseUnavailable:  // fallback rule ran; out is valid
      send_reference(out.current, out.previews);    // frame at u; joints at u + 2, u + 5 steps
      break;
    default:  // negative: bad input, nothing changed
      hold_last_reference(phasesync::to_string(r));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return report("usage: quickstart <nominal_gait_fukuchi2018.csv>") ? 0 : 2;
  if (!setup(argv[1])) return 1;
  constexpr int kSteps = 600;  // 10 s at 60 Hz
  for (int k = 0; k < kSteps; ++k) {
    control_step();
    human.phase += 1.0f / 62.0f;  // the paper's 62 frames per cycle at 60 Hz, cadence 1
  }
  std::printf("quickstart: %d of %d steps sent a reference, %d held\n", sent, kSteps, held);
  return sent == kSteps && held == 0 ? 0 : 1;
}
