#include "phasesync_sim/report/figures.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync_sim/report/svg_plot.hpp"

namespace phasesync_sim {

using svg::Axes;
using svg::Document;

namespace {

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

}  // namespace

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

// Horizontal extent of a stick figure relative to its hip, and its height above the ground, m.
struct StickExtent {
  double back = 0, front = 0, top = 0;
};
void extend(StickExtent& e, const Stick& s) {
  const auto add = [&](const double* p) {
    e.back = std::min(e.back, p[0] - s.hip[0]);
    e.front = std::max(e.front, p[0] - s.hip[0]);
    e.top = std::max(e.top, p[1]);
  };
  add(s.torso_top);
  add(s.hip);
  for (int side = 0; side < 2; ++side) {
    add(s.knee[side]);
    add(s.ankle[side]);
    add(s.heel[side]);
    add(s.toe[side]);
  }
}

void write_fig8(const std::string& path, const Series& s, const TrialSpec& spec,
                const phasesync::MotionBankView<double>& bank, double t_start) {
  const Model model;
  const int n = bank.frames_per_cycle();
  const double period = 1.0 / (spec.cadence_after * bank.nominal_cycle_frequency_hz());
  constexpr int snaps = 6;
  const double pw = 300, ph = 300;  // wide enough for a long stride at the full 175 px/m
  struct Snap {
    std::size_t i = 0;
    RootState human_root;
    Stick human, robot;
  };
  std::array<Snap, snaps> snap;
  StickExtent human_extent, robot_extent;
  for (int k = 0; k < snaps; ++k) {
    const double t = t_start + k * period / snaps;
    Snap& sn = snap[std::size_t(k)];
    while (sn.i + 1 < s.t.size() && s.t[sn.i] < t - 1e-9) ++sn.i;
    const std::size_t i = sn.i;
    phasesync::ReferenceFrame<double> f;
    phasesync::query_frame(bank, spec.variant,
                           phasesync::PhaseCursor<double>::from_phase(s.human_phase[i], n),
                           spec.cadence_after, f);
    sn.human_root = root_state_from_torso(f.bodies[0]);
    sn.human = stick_figure(model, sn.human_root, f.joint_position_rad);
    RootState robot_root;
    robot_root.x_m = s.x[i];
    robot_root.z_m = s.z[i];
    robot_root.pitch_rad = s.pitch[i];
    sn.robot = stick_figure(model, robot_root, s.robot[i]);
    extend(human_extent, sn.human);
    extend(robot_extent, sn.robot);
  }
  // One scale for all panels, the largest at which both figures of every snapshot fit inside
  // their panel, feet and head included (a fixed scale cut off the feet of a long stride).
  const double margin = 12, gap_m = 0.05, head_px = 20;
  const double width_m =
      (human_extent.front - human_extent.back) + (robot_extent.front - robot_extent.back) + gap_m;
  const double height_m = std::max(human_extent.top, robot_extent.top);
  const double scale =
      std::min({175.0, (pw - 2 * margin) / width_m, (ph - margin - head_px) / height_m});
  const double human_cx = margin - human_extent.back * scale;
  const double robot_cx = human_cx + (human_extent.front + gap_m - robot_extent.back) * scale;
  Document doc(pw * snaps + 20, ph + 90);
  doc.text(doc.width() / 2, 22,
           "Fig. 8  Kinematic human reference (left, grey) and simulated exoskeleton (right) at "
           "matched times",
           13, "middle", 0, true);
  const char* tags[snaps] = {"(a)", "(b)", "(c)", "(d)", "(e)", "(f)"};
  for (int k = 0; k < snaps; ++k) {
    const Snap& sn = snap[std::size_t(k)];
    const double x0 = 10 + k * pw;
    const double ground = 40 + ph;
    const svg::Color frame = svg::kLightGrey;
    doc.rect(x0 + 4, 40, pw - 8, ph + 10, svg::kWhite, 1.0, &frame, 1.0);
    doc.line(x0 + 8, ground, x0 + pw - 8, ground, svg::kGrey, 1.5);
    draw_stick(doc, sn.human, sn.human_root.x_m, 0.0, scale, x0 + human_cx, ground, svg::kGrey,
               svg::Color{90, 90, 90});
    draw_stick(doc, sn.robot, s.x[sn.i], 0.0, scale, x0 + robot_cx, ground, svg::palette(3),
               svg::palette(0));
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s t = %.2f s, phase %.2f", tags[k], s.t[sn.i],
                  s.human_phase[sn.i]);
    doc.text(x0 + pw / 2, ground + 22, buf, 11, "middle");
  }
  doc.text(doc.width() / 2, ph + 82,
           "left leg dark / blue, right leg light / orange; each figure drawn relative to its own "
           "hip x; ground z = 0",
           10, "middle");
  doc.save(path);
}

void write_fig9(const std::string& path, const std::vector<PhaseErrorPanel>& panels) {
  const double pw = 460, ph = 260, left = 70, top = 70, gap = 90;
  Document doc(left + double(panels.size()) * (pw + gap), top + ph + 80);
  doc.text(doc.width() / 2, 22,
           "Fig. 9  |wrap(observer - human)| after onset: mean (line), 10-90 % band across trials",
           13, "middle", 0, true);
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const std::vector<TrialRecord>& recs = *panels[p].records;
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
      legend.push_back({rule_title(rule, reacq), rule_color(rule)});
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
    ax.draw(doc, "time since onset (s)", "|phase error| (deg)", panels[p].title);
    for (const auto& rb : bands)
      ax.band(doc, rb.second.t, rb.second.p10, rb.second.p90, rule_color(rb.first), 0.18);
    for (const auto& rb : bands)
      ax.line(doc, rb.second.t, rb.second.mean, rule_color(rb.first), 2.0);
    ax.legend(doc, legend);
  }
  doc.save(path);
}

}  // namespace phasesync_sim
