// The figures more than one study draws (SVG, svg_plot.hpp): joint traces (Fig. 7 and a single
// rollout's), the stick-figure filmstrip (Fig. 8) and the phase-error bands (Fig. 9), and the
// rollout time series they are drawn from (rollouts/<name>.csv, rollout.hpp).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/report/report_vocabulary.hpp"

namespace phasesync_sim {

// A rollout's time series as read back from its CSV (angles in rad, pitch in rad).
struct Series {
  std::vector<double> t, human_phase, x, z, pitch;
  std::vector<JointVector> robot, ref, human;
};
// Reads a rollout CSV; false when the file is missing or empty; throws std::runtime_error naming
// the file when a column is missing.
bool read_series(const std::string& path, Series& s);
// Reads <dir>/rollouts/<name>.csv from the first of `dirs` that has it.
bool find_series(const std::vector<std::string>& dirs, const std::string& name, Series& s);

// Left hip/knee/ankle of robot and delivered reference (and the human when with_human), one row
// of panels per labelled series, over t0..t1 s.
void write_traces(const std::string& path, const std::string& title,
                  const std::vector<std::pair<std::string, Series>>& rows, double t0, double t1,
                  bool with_human);
// Fig. 8: six snapshots over one gait cycle from t_start, the kinematic human reference next to
// the simulated exoskeleton.
void write_fig8(const std::string& path, const Series& s, const TrialSpec& spec,
                const phasesync::MotionBankView<double>& bank, double t_start);

// Fig. 9 with one panel per study: per rule, the mean and 10-90 % band of |phase error| after the
// onset over the non-sham trials.
struct PhaseErrorPanel {
  std::string title;
  const std::vector<TrialRecord>* records = nullptr;
};
void write_fig9(const std::string& path, const std::vector<PhaseErrorPanel>& panels);

}  // namespace phasesync_sim
