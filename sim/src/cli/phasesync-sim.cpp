// phasesync-sim: the paper's simulated evaluations (docs/protocols.md) from the command line.
//
//   phasesync-sim consistency   --harness --out out/consistency      (Table IV, Fig. 9)
//   phasesync-sim reacquisition --harness --out out/reacquisition    (Table V, Fig. 9)
//   phasesync-sim grid          --harness --out out/grid             (Table III, Figs. 6-8)
//   phasesync-sim derating      --harness --out out/derating
//   phasesync-sim rollout       --rule RRC --cadence 1.1 --out out/one
//   phasesync-sim paper         --harness --out out/paper            (grid + consistency +
//                                                                      reacquisition)
//   phasesync-sim human         --repeats 5 --out out/human          (IMU -> reconstruction ->
//                                                                      phi_h vs the true clock)
//   phasesync-sim grid --shard 2/8 --out out/grid-2   ...then   phasesync-sim merge out/grid-*
//   --out out/grid
//
// Every trial study writes trials.csv + curves.csv (machine-readable, one row per trial) and,
// unless it is one shard of several, summary.json, table.md and the figures
// (docs/summary-schema.md). The subcommands come from the study registry
// (sim/src/studies/registry.cpp); the command line itself is sim/src/cli/cli.cpp.
#include <string>

#include "phasesync_sim/cli/cli.hpp"

#ifndef PHASESYNC_SIM_VERSION
#define PHASESYNC_SIM_VERSION "0.1.0"
#endif

int main(int argc, char** argv) {
  return phasesync_sim::run_command_line(argc, argv,
                                         std::string("phasesync-sim ") + PHASESYNC_SIM_VERSION);
}
