// The strict command line (docs/decisions.md, "Ranges of the CLI's numbers"): every bad value in
// this table is refused with exit code nonzero and one line that names the option and what it
// accepts, before anything runs.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "phasesync_sim/cli/cli.hpp"

namespace {

struct Outcome {
  int code = 0;
  std::string stderr_text;
};

// Runs phasesync-sim's command line in process with stderr captured (CLI11 writes to std::cerr,
// the program's own errors go through stderr).
Outcome run(const std::vector<std::string>& args) {
  std::vector<const char*> argv = {"phasesync-sim"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  char path[] = "/tmp/phasesync_cli_stderr_XXXXXX";
  const int fd = ::mkstemp(path);
  REQUIRE(fd >= 0);
  std::fflush(stderr);
  std::cerr.flush();
  const int saved = ::dup(2);
  ::dup2(fd, 2);
  Outcome o;
  o.code = phasesync_sim::run_command_line(int(argv.size()), argv.data(), "phasesync-sim test");
  std::fflush(stderr);
  std::cerr.flush();
  ::dup2(saved, 2);
  ::close(saved);
  ::close(fd);
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  ::unlink(path);
  o.stderr_text = s.str();
  return o;
}

}  // namespace

TEST_CASE("cli: bad numbers and lists are refused with one line naming the option", "[cli]") {
  struct Case {
    std::vector<std::string> args;
    std::string message;  // the whole stderr
  };
  const std::string shard = "--shard: expected K/N with integers 1 <= K <= N <= 100000, got '";
  const std::string tail = " (--help lists the options)\n";
  const std::vector<Case> cases = {
      // --shard: sscanf("%d/%d") wrapped 2^32 + 1 to 1 and ignored what followed.
      {{"grid", "--shard", "4294967297/4294967298"}, shard + "4294967297/4294967298'"},
      {{"grid", "--shard", "1/2x"}, shard + "1/2x'"},
      {{"grid", "--shard", "1/2/3"}, shard + "1/2/3'"},
      {{"grid", "--shard", " 1/2"}, shard + " 1/2'"},
      {{"grid", "--shard", "3/2"}, shard + "3/2'"},
      // --seed: both became 2^64 - 1.
      {{"grid", "--seed", "-1"},
       "--seed: expected an integer in [0, 18446744073709551615], got '-1'"},
      {{"grid", "--seed", "18446744073709551616"},
       "--seed: expected an integer in [0, 18446744073709551615], got '18446744073709551616'"},
      {{"grid", "--seed", "1.5"},
       "--seed: expected an integer in [0, 18446744073709551615], got '1.5'"},
      // --trials-limit -5 ran everything, 0 wrote a 0-trial summary.
      {{"grid", "--trials-limit", "-5"},
       "--trials-limit: expected an integer in [1, 1000000], got '-5'"},
      {{"grid", "--trials-limit", "0"},
       "--trials-limit: expected an integer in [1, 1000000], got '0'"},
      // --rule '' ran the protocol's rules; --kh -5 ran.
      {{"grid", "--rule", ""}, "--rule: expected a comma list of FC, FC-reset, RRC, HCA, got ''"},
      {{"grid", "--rule", "HCA,,RRC"},
       "--rule: expected a comma list of FC, FC-reset, RRC, HCA, got 'HCA,,RRC'"},
      {{"grid", "--kh", "-5"}, "--kh: expected a number in [0, 1000], got '-5'"},
      {{"grid", "--kr", "nan"}, "--kr: expected a number in [0, 1000], got 'nan'"},
      {{"grid", "--bound", "1"}, "--bound: expected a number in [0, 0.99], got '1'"},
      {{"grid", "--threads", "0"}, "--threads: expected an integer in [1, 256], got '0'"},
      // --duration inf died in std::vector; --start-phase nan said ErrorNotInitialized.
      {{"grid", "--duration", "inf"}, "--duration: expected a number in [0.1, 3600], got 'inf'"},
      {{"grid", "--duration", "1.5garbage"},
       "--duration: expected a number in [0.1, 3600], got '1.5garbage'"},
      {{"rollout", "--start-phase", "nan"},
       "--start-phase: expected a number in [-1, 1], got 'nan'"},
      {{"rollout", "--cadence", "1e400"}, "--cadence: expected a number in [0.1, 10], got '1e400'"},
      {{"rollout", "--variant", "17"}, "--variant: expected an integer in [0, 16], got '17'"},
      {{"rollout", "--length", "0"}, "--length: expected a number in [0.1, 3600], got '0'"},
      {{"derating", "--derate-scale", "1.5"},
       "--derate-scale: expected a number in [0, 1], got '1.5'"},
      {{"derating", "--starts", "+3"}, "--starts: expected an integer in [1, 1000], got '+3'"},
      {{"human", "--repeats", "0"}, "--repeats: expected an integer in [1, 1000], got '0'"},
      {{"human", "--seed", "-1"},
       "--seed: expected an integer in [0, 18446744073709551615], got '-1'"},
  };
  for (const Case& c : cases) {
    std::string shown;
    for (const std::string& a : c.args) shown += "'" + a + "' ";
    INFO(shown);
    const Outcome o = run(c.args);
    CHECK(o.code != 0);
    CHECK(o.stderr_text == "phasesync-sim: " + c.message + tail);
  }
}
