#include "phasesync_sim/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "phasesync/circular_phase.hpp"
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/motion_family.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync_sim/svg_plot.hpp"

namespace phasesync_sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "—";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

template <typename T>
void parse_integer(const std::string& s, T& out) {
  if constexpr (std::is_unsigned_v<T>) {
    out = T(std::stoull(s));
  } else {
    out = T(std::stoll(s));
  }
}

// --- trials.csv columns: one table drives both writing and reading -------------------------------
struct Column {
  const char* name;
  std::function<std::string(const TrialRecord&)> get;
  std::function<void(TrialRecord&, const std::string&)> set;
};

#define PS_COL_D(name, member)                                                \
  Column {                                                                    \
    name, [](const TrialRecord& r) { return g17(r.member); },                 \
        [](TrialRecord& r, const std::string& s) { r.member = std::stod(s); } \
  }
#define PS_COL_L(name, member)                                                   \
  Column {                                                                       \
    name, [](const TrialRecord& r) { return std::to_string(r.member); },         \
        [](TrialRecord& r, const std::string& s) { parse_integer(s, r.member); } \
  }
#define PS_COL_B(name, member)                                                    \
  Column {                                                                        \
    name, [](const TrialRecord& r) { return std::string(r.member ? "1" : "0"); }, \
        [](TrialRecord& r, const std::string& s) { r.member = s == "1"; }         \
  }
#define PS_COL_S(name, member)                                     \
  Column {                                                         \
    name, [](const TrialRecord& r) { return r.member; },           \
        [](TrialRecord& r, const std::string& s) { r.member = s; } \
  }
#define PS_COL_WINDOW(prefix, w)                                               \
  PS_COL_L(prefix "_samples", derating.w.samples),                             \
      PS_COL_D(prefix "_phase_mae_deg", derating.w.phase_mae_deg),             \
      PS_COL_D(prefix "_hip_rmse_to_ref_deg", derating.w.hip_rmse_to_ref_deg), \
      PS_COL_D(prefix "_hip_rmse_to_human_deg", derating.w.hip_rmse_to_human_deg)

const std::vector<Column>& columns() {
  static const std::vector<Column> cols = {
      PS_COL_L("index", spec.index),
      PS_COL_L("condition", spec.condition),
      PS_COL_S("name", spec.name),
      PS_COL_S("rule", spec.rule),
      PS_COL_B("sham", spec.sham),
      PS_COL_B("figure", spec.figure),
      PS_COL_L("variant", spec.variant),
      PS_COL_D("cadence", spec.cadence),
      PS_COL_D("cadence_after", spec.cadence_after),
      PS_COL_L("start_frame", spec.start_frame),
      PS_COL_D("start_phase", spec.start_phase),
      PS_COL_D("common_shift", spec.common_shift),
      PS_COL_D("human_offset", spec.human_offset),
      PS_COL_L("seed", spec.seed),
      PS_COL_B("completed", metrics.completed),
      PS_COL_B("fell", metrics.fell),
      PS_COL_D("fall_time_s", metrics.fall_time_s),
      PS_COL_S("fall_reason", metrics.fall_reason),
      PS_COL_L("steps", metrics.steps),
      PS_COL_L("evaluated_steps", metrics.evaluated_steps),
      PS_COL_L("policy_failures", metrics.policy_failures),
      PS_COL_D("phase_mae_deg", metrics.phase_mae_deg),
      PS_COL_D("steady_phase_mae_deg", metrics.steady_phase_mae_deg),
      PS_COL_D("hip_rmse_to_human_deg", metrics.hip_rmse_to_human_deg),
      PS_COL_D("hip_rmse_to_ref_deg", metrics.hip_rmse_to_ref_deg),
      PS_COL_D("ref0to2s_hip_rmse_deg", metrics.ref0to2s_hip_rmse_deg),
      PS_COL_D("knee_rmse_to_ref_deg", metrics.knee_rmse_to_ref_deg),
      PS_COL_D("ankle_rmse_to_ref_deg", metrics.ankle_rmse_to_ref_deg),
      PS_COL_D("hip_correlation", metrics.hip_correlation),
      PS_COL_D("knee_correlation", metrics.knee_correlation),
      PS_COL_D("ankle_correlation", metrics.ankle_correlation),
      PS_COL_D("hip_amplitude_ratio", metrics.hip_amplitude_ratio),
      PS_COL_D("final_lag_cycles", metrics.final_lag_cycles),
      PS_COL_L("onset_jumps", metrics.onset_jumps),
      PS_COL_L("backward_jumps", metrics.backward_jumps),
      PS_COL_D("max_abs_delta", metrics.max_abs_delta),
      PS_COL_D("human_estimate_mae_deg", metrics.human_estimate_mae_deg),
      PS_COL_D("human_estimate_valid_fraction", metrics.human_estimate_valid_fraction),
      PS_COL_D("reconstructed_hip_rmse_deg", metrics.reconstructed_hip_rmse_deg),
      PS_COL_WINDOW("derating_before", before),
      PS_COL_WINDOW("derating_during", during),
      PS_COL_WINDOW("derating_after", after),
      PS_COL_D("derating_pre_level_deg", derating.pre_level_deg),
      PS_COL_D("derating_threshold_deg", derating.threshold_deg),
      PS_COL_D("derating_recovery_time_s", derating.recovery_time_s),
      PS_COL_B("derating_walking_continues", derating.walking_continues),
  };
  return cols;
}

#undef PS_COL_D
#undef PS_COL_L
#undef PS_COL_B
#undef PS_COL_S
#undef PS_COL_WINDOW

std::string config_value(const RunInfo& info, const std::string& key) {
  for (const auto& kv : info.config) {
    if (kv.first == key) return kv.second;
  }
  return "";
}

// --- JSON writer
// ----------------------------------------------------------------------------------
class Json {
 public:
  void open(const std::string& key, char bracket) {
    comma();
    if (!key.empty()) s_ << quote(key) << ": ";
    s_ << bracket;
    first_ = true;
    ++depth_;
  }
  void object(const std::string& key = "") { open(key, '{'); }
  void array(const std::string& key = "") { open(key, '['); }
  void close(char bracket) {
    --depth_;
    s_ << '\n' << std::string(std::size_t(2 * depth_), ' ') << bracket;
    first_ = false;
  }
  void end_object() { close('}'); }
  void end_array() { close(']'); }
  void raw(const std::string& key, const std::string& value) {
    comma();
    if (!key.empty()) s_ << quote(key) << ": ";
    s_ << value;
  }
  void num(const std::string& key, double v) {
    if (!std::isfinite(v)) return raw(key, "null");
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    raw(key, buf);
  }
  void integer(const std::string& key, long v) { raw(key, std::to_string(v)); }
  void boolean(const std::string& key, bool v) { raw(key, v ? "true" : "false"); }
  void str(const std::string& key, const std::string& v) { raw(key, quote(v)); }
  std::string text() const { return s_.str() + "\n"; }

 private:
  void comma() {
    if (depth_ == 0) return;
    if (!first_) s_ << ',';
    s_ << '\n' << std::string(std::size_t(2 * depth_), ' ');
    first_ = false;
  }
  static std::string quote(const std::string& v) {
    std::string out = "\"";
    for (char c : v) {
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (static_cast<unsigned char>(c) < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", c);
        out += buf;
      } else {
        out += c;
      }
    }
    return out + "\"";
  }
  std::ostringstream s_;
  bool first_ = true;
  int depth_ = 0;
};

// --- Aggregation
// ----------------------------------------------------------------------------------
std::vector<std::string> rules_in_order(const std::vector<TrialRecord>& records) {
  std::vector<std::string> rules;
  for (const TrialRecord& r : records) {
    if (std::find(rules.begin(), rules.end(), r.spec.rule) == rules.end()) {
      rules.push_back(r.spec.rule);
    }
  }
  return rules;
}

std::vector<const TrialRecord*> select(const std::vector<TrialRecord>& records,
                                       const std::function<bool(const TrialRecord&)>& keep) {
  std::vector<const TrialRecord*> out;
  for (const TrialRecord& r : records) {
    if (keep(r)) out.push_back(&r);
  }
  return out;
}

double mean_of(const std::vector<const TrialRecord*>& trials,
               const std::function<double(const TrialRecord&)>& f, bool completed_only = true) {
  double sum = 0;
  long n = 0;
  for (const TrialRecord* t : trials) {
    if (completed_only && !t->metrics.completed) continue;
    const double v = f(*t);
    if (!std::isfinite(v)) continue;
    sum += v;
    ++n;
  }
  return n ? sum / double(n) : kNaN;
}

void json_rule(Json& j, const RuleSummary& s, bool full) {
  j.object(s.rule);
  j.integer("trials", s.trials);
  j.integer("completed", s.completed);
  j.integer("falls", s.falls);
  j.num("phase_mae_deg", s.phase_mae_deg);
  j.num("steady_phase_mae_deg", s.steady_phase_mae_deg);
  j.num("hip_rmse_to_human_deg", s.hip_rmse_to_human_deg);
  j.num("hip_rmse_to_ref_deg", s.hip_rmse_to_ref_deg);
  j.num("ref0to2s_hip_rmse_deg", s.ref0to2s_hip_rmse_deg);
  j.num("final_lag_cycles", s.final_lag_cycles);
  j.integer("onset_jumps", s.onset_jumps);
  j.integer("backward_jumps", s.backward_jumps);
  if (std::isfinite(s.human_estimate_mae_deg)) {
    j.num("human_estimate_mae_deg", s.human_estimate_mae_deg);
    j.num("human_estimate_valid_fraction", s.human_estimate_valid_fraction);
    j.num("reconstructed_hip_rmse_deg", s.reconstructed_hip_rmse_deg);
  }
  if (full) {
    j.num("final_lag_abs_cycles", s.final_lag_abs_cycles);
    j.integer("trials_with_onset_jumps", s.trials_with_onset_jumps);
    j.integer("trials_with_backward_jumps", s.trials_with_backward_jumps);
    j.num("knee_rmse_to_ref_deg", s.knee_rmse_to_ref_deg);
    j.num("ankle_rmse_to_ref_deg", s.ankle_rmse_to_ref_deg);
    j.num("hip_correlation", s.hip_correlation);
    j.num("knee_correlation", s.knee_correlation);
    j.num("ankle_correlation", s.ankle_correlation);
    j.num("hip_amplitude_ratio", s.hip_amplitude_ratio);
    j.integer("policy_failures", s.policy_failures);
  }
  j.end_object();
}

// Grid tracking figures of a set of trials (conditions, cadence rows, totals).
void json_tracking(Json& j, const RuleSummary& s) {
  j.integer("trials", s.trials);
  j.integer("completed", s.completed);
  j.num("hip_rmse_deg", s.hip_rmse_to_ref_deg);
  j.num("knee_rmse_deg", s.knee_rmse_to_ref_deg);
  j.num("ankle_rmse_deg", s.ankle_rmse_to_ref_deg);
  j.num("hip_correlation", s.hip_correlation);
  j.num("knee_correlation", s.knee_correlation);
  j.num("ankle_correlation", s.ankle_correlation);
  j.num("hip_amplitude_ratio", s.hip_amplitude_ratio);
}

// Grid cells: one per (variant, cadence) condition.
struct GridCell {
  int variant = 0;
  double cadence = 1.0;
  std::vector<const TrialRecord*> trials;
  RuleSummary s;
};

std::vector<GridCell> grid_cells(const std::vector<TrialRecord>& records) {
  std::map<long, GridCell> cells;
  for (const TrialRecord& r : records) {
    GridCell& c = cells[r.spec.condition];
    c.variant = r.spec.variant;
    c.cadence = r.spec.cadence;
    c.trials.push_back(&r);
  }
  std::vector<GridCell> out;
  for (auto& kv : cells) {
    kv.second.s = summarize(kv.second.trials.front()->spec.rule, kv.second.trials);
    out.push_back(kv.second);
  }
  return out;
}

struct CadenceRow {
  double cadence;
  RuleSummary s;
};
std::vector<CadenceRow> grid_by_cadence(const std::vector<TrialRecord>& records) {
  std::vector<CadenceRow> rows;
  for (double c : phasesync::paper::kEvaluationCadences) {
    auto trials = select(records, [c](const TrialRecord& r) { return r.spec.cadence == c; });
    if (!trials.empty()) rows.push_back({c, summarize(trials.front()->spec.rule, trials)});
  }
  return rows;
}

double cycle_hz(double cadence) {
  return cadence * phasesync::paper::kFrameRateHz / phasesync::paper::kFramesPerCycle;
}

// Paired comparison of two rules on the same conditions (reacquisition).
struct Paired {
  long pairs = 0, phase_improved = 0, human_hip_improved = 0, both_improved = 0, ref02_improved = 0;
};
Paired paired(const std::vector<TrialRecord>& records, const std::string& a, const std::string& b) {
  std::map<long, const TrialRecord*> ra, rb;
  for (const TrialRecord& r : records) {
    if (r.spec.sham) continue;
    if (r.spec.rule == a) ra[r.spec.condition] = &r;
    if (r.spec.rule == b) rb[r.spec.condition] = &r;
  }
  Paired p;
  for (const auto& kv : ra) {
    auto it = rb.find(kv.first);
    if (it == rb.end()) continue;
    const RolloutMetrics& x = kv.second->metrics;
    const RolloutMetrics& y = it->second->metrics;
    ++p.pairs;
    const bool ph = x.phase_mae_deg < y.phase_mae_deg;
    const bool hh = x.hip_rmse_to_human_deg < y.hip_rmse_to_human_deg;
    p.phase_improved += ph;
    p.human_hip_improved += hh;
    p.both_improved += ph && hh;
    p.ref02_improved += x.ref0to2s_hip_rmse_deg < y.ref0to2s_hip_rmse_deg;
  }
  return p;
}

double reduction_pct(double from, double to) {
  return from != 0 && std::isfinite(from) && std::isfinite(to) ? 100.0 * (from - to) / from : kNaN;
}

// --- Rollout time series (read back from rollouts/<name>.csv) ------------------------------------
struct Series {
  std::vector<double> t, human_phase, x, z, pitch;
  std::vector<JointVector> robot, ref, human;
};

bool read_series(const std::string& path, Series& s) {
  std::ifstream f(path);
  if (!f) return false;
  std::string line;
  if (!std::getline(f, line)) return false;
  const std::vector<std::string> head = split_csv(line);
  auto col = [&](const std::string& name) {
    for (std::size_t i = 0; i < head.size(); ++i) {
      if (head[i] == name) return int(i);
    }
    throw std::runtime_error(path + ": no column " + name);
  };
  const int ct = col("time_s"), ch = col("human_phase"), cx = col("torso_x_m"),
            cz = col("torso_z_m"), cp = col("torso_pitch_deg");
  int cj[3][phasesync::kNumJoints];
  const char* kinds[3] = {"robot_", "ref_", "human_"};
  for (int k = 0; k < 3; ++k) {
    for (int j = 0; j < phasesync::kNumJoints; ++j) {
      cj[k][j] = col(std::string(kinds[k]) + phasesync::joint_name(j) + "_deg");
    }
  }
  const double d2r = kPi / 180.0;
  while (std::getline(f, line)) {
    const std::vector<std::string> v = split_csv(line);
    if (v.size() < head.size()) continue;
    s.t.push_back(std::stod(v[std::size_t(ct)]));
    s.human_phase.push_back(std::stod(v[std::size_t(ch)]));
    s.x.push_back(std::stod(v[std::size_t(cx)]));
    s.z.push_back(std::stod(v[std::size_t(cz)]));
    s.pitch.push_back(std::stod(v[std::size_t(cp)]) * d2r);
    JointVector q[3];
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < phasesync::kNumJoints; ++j)
        q[k][j] = std::stod(v[std::size_t(cj[k][j])]) * d2r;
    }
    s.robot.push_back(q[0]);
    s.ref.push_back(q[1]);
    s.human.push_back(q[2]);
  }
  return !s.t.empty();
}

bool find_series(const std::vector<std::string>& dirs, const std::string& name, Series& s) {
  for (const std::string& d : dirs) {
    if (read_series(d + "/rollouts/" + name + ".csv", s)) return true;
  }
  return false;
}

// --- Figures
// --------------------------------------------------------------------------------------
using svg::Axes;
using svg::Document;

std::string scales_label(int variant) {
  const auto& v = phasesync::kPaperVariantDesign[variant];
  char buf[64];
  std::snprintf(buf, sizeof buf, "%d: %.3f/%.3f/%.3f", variant, v.hip_scale, v.knee_scale,
                v.ankle_scale);
  return buf;
}

void write_fig6(const std::string& path, const std::vector<GridCell>& cells) {
  const int nv = phasesync::paper::kNumAmplitudeVariants, nc = 7;
  const double cw = 62, chh = 24, left = 150, top = 60;
  Document doc(left + nc * cw + 110, top + nv * chh + 70);
  double vmin = 1e9, vmax = -1e9;
  for (const GridCell& c : cells) {
    if (std::isfinite(c.s.hip_rmse_to_ref_deg)) {
      vmin = std::min(vmin, c.s.hip_rmse_to_ref_deg);
      vmax = std::max(vmax, c.s.hip_rmse_to_ref_deg);
    }
  }
  if (!(vmax > vmin)) {
    vmin = std::isfinite(vmin) && vmin < 1e8 ? vmin - 0.5 : 0.0;
    vmax = vmin + 1.0;
  }
  doc.text(doc.width() / 2, 22, "Fig. 6  Amplitude-frequency grid: bilateral hip RMSE (deg)", 13,
           "middle", 0, true);
  doc.text(doc.width() / 2, 38, "mean over completed starts; grey: no completed start", 10,
           "middle");
  for (int k = 0; k < nc; ++k) {
    const double c = phasesync::paper::kEvaluationCadences[k];
    doc.text(left + (k + 0.5) * cw, top - 6, svg::tick_label(c, 0.01) + "x", 10, "middle");
  }
  doc.text(left + nc * cw / 2, top + nv * chh + 36, "cadence scale", 11, "middle");
  doc.text(14, top + nv * chh / 2, "variant: hip/knee/ankle scales", 11, "middle", -90);
  for (int v = 0; v < nv; ++v) {
    doc.text(left - 6, top + (v + 0.5) * chh + 4, scales_label(v), 10, "end");
  }
  for (const GridCell& c : cells) {
    int k = 0;
    while (k < nc && phasesync::paper::kEvaluationCadences[k] != c.cadence) ++k;
    if (k == nc || c.variant < 0 || c.variant >= nv) continue;
    const double val = c.s.hip_rmse_to_ref_deg;
    const double t = (val - vmin) / (vmax - vmin);
    const svg::Color fill = std::isfinite(val) ? svg::viridis(t) : svg::kLightGrey;
    const svg::Color edge = svg::kWhite;
    doc.rect(left + k * cw, top + c.variant * chh, cw, chh, fill, 1.0, &edge, 1.0);
    const bool dark = std::isfinite(t) && t < 0.6;
    std::string label = fixed(val, 2);
    if (c.s.completed < c.s.trials)
      label += " (" + std::to_string(c.s.completed) + "/" + std::to_string(c.s.trials) + ")";
    doc.text(left + (k + 0.5) * cw, top + (c.variant + 0.5) * chh + 4, label, 9, "middle", 0, false,
             dark ? svg::kWhite : svg::kBlack);
  }
  svg::colorbar(doc, left + nc * cw + 18, top, 16, nv * chh, vmin, vmax, "hip RMSE (deg)");
  doc.save(path);
}

// Figs. 7 (traces) of up to three trials: rows = settings, columns = hip/knee/ankle (left side).
void write_traces(const std::string& path, const std::string& title,
                  const std::vector<std::pair<std::string, Series>>& rows, double t0, double t1,
                  bool with_human) {
  const double pw = 280, ph = 150, left = 70, top = 60, gapx = 70, gapy = 70;
  Document doc(left + 3 * (pw + gapx), top + double(rows.size()) * (ph + gapy) + 10);
  doc.text(doc.width() / 2, 22, title, 13, "middle", 0, true);
  const char* names[3] = {"hip", "knee", "ankle"};
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const Series& s = rows[r].second;
    for (int g = 0; g < 3; ++g) {
      const int j = phasesync::joint_index(phasesync::JointGroup(g), phasesync::Side::Left);
      std::vector<double> t, yr, yf, yh;
      double lo = 1e9, hi = -1e9;
      for (std::size_t i = 0; i < s.t.size(); ++i) {
        if (s.t[i] < t0 || s.t[i] > t1) continue;
        t.push_back(s.t[i]);
        yr.push_back(s.robot[i][j] * 180.0 / kPi);
        yf.push_back(s.ref[i][j] * 180.0 / kPi);
        yh.push_back(s.human[i][j] * 180.0 / kPi);
        for (double y : {yr.back(), yf.back(), with_human ? yh.back() : yf.back()}) {
          lo = std::min(lo, y);
          hi = std::max(hi, y);
        }
      }
      if (t.size() < 2) continue;
      const double pad = 0.08 * (hi - lo) + 1.0;
      Axes ax;
      ax.left = left + g * (pw + gapx);
      ax.top = top + double(r) * (ph + gapy);
      ax.width = pw;
      ax.height = ph;
      ax.x0 = t.front();
      ax.x1 = t.back();
      ax.y0 = lo - pad;
      ax.y1 = hi + pad;
      ax.draw(doc, "time (s)", std::string("left ") + names[g] + " (deg)",
              rows[r].first + " - " + names[g]);
      if (with_human) ax.line(doc, t, yh, svg::palette(2), 1.2, "2,2");
      ax.line(doc, t, yf, svg::palette(1), 1.5, "5,3");
      ax.line(doc, t, yr, svg::palette(0), 1.8);
      std::vector<std::pair<std::string, svg::Color>> legend = {{"robot", svg::palette(0)},
                                                                {"delivered ref", svg::palette(1)}};
      if (with_human) legend.push_back({"human", svg::palette(2)});
      if (g == 0) ax.legend(doc, legend);
    }
  }
  doc.save(path);
}

// Stick figure points (sagittal x, z) of the seven bodies: torso top, hip, knees, ankles, heels,
// toes, from forward kinematics.
struct Stick {
  double torso_top[2], hip[2], knee[2][2], ankle[2][2], heel[2][2], toe[2][2];
};

Stick stick_figure(const Model& model, const RootState& root, const JointVector& q) {
  BodyStates b;
  phasesync::forward_kinematics(model, root, q, JointVector::Zero().eval(), b);
  Stick s;
  const double torso_len = 0.45;
  s.hip[0] = root.x_m;
  s.hip[1] = root.z_m;
  // Torso axis: +z of the torso frame, pitched about +y.
  const Vec3 up = b[0].orientation * Vec3(0, 0, torso_len);
  s.torso_top[0] = root.x_m + up.x();
  s.torso_top[1] = root.z_m + up.z();
  for (int side = 0; side < 2; ++side) {
    const BodyState& shank = b[std::size_t(
        phasesync::index(side == 0 ? phasesync::Body::LeftShank : phasesync::Body::RightShank))];
    const BodyState& foot = b[std::size_t(
        phasesync::index(side == 0 ? phasesync::Body::LeftFoot : phasesync::Body::RightFoot))];
    s.knee[side][0] = shank.position_m.x();
    s.knee[side][1] = shank.position_m.z();
    s.ankle[side][0] = foot.position_m.x();
    s.ankle[side][1] = foot.position_m.z();
    const Vec3 heel = phasesync::pad_center_world(model, foot, 0);
    const Vec3 toe = phasesync::pad_center_world(model, foot, 4);
    s.heel[side][0] = heel.x();
    s.heel[side][1] = heel.z() - model.pad_radius_m;
    s.toe[side][0] = toe.x();
    s.toe[side][1] = toe.z() - model.pad_radius_m;
  }
  return s;
}

void draw_stick(Document& doc, const Stick& s, double ox, double oz, double scale, double cx,
                double ground_y, svg::Color far_side, svg::Color near_side) {
  auto P = [&](const double* p) {
    return std::make_pair(cx + (p[0] - ox) * scale, ground_y - (p[1] - oz) * scale);
  };
  for (int side = 1; side >= 0; --side) {  // right leg behind, left in front
    const svg::Color c = side == 0 ? near_side : far_side;
    doc.polyline({P(s.hip), P(s.knee[side]), P(s.ankle[side]), P(s.heel[side]), P(s.toe[side]),
                  P(s.ankle[side])},
                 c, 3.0);
  }
  doc.polyline({P(s.hip), P(s.torso_top)}, svg::kBlack, 4.0);
  const auto h = P(s.torso_top);
  doc.circle(h.first, h.second - 9, 8, svg::kGrey);
}

void write_fig8(const std::string& path, const Series& s, const TrialSpec& spec,
                const phasesync::MotionBankView<double>& bank, double t_start) {
  const Model model;
  const int n = bank.frames_per_cycle();
  const double period = 1.0 / (spec.cadence_after * bank.nominal_cycle_frequency_hz());
  const int snaps = 6;
  const double pw = 230, ph = 300, scale = 175;
  Document doc(pw * snaps + 20, ph + 90);
  doc.text(doc.width() / 2, 22,
           "Fig. 8  Kinematic human reference (left, grey) and simulated exoskeleton (right) at "
           "matched times",
           13, "middle", 0, true);
  const char* tags[snaps] = {"(a)", "(b)", "(c)", "(d)", "(e)", "(f)"};
  for (int k = 0; k < snaps; ++k) {
    const double t = t_start + k * period / snaps;
    std::size_t i = 0;
    while (i + 1 < s.t.size() && s.t[i] < t - 1e-9) ++i;
    phasesync::ReferenceFrame<double> f;
    phasesync::query_frame(bank, spec.variant,
                           phasesync::PhaseCursor<double>::from_phase(s.human_phase[i], n),
                           spec.cadence_after, f);
    const RootState human_root = root_state_from_torso(f.bodies[0]);
    const Stick human = stick_figure(model, human_root, f.joint_position_rad);
    RootState robot_root;
    robot_root.x_m = s.x[i];
    robot_root.z_m = s.z[i];
    robot_root.pitch_rad = s.pitch[i];
    const Stick robot = stick_figure(model, robot_root, s.robot[i]);
    const double x0 = 10 + k * pw;
    const double ground = 40 + ph;
    const svg::Color frame = svg::kLightGrey;
    doc.rect(x0 + 4, 40, pw - 8, ph + 10, svg::kWhite, 1.0, &frame, 1.0);
    doc.line(x0 + 8, ground, x0 + pw - 8, ground, svg::kGrey, 1.5);
    draw_stick(doc, human, human_root.x_m, 0.0, scale, x0 + pw * 0.37, ground, svg::kGrey,
               svg::Color{90, 90, 90});
    draw_stick(doc, robot, robot_root.x_m, 0.0, scale, x0 + pw * 0.72, ground, svg::palette(3),
               svg::palette(0));
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s t = %.2f s, phase %.2f", tags[k], s.t[i], s.human_phase[i]);
    doc.text(x0 + pw / 2, ground + 22, buf, 11, "middle");
  }
  doc.text(doc.width() / 2, ph + 82,
           "left leg dark / blue, right leg light / orange; each figure drawn relative to its own "
           "hip x; ground z = 0",
           10, "middle");
  doc.save(path);
}

// Fig. 9 statistics: per rule, mean and 10th/90th percentiles of |phase error| vs time.
struct Band {
  std::vector<double> t, mean, p10, p90;
};
Band phase_band(const std::vector<const TrialRecord*>& trials) {
  Band b;
  std::size_t len = 0;
  for (const TrialRecord* r : trials) len = std::max(len, r->phase_error_curve_deg.size());
  std::vector<double> v;
  for (std::size_t k = 0; k < len; ++k) {
    v.clear();
    for (const TrialRecord* r : trials) {
      if (k < r->phase_error_curve_deg.size() && std::isfinite(r->phase_error_curve_deg[k])) {
        v.push_back(r->phase_error_curve_deg[k]);
      }
    }
    b.t.push_back(double(k) * kControlDt);
    if (v.empty()) {
      b.mean.push_back(kNaN);
      b.p10.push_back(kNaN);
      b.p90.push_back(kNaN);
      continue;
    }
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (double x : v) sum += x;
    b.mean.push_back(sum / double(v.size()));
    auto pct = [&](double p) {  // linear interpolation between order statistics
      const double pos = p * double(v.size() - 1);
      const std::size_t lo = std::size_t(std::floor(pos));
      const std::size_t hi = std::min(v.size() - 1, lo + 1);
      return v[lo] + (v[hi] - v[lo]) * (pos - double(lo));
    };
    b.p10.push_back(pct(0.10));
    b.p90.push_back(pct(0.90));
  }
  return b;
}

svg::Color rule_color(const std::string& rule) {
  if (rule == "FC") return svg::palette(7);
  if (rule == "FC-reset") return svg::palette(3);
  if (rule == "RRC") return svg::palette(1);
  if (rule == "HCA") return svg::palette(0);
  return svg::palette(4);
}

std::string rule_title(Evaluation kind, const std::string& rule) {
  if (kind == Evaluation::Reacquisition && rule == "FC") return "FC cont.";
  return rule;
}

// --- Markdown tables ----------------------------------------------------------------------------
std::string harness_note(const RunInfo& info) {
  const bool harness = config_value(info, "harness") == "true";
  const bool feed = config_value(info, "policy") == "feed-through";
  std::string s = "Policy `" + config_value(info, "policy") + "`, " +
                  (harness ? "harness (test rig)" : "free mode") + ", seed " +
                  config_value(info, "seed") + ".";
  const std::string human = config_value(info, "human_phase");
  if (!human.empty()) s += " Human phase given to the rules: " + human + ".";
  if (feed) {
    s += harness ? " Feed-through in the harness is a rig check of the protocol, not walking: the "
                   "harness carries the body and the robot plays the delivered reference."
                 : " The feed-through policy has no balance of its own: free-mode numbers with it "
                   "are not the paper's walking policy.";
  }
  return s + "\n";
}

void table_row(std::ostringstream& md, const std::string& metric,
               const std::vector<std::string>& cells, const std::string& paper) {
  md << "| " << metric;
  for (const std::string& c : cells) md << " | " << c;
  md << " | " << paper << " |\n";
}

std::string timing_table(const RunInfo& info, const std::vector<TrialRecord>& records) {
  const bool reacq = info.kind == Evaluation::Reacquisition;
  std::ostringstream md;
  std::vector<std::string> rules = rules_in_order(records);
  std::vector<RuleSummary> sums;
  for (const std::string& r : rules) {
    sums.push_back(summarize(r, select(records, [&](const TrialRecord& t) {
                               return t.spec.rule == r && !t.spec.sham;
                             })));
  }
  md << (reacq ? "# Table V. Phase reacquisition in initially misaligned clocks\n\n"
               : "# Table IV. Human-clock consistency in initially coincident clocks\n\n");
  md << harness_note(info) << "\n";
  md << "| Metric";
  for (const std::string& r : rules) md << " | " << rule_title(info.kind, r);
  md << (reacq ? " | Paper (FC cont. / FC reset / HCA) |\n" : " | Paper (FC / RRC / HCA) |\n");
  md << "|---";
  for (std::size_t i = 0; i <= rules.size(); ++i) md << "|---";
  md << "|\n";
  auto cells = [&](const std::function<std::string(const RuleSummary&)>& f) {
    std::vector<std::string> c;
    for (const RuleSummary& s : sums) c.push_back(f(s));
    return c;
  };
  table_row(md, "Human-clock phase MAE (°)",
            cells([](const RuleSummary& s) { return fixed(s.phase_mae_deg, 2); }),
            reacq ? "72.02 / 9.70 / 13.90" : "9.74 / 95.55 / 10.99");
  if (reacq) {
    table_row(md, "Steady human phase MAE (°)",
              cells([](const RuleSummary& s) { return fixed(s.steady_phase_mae_deg, 2); }),
              "72.02 / 9.35 / 10.98");
  }
  table_row(md, "Hip RMSE to human (°)",
            cells([](const RuleSummary& s) { return fixed(s.hip_rmse_to_human_deg, 2); }),
            reacq ? "10.29 / 3.39 / 4.00" : "3.37 / 13.00 / 3.44");
  if (reacq) {
    table_row(md, "0–2 s hip RMSE to ref. (°)",
              cells([](const RuleSummary& s) { return fixed(s.ref0to2s_hip_rmse_deg, 2); }),
              "3.29 / 4.23 / 3.27");
    table_row(md, "Onset jumps / backward jumps", cells([](const RuleSummary& s) {
                return std::to_string(s.trials_with_onset_jumps) + " / " +
                       std::to_string(s.trials_with_backward_jumps);
              }),
              "0 / 0, 80 / 40, 0 / 0");
  } else {
    table_row(md, "Hip RMSE to delivered ref. (°)",
              cells([](const RuleSummary& s) { return fixed(s.hip_rmse_to_ref_deg, 2); }),
              "3.37 / 3.36 / 3.42");
    table_row(md, "Mean final reference lag (cycle)",
              cells([](const RuleSummary& s) { return fixed(s.final_lag_cycles, 3); }),
              "0.000 / 0.905 / 0.018");
  }
  table_row(md, "Completed / falls", cells([](const RuleSummary& s) {
              return std::to_string(s.completed) + " / " + std::to_string(s.falls);
            }),
            reacq ? "80 / 0 each" : "40 / 0 each");
  if (!sums.empty() && std::isfinite(sums.front().human_estimate_mae_deg)) {
    table_row(md, "Estimated phi_h MAE to true (°)",
              cells([](const RuleSummary& s) { return fixed(s.human_estimate_mae_deg, 2); }), "–");
    table_row(md, "Estimate valid (share of steps)",
              cells([](const RuleSummary& s) { return fixed(s.human_estimate_valid_fraction, 3); }),
              "–");
    table_row(md, "Reconstructed hip RMSE (°)",
              cells([](const RuleSummary& s) { return fixed(s.reconstructed_hip_rmse_deg, 2); }),
              "5.03 (Table I)");
  }
  md << "\nTrials per rule: " << (sums.empty() ? 0 : sums.front().trials)
     << (reacq ? " matched conditions (paper: 80)" : " (paper: 40)") << ".";
  md << " Jumps count trials with at least one cursor jump after the onset.\n";

  auto find = [&](const std::string& r) -> const RuleSummary* {
    for (const RuleSummary& s : sums) {
      if (s.rule == r) return &s;
    }
    return nullptr;
  };
  const RuleSummary* hca = find("HCA");
  if (!reacq && hca && find("RRC")) {
    md << "\nHCA vs RRC: phase MAE reduced by "
       << fixed(reduction_pct(find("RRC")->phase_mae_deg, hca->phase_mae_deg), 1)
       << " % (paper 88.5 %).\n";
  }
  if (reacq && hca) {
    if (const RuleSummary* fc = find("FC")) {
      const Paired p = paired(records, "HCA", "FC");
      md << "\nHCA vs FC cont.: phase MAE reduced by "
         << fixed(reduction_pct(fc->phase_mae_deg, hca->phase_mae_deg), 1)
         << " % (paper 80.7 %), steady MAE by "
         << fixed(reduction_pct(fc->steady_phase_mae_deg, hca->steady_phase_mae_deg), 1)
         << " % (paper 84.8 %); " << p.both_improved << "/" << p.pairs
         << " pairs improve in both phase MAE and hip RMSE to human (paper 80/80).\n";
    }
    if (const RuleSummary* reset = find("FC-reset")) {
      const Paired p = paired(records, "HCA", "FC-reset");
      md << "\nHCA vs FC reset: 0–2 s hip RMSE to ref. reduced by "
         << fixed(reduction_pct(reset->ref0to2s_hip_rmse_deg, hca->ref0to2s_hip_rmse_deg), 1)
         << " % (paper 22.7 %); " << p.ref02_improved << "/" << p.pairs
         << " pairs improve (paper 69/80).\n";
    }
    std::vector<RuleSummary> shams;
    for (const std::string& r : rules) {
      auto t =
          select(records, [&](const TrialRecord& x) { return x.spec.rule == r && x.spec.sham; });
      if (!t.empty()) shams.push_back(summarize(r, t));
    }
    if (!shams.empty()) {
      md << "\n## Zero-offset shams (not in the table above)\n\n| Metric";
      for (const RuleSummary& s : shams) md << " | " << rule_title(info.kind, s.rule);
      md << " |\n|---";
      for (std::size_t i = 0; i < shams.size(); ++i) md << "|---";
      md << "|\n";
      auto row = [&](const std::string& name,
                     const std::function<std::string(const RuleSummary&)>& f) {
        md << "| " << name;
        for (const RuleSummary& s : shams) md << " | " << f(s);
        md << " |\n";
      };
      row("Trials", [](const RuleSummary& s) { return std::to_string(s.trials); });
      row("Phase MAE (°)", [](const RuleSummary& s) { return fixed(s.phase_mae_deg, 2); });
      row("Steady MAE (°)", [](const RuleSummary& s) { return fixed(s.steady_phase_mae_deg, 2); });
      row("Hip RMSE to human (°)",
          [](const RuleSummary& s) { return fixed(s.hip_rmse_to_human_deg, 2); });
      row("0–2 s hip RMSE to ref. (°)",
          [](const RuleSummary& s) { return fixed(s.ref0to2s_hip_rmse_deg, 2); });
      row("Onset jumps",
          [](const RuleSummary& s) { return std::to_string(s.trials_with_onset_jumps); });
      row("Completed / falls", [](const RuleSummary& s) {
        return std::to_string(s.completed) + " / " + std::to_string(s.falls);
      });
    }
  }
  return md.str();
}

struct PaperGridRow {
  const char* done;
  double hip, knee, ankle;
};
constexpr PaperGridRow kPaperTable3[7] = {{"51/51", 3.25, 6.10, 6.14}, {"51/51", 3.15, 5.97, 6.11},
                                          {"51/51", 3.12, 6.06, 6.02}, {"51/51", 3.36, 6.38, 5.99},
                                          {"51/51", 3.75, 6.55, 5.87}, {"51/51", 4.29, 6.61, 5.72},
                                          {"50/51", 4.73, 6.68, 5.67}};

std::string grid_table(const RunInfo& info, const std::vector<TrialRecord>& records) {
  std::ostringstream md;
  md << "# Table III. Tracking across the commanded frequency grid\n\n" << harness_note(info);
  md << "\nRule " << config_value(info, "rules") << ", b = " << config_value(info, "bound")
     << "; RMSE and correlation: robot vs delivered reference, both sides, completed trials, "
        "statistics from t = 1 s.\n\n";
  md << "| Scale | Cycle Hz | Done | Hip RMSE ° | Knee RMSE ° | Ankle RMSE ° | Hip corr. | Hip "
        "amp. ratio | Paper (done, hip/knee/ankle) |\n";
  md << "|---|---|---|---|---|---|---|---|---|\n";
  const std::vector<CadenceRow> rows = grid_by_cadence(records);
  for (const CadenceRow& r : rows) {
    int k = 0;
    while (k < 7 && phasesync::paper::kEvaluationCadences[k] != r.cadence) ++k;
    const PaperGridRow& p = kPaperTable3[k < 7 ? k : 0];
    md << "| " << fixed(r.cadence, 2) << " | " << fixed(cycle_hz(r.cadence), 3) << " | "
       << r.s.completed << "/" << r.s.trials << " | " << fixed(r.s.hip_rmse_to_ref_deg, 2) << " | "
       << fixed(r.s.knee_rmse_to_ref_deg, 2) << " | " << fixed(r.s.ankle_rmse_to_ref_deg, 2)
       << " | " << fixed(r.s.hip_correlation, 3) << " | " << fixed(r.s.hip_amplitude_ratio, 2)
       << " | " << p.done << ", " << fixed(p.hip, 2) << "/" << fixed(p.knee, 2) << "/"
       << fixed(p.ankle, 2) << " |\n";
  }
  std::vector<const TrialRecord*> all;
  for (const TrialRecord& r : records) all.push_back(&r);
  const RuleSummary tot = summarize("all", all);
  md << "| All | — | " << tot.completed << "/" << tot.trials << " | "
     << fixed(tot.hip_rmse_to_ref_deg, 2) << " | " << fixed(tot.knee_rmse_to_ref_deg, 2) << " | "
     << fixed(tot.ankle_rmse_to_ref_deg, 2) << " | " << fixed(tot.hip_correlation, 3) << " | "
     << fixed(tot.hip_amplitude_ratio, 2) << " | 356/357, 3.66/6.33/5.93 |\n";
  const std::vector<GridCell> cells = grid_cells(records);
  double lo = kNaN, hi = kNaN, clo = kNaN, chi = kNaN;
  for (const GridCell& c : cells) {
    if (!std::isfinite(c.s.hip_rmse_to_ref_deg)) continue;
    lo = std::isfinite(lo) ? std::min(lo, c.s.hip_rmse_to_ref_deg) : c.s.hip_rmse_to_ref_deg;
    hi = std::isfinite(hi) ? std::max(hi, c.s.hip_rmse_to_ref_deg) : c.s.hip_rmse_to_ref_deg;
    clo = std::isfinite(clo) ? std::min(clo, c.s.hip_correlation) : c.s.hip_correlation;
    chi = std::isfinite(chi) ? std::max(chi, c.s.hip_correlation) : c.s.hip_correlation;
  }
  md << "\nHip correlation " << fixed(tot.hip_correlation, 3) << " (paper 0.953), knee "
     << fixed(tot.knee_correlation, 3) << " (paper 0.272), ankle "
     << fixed(tot.ankle_correlation, 3) << ". Condition-wise hip RMSE spans " << fixed(lo, 2) << "–"
     << fixed(hi, 2) << "° (paper 2.59–5.68°), hip correlation " << fixed(clo, 3) << "–"
     << fixed(chi, 3) << " (paper 0.917–0.973).\n";
  md << "\nVariant 0 by cadence (hip RMSE °, amplitude ratio): ";
  for (const GridCell& c : cells) {
    if (c.variant != 0) continue;
    md << fixed(c.cadence, 2) << "x " << fixed(c.s.hip_rmse_to_ref_deg, 2) << "/"
       << fixed(c.s.hip_amplitude_ratio, 2) << "; ";
  }
  md << "(paper 0.50x 3.23/0.84, 1.00x 3.34, 1.60x 4.63/0.71).\n";
  md << "\nACC-held-out IDs 13–16: ";
  auto held = select(records, [](const TrialRecord& r) { return r.spec.variant >= 13; });
  const RuleSummary h = summarize("held", held);
  md << h.completed << "/" << h.trials << " completed (paper 84/84).\n";
  md << "\nTerminations:";
  bool any = false;
  for (const TrialRecord& r : records) {
    if (r.metrics.completed) continue;
    any = true;
    md << "\n- variant " << r.spec.variant << " (" << scales_label(r.spec.variant) << "), "
       << fixed(r.spec.cadence, 2) << "x, start frame " << r.spec.start_frame << ": "
       << r.metrics.fall_reason << " at " << fixed(r.metrics.fall_time_s, 2) << " s";
  }
  md << (any ? "\n" : " none.\n");
  md << "\nPer-condition results (variant × cadence, mean over completed starts) are in "
        "summary.json (`grid.conditions`); the heatmap is fig6_grid_heatmap.svg.\n";
  return md.str();
}

std::string derating_table(const RunInfo& info, const std::vector<TrialRecord>& records) {
  std::ostringstream md;
  md << "# Actuator derating\n\n" << harness_note(info);
  md << "\nTorque capability of joints `" << config_value(info, "derating_joints") << "` scaled to "
     << config_value(info, "derating_scale")
     << " from t = " << config_value(info, "derating_start_s") << " s to "
     << config_value(info, "derating_end_s")
     << " s (warm-up 2 s, onset at 2 s). Windows: before = the 5 s before the drop (from the "
        "onset), during, after = drop end to the end of the run. Recovery: first time after the "
        "drop's end when the trailing 1-s hip RMSE to ref returns within max(110 %, +1°) of the "
        "before level.\n\n";
  md << "| Rule | Trials | Walking continues | Phase MAE before/during/after (°) | Hip RMSE to ref "
        "before/during/after (°) | Hip RMSE to human before/during/after (°) | Recovered | Mean "
        "recovery (s) |\n|---|---|---|---|---|---|---|---|\n";
  for (const std::string& rule : rules_in_order(records)) {
    auto t = select(records, [&](const TrialRecord& r) { return r.spec.rule == rule; });
    long walking = 0, recovered = 0;
    double rec_sum = 0;
    for (const TrialRecord* r : t) {
      walking += r->derating.walking_continues;
      if (r->derating.recovery_time_s >= 0) {
        ++recovered;
        rec_sum += r->derating.recovery_time_s;
      }
    }
    auto three = [&](const std::function<double(const TrialRecord&)>& f0,
                     const std::function<double(const TrialRecord&)>& f1,
                     const std::function<double(const TrialRecord&)>& f2) {
      return fixed(mean_of(t, f0, false), 2) + " / " + fixed(mean_of(t, f1, false), 2) + " / " +
             fixed(mean_of(t, f2, false), 2);
    };
    md << "| " << rule << " | " << t.size() << " | " << walking << "/" << t.size() << " | "
       << three([](const TrialRecord& r) { return r.derating.before.phase_mae_deg; },
                [](const TrialRecord& r) { return r.derating.during.phase_mae_deg; },
                [](const TrialRecord& r) { return r.derating.after.phase_mae_deg; })
       << " | "
       << three([](const TrialRecord& r) { return r.derating.before.hip_rmse_to_ref_deg; },
                [](const TrialRecord& r) { return r.derating.during.hip_rmse_to_ref_deg; },
                [](const TrialRecord& r) { return r.derating.after.hip_rmse_to_ref_deg; })
       << " | "
       << three([](const TrialRecord& r) { return r.derating.before.hip_rmse_to_human_deg; },
                [](const TrialRecord& r) { return r.derating.during.hip_rmse_to_human_deg; },
                [](const TrialRecord& r) { return r.derating.after.hip_rmse_to_human_deg; })
       << " | " << recovered << "/" << t.size() << " | "
       << (recovered ? fixed(rec_sum / double(recovered), 2) : std::string("—")) << " |\n";
  }
  md << "\nThe paper's supplement reports that derating confirms continued walking but not a "
        "uniform accuracy or recovery gain; it gives no figures to compare.\n";
  return md.str();
}

std::string rollout_table(const RunInfo& info, const std::vector<TrialRecord>& records) {
  std::ostringstream md;
  md << "# Single rollout\n\n" << harness_note(info) << "\n| Metric | Value |\n|---|---|\n";
  for (const TrialRecord& r : records) {
    const RolloutMetrics& m = r.metrics;
    md << "| Rule | " << r.spec.rule << " |\n| Completed | " << (m.completed ? "yes" : "no")
       << (m.fell ? " (" + m.fall_reason + " at " + fixed(m.fall_time_s, 2) + " s)" : "")
       << " |\n| Phase MAE (°) | " << fixed(m.phase_mae_deg, 2) << " |\n| Steady phase MAE (°) | "
       << fixed(m.steady_phase_mae_deg, 2) << " |\n| Hip RMSE to human (°) | "
       << fixed(m.hip_rmse_to_human_deg, 2) << " |\n| Hip RMSE to ref (°) | "
       << fixed(m.hip_rmse_to_ref_deg, 2) << " |\n| Knee / ankle RMSE to ref (°) | "
       << fixed(m.knee_rmse_to_ref_deg, 2) << " / " << fixed(m.ankle_rmse_to_ref_deg, 2)
       << " |\n| 0–2 s hip RMSE to ref (°) | " << fixed(m.ref0to2s_hip_rmse_deg, 2)
       << " |\n| Final lag (cycles) | " << fixed(m.final_lag_cycles, 3)
       << " |\n| Onset / backward jumps | " << m.onset_jumps << " / " << m.backward_jumps << " |\n";
    if (std::isfinite(m.human_estimate_mae_deg)) {
      md << "| Estimated phi_h MAE to true (°) | " << fixed(m.human_estimate_mae_deg, 2)
         << " |\n| Estimate valid (share of steps) | " << fixed(m.human_estimate_valid_fraction, 3)
         << " |\n| Reconstructed hip RMSE (°) | " << fixed(m.reconstructed_hip_rmse_deg, 2)
         << " |\n";
    }
    md << "| Time series | rollouts/" << r.spec.name << ".csv |\n";
  }
  return md.str();
}

}  // namespace

RuleSummary summarize(const std::string& rule, const std::vector<const TrialRecord*>& trials) {
  RuleSummary s;
  s.rule = rule;
  for (const TrialRecord* t : trials) {
    const RolloutMetrics& m = t->metrics;
    ++s.trials;
    s.completed += m.completed;
    s.falls += m.fell;
    s.policy_failures += m.policy_failures;
    s.onset_jumps += m.onset_jumps;
    s.backward_jumps += m.backward_jumps;
    s.trials_with_onset_jumps += m.onset_jumps > 0;
    s.trials_with_backward_jumps += m.backward_jumps > 0;
  }
  auto mean = [&](double RolloutMetrics::*field) {
    return mean_of(trials, [field](const TrialRecord& r) { return r.metrics.*field; });
  };
  s.phase_mae_deg = mean(&RolloutMetrics::phase_mae_deg);
  s.steady_phase_mae_deg = mean(&RolloutMetrics::steady_phase_mae_deg);
  s.hip_rmse_to_human_deg = mean(&RolloutMetrics::hip_rmse_to_human_deg);
  s.hip_rmse_to_ref_deg = mean(&RolloutMetrics::hip_rmse_to_ref_deg);
  s.ref0to2s_hip_rmse_deg = mean(&RolloutMetrics::ref0to2s_hip_rmse_deg);
  s.knee_rmse_to_ref_deg = mean(&RolloutMetrics::knee_rmse_to_ref_deg);
  s.ankle_rmse_to_ref_deg = mean(&RolloutMetrics::ankle_rmse_to_ref_deg);
  s.hip_correlation = mean(&RolloutMetrics::hip_correlation);
  s.knee_correlation = mean(&RolloutMetrics::knee_correlation);
  s.ankle_correlation = mean(&RolloutMetrics::ankle_correlation);
  s.hip_amplitude_ratio = mean(&RolloutMetrics::hip_amplitude_ratio);
  s.human_estimate_mae_deg = mean(&RolloutMetrics::human_estimate_mae_deg);
  s.human_estimate_valid_fraction = mean(&RolloutMetrics::human_estimate_valid_fraction);
  s.reconstructed_hip_rmse_deg = mean(&RolloutMetrics::reconstructed_hip_rmse_deg);
  s.final_lag_cycles = mean(&RolloutMetrics::final_lag_cycles);
  s.final_lag_abs_cycles =
      mean_of(trials, [](const TrialRecord& r) { return std::fabs(r.metrics.final_lag_cycles); });
  return s;
}

void write_trials_files(const std::string& dir, const RunInfo& info,
                        const std::vector<TrialRecord>& records) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir + "/trials.csv");
    if (!f) throw std::runtime_error("cannot write " + dir + "/trials.csv");
    f << "# phasesync-sim trials " << info.version << '\n';
    f << "# kind=" << evaluation_name(info.kind) << '\n';
    f << "# shard=" << info.shard_index << '/' << info.shard_count << '\n';
    f << "# total_trials=" << info.total_trials << '\n';
    f << "# threads=" << info.threads << '\n';
    f << "# wall_time_s=" << g17(info.wall_time_s) << '\n';
    for (const auto& kv : info.config) f << "# config." << kv.first << '=' << kv.second << '\n';
    const auto& cols = columns();
    for (std::size_t i = 0; i < cols.size(); ++i) f << (i ? "," : "") << cols[i].name;
    f << '\n';
    for (const TrialRecord& r : records) {
      for (std::size_t i = 0; i < cols.size(); ++i) f << (i ? "," : "") << cols[i].get(r);
      f << '\n';
    }
    if (!f) throw std::runtime_error("error writing " + dir + "/trials.csv");
  }
  std::ofstream f(dir + "/curves.csv");
  if (!f) throw std::runtime_error("cannot write " + dir + "/curves.csv");
  f << "# |wrap(observer - human)| in degrees at t = onset + k/60 s, k = 0.. (nan: no estimate)\n";
  f << "index,rule,sham,values...\n";
  char buf[32];
  for (const TrialRecord& r : records) {
    f << r.spec.index << ',' << r.spec.rule << ',' << int(r.spec.sham);
    for (float v : r.phase_error_curve_deg) {
      std::snprintf(buf, sizeof buf, "%.9g", double(v));
      f << ',' << buf;
    }
    f << '\n';
  }
}

void read_trials_files(const std::string& dir, RunInfo& info, std::vector<TrialRecord>& records) {
  const std::string path = dir + "/trials.csv";
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::string line;
  long line_no = 0;
  std::vector<std::string> header;
  info.config.clear();
  records.clear();
  const auto& cols = columns();
  std::vector<int> map;
  while (std::getline(f, line)) {
    ++line_no;
    if (line.empty()) continue;
    auto fail = [&](const std::string& what) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " + what);
    };
    if (line[0] == '#') {
      const auto eq = line.find('=');
      if (eq == std::string::npos) continue;
      const std::string key = line.substr(2, eq - 2), value = line.substr(eq + 1);
      if (key == "kind") {
        if (!parse_evaluation(value, info.kind)) fail("unknown kind " + value);
      } else if (key == "shard") {
        if (std::sscanf(value.c_str(), "%d/%d", &info.shard_index, &info.shard_count) != 2) {
          fail("bad shard " + value);
        }
      } else if (key == "total_trials") {
        info.total_trials = std::stol(value);
      } else if (key == "threads") {
        info.threads = std::stoi(value);
      } else if (key == "wall_time_s") {
        info.wall_time_s = std::stod(value);
      } else if (key.rfind("config.", 0) == 0) {
        info.config.emplace_back(key.substr(7), value);
      }
      continue;
    }
    const std::vector<std::string> v = split_csv(line);
    if (header.empty()) {
      header = v;
      for (const Column& c : cols) {
        auto it = std::find(header.begin(), header.end(), c.name);
        if (it == header.end()) fail(std::string("missing column ") + c.name);
        map.push_back(int(it - header.begin()));
      }
      continue;
    }
    if (v.size() != header.size()) fail("expected " + std::to_string(header.size()) + " fields");
    TrialRecord r;
    try {
      for (std::size_t i = 0; i < cols.size(); ++i) cols[i].set(r, v[std::size_t(map[i])]);
    } catch (const std::exception& e) {
      fail(std::string("bad value: ") + e.what());
    }
    records.push_back(std::move(r));
  }
  if (header.empty()) throw std::runtime_error(path + ": no header");
  // Curves.
  const std::string cpath = dir + "/curves.csv";
  std::ifstream c(cpath);
  if (!c) throw std::runtime_error("cannot read " + cpath);
  std::map<long, std::vector<float>> curves;
  while (std::getline(c, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("index,", 0) == 0) continue;
    const std::vector<std::string> v = split_csv(line);
    if (v.size() < 3) throw std::runtime_error(cpath + ": short row");
    std::vector<float>& curve = curves[std::stol(v[0])];
    for (std::size_t i = 3; i < v.size(); ++i) curve.push_back(std::stof(v[i]));
  }
  for (TrialRecord& r : records) {
    auto it = curves.find(r.spec.index);
    if (it != curves.end()) r.phase_error_curve_deg = it->second;
  }
}

std::vector<TrialRecord> merge_shards(const std::vector<std::string>& dirs, RunInfo& merged) {
  if (dirs.empty()) throw std::runtime_error("merge: no input directories");
  std::vector<TrialRecord> all;
  std::set<long> seen;
  merged.wall_time_s = 0;
  merged.shards_merged = 0;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    RunInfo info;
    std::vector<TrialRecord> recs;
    read_trials_files(dirs[i], info, recs);
    if (i == 0) {
      merged.kind = info.kind;
      merged.config = info.config;
      merged.total_trials = info.total_trials;
      merged.threads = info.threads;
    } else if (info.kind != merged.kind || info.config != merged.config ||
               info.total_trials != merged.total_trials) {
      throw std::runtime_error("merge: " + dirs[i] + " comes from a different run than " + dirs[0] +
                               " (evaluation, options or trial count differ)");
    }
    merged.wall_time_s += info.wall_time_s;
    ++merged.shards_merged;
    for (TrialRecord& r : recs) {
      if (!seen.insert(r.spec.index).second) {
        throw std::runtime_error("merge: trial " + std::to_string(r.spec.index) + " appears twice");
      }
      all.push_back(std::move(r));
    }
  }
  if (long(all.size()) != merged.total_trials) {
    throw std::runtime_error("merge: the shards hold " + std::to_string(all.size()) + " of " +
                             std::to_string(merged.total_trials) + " trials");
  }
  std::sort(all.begin(), all.end(),
            [](const TrialRecord& a, const TrialRecord& b) { return a.spec.index < b.spec.index; });
  merged.shard_index = 1;
  merged.shard_count = 1;
  return all;
}

std::string summary_json(const RunInfo& info, const std::vector<TrialRecord>& records) {
  Json j;
  j.object();
  j.str("schema", "phasesync-sim-summary/1");
  j.str("version", info.version);
  j.str("evaluation", evaluation_name(info.kind));
  j.str("policy", config_value(info, "policy"));
  j.boolean("harness", config_value(info, "harness") == "true");
  j.raw("seed", config_value(info, "seed").empty() ? "0" : config_value(info, "seed"));
  j.integer("threads", info.threads);
  j.integer("shards_merged", info.shards_merged);
  j.num("wall_time_s", info.wall_time_s);
  j.integer("trials_total", info.total_trials);
  j.object("configuration");
  for (const auto& kv : info.config) j.str(kv.first, kv.second);
  j.end_object();
  j.str("trials_file", "trials.csv");

  const std::vector<std::string> rules = rules_in_order(records);
  j.object("rules");
  for (const std::string& r : rules) {
    json_rule(j,
              summarize(r, select(records,
                                  [&](const TrialRecord& t) {
                                    return t.spec.rule == r && !t.spec.sham;
                                  })),
              true);
  }
  j.end_object();

  if (info.kind == Evaluation::Reacquisition) {
    j.object("shams");
    for (const std::string& r : rules) {
      auto t =
          select(records, [&](const TrialRecord& x) { return x.spec.rule == r && x.spec.sham; });
      if (!t.empty()) json_rule(j, summarize(r, t), true);
    }
    j.end_object();
    j.object("paired");
    for (const char* other : {"FC", "FC-reset"}) {
      const Paired p = paired(records, "HCA", other);
      if (p.pairs == 0) continue;
      j.object(std::string("HCA_vs_") + other);
      j.integer("pairs", p.pairs);
      j.integer("phase_mae_improved", p.phase_improved);
      j.integer("hip_rmse_to_human_improved", p.human_hip_improved);
      j.integer("both_improved", p.both_improved);
      j.integer("ref0to2s_hip_rmse_improved", p.ref02_improved);
      j.end_object();
    }
    j.end_object();
  }

  if (info.kind == Evaluation::Grid) {
    j.object("grid");
    j.array("conditions");
    for (const GridCell& c : grid_cells(records)) {
      const auto& d = phasesync::kPaperVariantDesign[c.variant];
      j.object();
      j.integer("variant", c.variant);
      j.num("hip_scale", d.hip_scale);
      j.num("knee_scale", d.knee_scale);
      j.num("ankle_scale", d.ankle_scale);
      j.boolean("acc_training", d.acc_training);
      j.num("cadence", c.cadence);
      j.num("cycle_hz", cycle_hz(c.cadence));
      json_tracking(j, c.s);
      j.end_object();
    }
    j.end_array();
    j.array("by_cadence");
    for (const CadenceRow& r : grid_by_cadence(records)) {
      j.object();
      j.num("cadence", r.cadence);
      j.num("cycle_hz", cycle_hz(r.cadence));
      json_tracking(j, r.s);
      j.end_object();
    }
    j.end_array();
    std::vector<const TrialRecord*> all;
    for (const TrialRecord& r : records) all.push_back(&r);
    const RuleSummary t = summarize("totals", all);
    j.object("totals");
    json_tracking(j, t);
    j.integer("falls", t.falls);
    j.num("completion_rate", t.trials ? double(t.completed) / double(t.trials) : kNaN);
    j.end_object();
    j.array("terminations");
    for (const TrialRecord& r : records) {
      if (r.metrics.completed) continue;
      j.object();
      j.integer("variant", r.spec.variant);
      j.num("cadence", r.spec.cadence);
      j.integer("start_frame", r.spec.start_frame);
      j.num("time_s", r.metrics.fall_time_s);
      j.str("reason", r.metrics.fall_reason);
      j.end_object();
    }
    j.end_array();
    j.end_object();
  }

  if (info.kind == Evaluation::Derating) {
    j.object("derating");
    for (const std::string& rule : rules) {
      auto t = select(records, [&](const TrialRecord& r) { return r.spec.rule == rule; });
      j.object(rule);
      long walking = 0, recovered = 0;
      for (const TrialRecord* r : t) {
        walking += r->derating.walking_continues;
        recovered += r->derating.recovery_time_s >= 0;
      }
      j.integer("trials", long(t.size()));
      j.integer("walking_continues", walking);
      j.integer("recovered", recovered);
      j.num("recovery_time_s_mean",
            mean_of(
                t,
                [](const TrialRecord& r) {
                  return r.derating.recovery_time_s >= 0 ? r.derating.recovery_time_s : kNaN;
                },
                false));
      const char* names[3] = {"before", "during", "after"};
      const WindowMetrics DeratingResult::*win[3] = {
          &DeratingResult::before, &DeratingResult::during, &DeratingResult::after};
      for (int w = 0; w < 3; ++w) {
        j.object(names[w]);
        const auto m = win[w];
        j.num("phase_mae_deg",
              mean_of(
                  t, [m](const TrialRecord& r) { return (r.derating.*m).phase_mae_deg; }, false));
        j.num("hip_rmse_to_ref_deg",
              mean_of(
                  t, [m](const TrialRecord& r) { return (r.derating.*m).hip_rmse_to_ref_deg; },
                  false));
        j.num("hip_rmse_to_human_deg",
              mean_of(
                  t, [m](const TrialRecord& r) { return (r.derating.*m).hip_rmse_to_human_deg; },
                  false));
        j.end_object();
      }
      j.end_object();
    }
    j.end_object();
  }
  j.end_object();
  return j.text();
}

void write_fig9(
    const std::string& path,
    const std::vector<std::pair<std::string, const std::vector<TrialRecord>*>>& panels) {
  const double pw = 460, ph = 260, left = 70, top = 70, gap = 90;
  Document doc(left + double(panels.size()) * (pw + gap), top + ph + 80);
  doc.text(doc.width() / 2, 22,
           "Fig. 9  |wrap(observer - human)| after onset: mean (line), 10-90 % band across trials",
           13, "middle", 0, true);
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const std::vector<TrialRecord>& recs = *panels[p].second;
    const bool reacq =
        !recs.empty() && std::any_of(recs.begin(), recs.end(), [](const TrialRecord& r) {
          return r.spec.rule == "FC-reset" || r.spec.sham;
        });
    std::vector<std::pair<std::string, svg::Color>> legend;
    std::vector<std::pair<std::string, Band>> bands;
    double tmax = 1, ymax = 10;
    for (const std::string& rule : rules_in_order(recs)) {
      Band b = phase_band(
          select(recs, [&](const TrialRecord& r) { return r.spec.rule == rule && !r.spec.sham; }));
      if (b.t.empty()) continue;
      tmax = std::max(tmax, b.t.back());
      for (double v : b.p90) {
        if (std::isfinite(v)) ymax = std::max(ymax, v);
      }
      legend.push_back(
          {rule_title(reacq ? Evaluation::Reacquisition : Evaluation::Consistency, rule),
           rule_color(rule)});
      bands.emplace_back(rule, std::move(b));
    }
    Axes ax;
    ax.left = left + double(p) * (pw + gap);
    ax.top = top;
    ax.width = pw;
    ax.height = ph;
    ax.x0 = 0;
    ax.x1 = tmax;
    ax.y0 = 0;
    ax.y1 = std::min(180.0, ymax * 1.05);
    ax.draw(doc, "time since onset (s)", "|phase error| (deg)", panels[p].first);
    for (const auto& rb : bands)
      ax.band(doc, rb.second.t, rb.second.p10, rb.second.p90, rule_color(rb.first), 0.18);
    for (const auto& rb : bands)
      ax.line(doc, rb.second.t, rb.second.mean, rule_color(rb.first), 2.0);
    ax.legend(doc, legend);
  }
  doc.save(path);
}

void write_reports(const std::string& out_dir, const RunInfo& info,
                   const std::vector<TrialRecord>& records,
                   const phasesync::MotionBankView<double>& bank,
                   const std::vector<std::string>& series_dirs) {
  std::filesystem::create_directories(out_dir);
  {
    std::ofstream f(out_dir + "/summary.json");
    if (!f) throw std::runtime_error("cannot write " + out_dir + "/summary.json");
    f << summary_json(info, records);
  }
  std::string md;
  std::vector<std::string> notes;
  auto figure_trial = [&](int variant, double cadence) -> const TrialRecord* {
    for (const TrialRecord& r : records) {
      if (r.spec.figure && r.spec.variant == variant && r.spec.cadence == cadence) return &r;
    }
    return nullptr;
  };
  switch (info.kind) {
    case Evaluation::Grid: {
      md = grid_table(info, records);
      write_fig6(out_dir + "/fig6_grid_heatmap.svg", grid_cells(records));
      const struct {
        int variant;
        double cadence;
        const char* label;
      } settings[3] = {{1, 0.50, "low: variant 1, 0.50x"},
                       {0, 1.00, "nominal: variant 0, 1.00x"},
                       {8, 1.60, "high: variant 8, 1.60x"}};
      std::vector<std::pair<std::string, Series>> rows;
      for (const auto& s : settings) {
        const TrialRecord* r = figure_trial(s.variant, s.cadence);
        Series series;
        if (r && find_series(series_dirs, r->spec.name, series)) {
          rows.emplace_back(s.label, std::move(series));
        } else {
          notes.push_back(std::string("Fig. 7: no time series for ") + s.label);
        }
      }
      if (!rows.empty()) {
        const double t1 = std::min(5.0, rows.front().second.t.back());
        write_traces(out_dir + "/fig7_joint_traces.svg",
                     "Fig. 7  Robot vs delivered reference at low, nominal and high "
                     "amplitude-cadence settings (start frame 0)",
                     rows, std::min(1.0, 0.5 * t1), t1, false);
      }
      const TrialRecord* nominal = figure_trial(0, 1.00);
      Series series;
      if (nominal && find_series(series_dirs, nominal->spec.name, series)) {
        const double period = 1.0 / bank.nominal_cycle_frequency_hz();
        write_fig8(out_dir + "/fig8_filmstrip.svg", series, nominal->spec, bank,
                   std::max(0.0, std::min(5.0, series.t.back() - period)));
      } else {
        notes.push_back("Fig. 8: no time series for the nominal trial");
      }
      break;
    }
    case Evaluation::Consistency:
    case Evaluation::Reacquisition:
      md = timing_table(info, records);
      write_fig9(out_dir + "/fig9_phase_error.svg",
                 {{info.kind == Evaluation::Consistency ? "Human-clock consistency (Table IV)"
                                                        : "Phase reacquisition (Table V)",
                   &records}});
      break;
    case Evaluation::Derating:
      md = derating_table(info, records);
      break;
    case Evaluation::Rollout: {
      md = rollout_table(info, records);
      for (const TrialRecord& r : records) {
        Series series;
        if (!find_series(series_dirs, r.spec.name, series)) continue;
        write_traces(out_dir + "/rollout_traces.svg",
                     "Rollout " + r.spec.rule + ": robot, delivered reference and human",
                     {{r.spec.name, series}}, series.t.front(), series.t.back(), true);
        const double period = 1.0 / (r.spec.cadence_after * bank.nominal_cycle_frequency_hz());
        write_fig8(out_dir + "/fig8_filmstrip.svg", series, r.spec, bank,
                   std::max(0.0, series.t.back() - period));
      }
      break;
    }
  }
  std::ofstream f(out_dir + "/table.md");
  if (!f) throw std::runtime_error("cannot write " + out_dir + "/table.md");
  f << md;
  if (!notes.empty()) {
    f << "\nNotes:\n";
    for (const std::string& n : notes) f << "- " << n << '\n';
  }
  f << "\n"
    << records.size() << " trials; wall time " << fixed(info.wall_time_s, 1) << " s"
    << (info.shards_merged > 1 ? " (sum over " + std::to_string(info.shards_merged) + " shards)"
                               : "")
    << "; " << info.version << ".\n";
}

}  // namespace phasesync_sim
