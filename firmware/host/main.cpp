// The firmware loop (src/firmware_loop.hpp) built for the host (x86, float), and the comparison the
// QEMU CTest runs: `firmware-loop-host --compare arm_output.txt` runs the loop here and checks
// every joint target of the ARM run against it (max |difference| <= tolerance, same result code
// on every step, at least kSteps steps, the ARM run's end line present).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware_loop.hpp"

namespace {

std::string g_output;
void collect(const char* text) {
  g_output += text;
}

struct Step {
  int result = 0;
  float q[6] = {};
};

bool parse(const std::string& text, std::vector<Step>& steps, bool& ended, std::string& end_line) {
  std::istringstream in(text);
  std::string line;
  ended = false;
  while (std::getline(in, line)) {
    if (line.rfind("end ", 0) == 0) {
      ended = true;
      end_line = line;
      continue;
    }
    if (line.rfind("s ", 0) != 0) continue;
    std::istringstream ls(line.substr(2));
    int k = 0;
    Step s;
    ls >> k >> s.result;
    for (float& q : s.q) {
      std::string hex;
      ls >> hex;
      const auto bits = static_cast<std::uint32_t>(std::strtoul(hex.c_str(), nullptr, 16));
      std::memcpy(&q, &bits, sizeof q);
    }
    if (!ls || k != int(steps.size())) return false;
    steps.push_back(s);
  }
  return true;
}

firmware::State g_state;

}  // namespace

int main(int argc, char** argv) {
  const firmware::Platform platform{collect, nullptr};
  const int rc = firmware::run(g_state, platform);
  if (argc == 1) {
    std::fputs(g_output.c_str(), stdout);
    return rc;
  }
  if (argc < 3 || std::strcmp(argv[1], "--compare") != 0) {
    std::fprintf(stderr, "usage: %s [--compare arm_output.txt [tolerance_rad]]\n", argv[0]);
    return 2;
  }
  // Float on both sides, but newlib's and glibc's sinf/cosf/expf differ by an ulp or two, and the
  // human-phase estimator's phase loop integrates the difference over the run: 1.25e-5 rad after
  // 600 steps with the changing-gait gains (docs/decisions.md, "Changing gait"). 1e-4 rad
  // (0.006 deg) keeps an 8x margin and stays far below any bug, which moves targets by degrees.
  const double tolerance = argc > 3 ? std::atof(argv[3]) : 1e-4;
  std::ifstream f(argv[2]);
  std::stringstream arm_text;
  arm_text << f.rdbuf();
  std::vector<Step> host, arm;
  bool host_end = false, arm_end = false;
  std::string host_end_line, arm_end_line;
  if (!f || !parse(g_output, host, host_end, host_end_line) ||
      !parse(arm_text.str(), arm, arm_end, arm_end_line)) {
    std::fprintf(stderr, "compare: cannot read or parse %s\n", argv[2]);
    return 1;
  }
  if (rc != 0) {
    std::fprintf(stderr, "compare: the host loop failed its own checks (%d)\n", rc);
    return 1;
  }
  if (!arm_end || arm.size() < std::size_t(firmware::kSteps) || arm.size() != host.size()) {
    std::fprintf(stderr, "compare: ARM run incomplete: %zu steps of %d, end line %s\n", arm.size(),
                 firmware::kSteps, arm_end ? "present" : "missing");
    return 1;
  }
  double worst = 0.0;
  std::size_t worst_step = 0;
  int worst_joint = 0;
  for (std::size_t k = 0; k < host.size(); ++k) {
    if (host[k].result != arm[k].result) {
      std::fprintf(stderr, "compare: step %zu: result %d on ARM, %d on the host\n", k,
                   arm[k].result, host[k].result);
      return 1;
    }
    for (int j = 0; j < 6; ++j) {
      const double d = std::fabs(double(host[k].q[j]) - double(arm[k].q[j]));
      if (!(d <= worst)) {
        if (!std::isfinite(d)) {
          std::fprintf(stderr, "compare: step %zu joint %d: non-finite value\n", k, j);
          return 1;
        }
        worst = d;
        worst_step = k;
        worst_joint = j;
      }
    }
  }
  std::printf(
      "compared %zu steps x 6 joint targets: max |ARM - x86| = %.3g rad (step %zu, joint "
      "%d), tolerance %.3g rad\nARM:  %s\nhost: %s\n",
      host.size(), worst, worst_step, worst_joint, tolerance, arm_end_line.c_str(),
      host_end_line.c_str());
  return worst <= tolerance ? 0 : 1;
}
