// The Catch2 main of every test binary of the project (include it from exactly one .cpp). It runs
// with both of Catch2's warnings on, whatever the command line says, so that no CTest entry passes
// without running an assertion (docs/building.md, "What a passing test run means"):
// - NoTests: a test spec that matches no test case fails (Catch2 2.13 exits 0 by default);
// - NoAssertions: a test case, or a leaf section, that checks nothing fails.
// Catch2 2.13 takes only one --warn on its command line, hence the main.
#pragma once

#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

int main(int argc, char* argv[]) {
  Catch::Session session;
  if (const int rc = session.applyCommandLine(argc, argv)) return rc;
  Catch::ConfigData& config = session.configData();
  config.warnings = static_cast<Catch::WarnAbout::What>(
      config.warnings | Catch::WarnAbout::NoTests | Catch::WarnAbout::NoAssertions);
  return session.run();
}
