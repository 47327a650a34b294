#include "phasesync_sim/report/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace phasesync_sim::svg {

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string points_attr(const Points& pts) {
  std::string s;
  for (const auto& p : pts) {
    if (!s.empty()) s += ' ';
    s += num(p.first) + ',' + num(p.second);
  }
  return s;
}

}  // namespace

std::string Color::hex() const {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", r, g, b);
  return buf;
}

Color viridis(double t) {
  static const Color stops[] = {{68, 1, 84},    {72, 40, 120},  {62, 74, 137},  {49, 104, 142},
                                {38, 130, 142}, {31, 158, 137}, {53, 183, 121}, {109, 205, 89},
                                {180, 222, 44}, {253, 231, 37}};
  constexpr int n = int(sizeof stops / sizeof stops[0]);
  if (!std::isfinite(t)) return kLightGrey;
  t = std::clamp(t, 0.0, 1.0) * (n - 1);
  const int i = std::min(n - 2, int(t));
  const double w = t - i;
  auto mix = [&](std::uint8_t a, std::uint8_t b) {
    return std::uint8_t(std::lround(a + (b - a) * w));
  };
  return {mix(stops[i].r, stops[i + 1].r), mix(stops[i].g, stops[i + 1].g),
          mix(stops[i].b, stops[i + 1].b)};
}

Color palette(int i) {
  static const Color c[] = {{31, 119, 180},  {214, 39, 40}, {44, 160, 44},   {255, 127, 14},
                            {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {127, 127, 127}};
  return c[((i % 8) + 8) % 8];
}

std::string escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

Document::Document(double width, double height) : width_(width), height_(height) {
  rect(0, 0, width, height, kWhite);
}

void Document::rect(double x, double y, double w, double h, Color fill, double opacity,
                    const Color* stroke, double stroke_width) {
  body_ << "<rect x=\"" << num(x) << "\" y=\"" << num(y) << "\" width=\"" << num(w)
        << "\" height=\"" << num(h) << "\" fill=\"" << fill.hex() << '"';
  if (opacity < 1.0) body_ << " fill-opacity=\"" << num(opacity) << '"';
  if (stroke)
    body_ << " stroke=\"" << stroke->hex() << "\" stroke-width=\"" << num(stroke_width) << '"';
  body_ << "/>\n";
}

void Document::line(double x1, double y1, double x2, double y2, Color stroke, double width,
                    const std::string& dash) {
  body_ << "<line x1=\"" << num(x1) << "\" y1=\"" << num(y1) << "\" x2=\"" << num(x2) << "\" y2=\""
        << num(y2) << "\" stroke=\"" << stroke.hex() << "\" stroke-width=\"" << num(width) << '"';
  if (!dash.empty()) body_ << " stroke-dasharray=\"" << dash << '"';
  body_ << "/>\n";
}

void Document::polyline(const Points& points, Color stroke, double width, const std::string& dash,
                        double opacity) {
  if (points.size() < 2) return;
  body_ << "<polyline fill=\"none\" stroke=\"" << stroke.hex() << "\" stroke-width=\"" << num(width)
        << "\" stroke-linejoin=\"round\" stroke-linecap=\"round\"";
  if (!dash.empty()) body_ << " stroke-dasharray=\"" << dash << '"';
  if (opacity < 1.0) body_ << " stroke-opacity=\"" << num(opacity) << '"';
  body_ << " points=\"" << points_attr(points) << "\"/>\n";
}

void Document::polygon(const Points& points, Color fill, double opacity) {
  if (points.size() < 3) return;
  body_ << "<polygon fill=\"" << fill.hex() << "\" fill-opacity=\"" << num(opacity)
        << "\" stroke=\"none\" points=\"" << points_attr(points) << "\"/>\n";
}

void Document::circle(double cx, double cy, double r, Color fill) {
  body_ << "<circle cx=\"" << num(cx) << "\" cy=\"" << num(cy) << "\" r=\"" << num(r)
        << "\" fill=\"" << fill.hex() << "\"/>\n";
}

void Document::text(double x, double y, const std::string& s, double size,
                    const std::string& anchor, double rotate, bool bold, Color fill) {
  body_ << "<text x=\"" << num(x) << "\" y=\"" << num(y) << "\" font-size=\"" << num(size)
        << "\" text-anchor=\"" << anchor << "\" fill=\"" << fill.hex() << '"';
  if (bold) body_ << " font-weight=\"bold\"";
  if (rotate != 0.0) {
    body_ << " transform=\"rotate(" << num(rotate) << ' ' << num(x) << ' ' << num(y) << ")\"";
  }
  body_ << '>' << escape(s) << "</text>\n";
}

std::string Document::str() const {
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << num(width_) << "\" height=\""
      << num(height_) << "\" viewBox=\"0 0 " << num(width_) << ' ' << num(height_)
      << "\" font-family=\"Helvetica, Arial, sans-serif\">\n"
      << body_.str() << "</svg>\n";
  return out.str();
}

void Document::save(const std::string& path) const {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << str();
  if (!f) throw std::runtime_error("error writing " + path);
}

std::vector<double> nice_ticks(double lo, double hi, int n) {
  std::vector<double> ticks;
  if (!(hi > lo) || n < 1) return {lo};
  const double raw = (hi - lo) / n;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = m * mag;
    if (raw <= step) break;
  }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) {
    ticks.push_back(std::fabs(v) < 1e-12 * step ? 0.0 : v);
  }
  return ticks;
}

std::string tick_label(double v, double step) {
  int decimals = 0;
  while (decimals < 4 && std::fabs(step * std::pow(10.0, decimals) -
                                   std::round(step * std::pow(10.0, decimals))) > 1e-6) {
    ++decimals;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

void Axes::draw(Document& doc, const std::string& xlabel, const std::string& ylabel,
                const std::string& title, int xticks, int yticks) const {
  const std::vector<double> xt = nice_ticks(x0, x1, xticks);
  const std::vector<double> yt = nice_ticks(y0, y1, yticks);
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  const double ys = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double v : xt) {
    doc.line(px(v), top, px(v), top + height, kLightGrey, 0.8);
    doc.line(px(v), top + height, px(v), top + height + 4, kBlack, 1.0);
    doc.text(px(v), top + height + 16, tick_label(v, xs), 10, "middle");
  }
  for (double v : yt) {
    doc.line(left, py(v), left + width, py(v), kLightGrey, 0.8);
    doc.line(left - 4, py(v), left, py(v), kBlack, 1.0);
    doc.text(left - 7, py(v) + 3.5, tick_label(v, ys), 10, "end");
  }
  const Color frame = kBlack;
  doc.rect(left, top, width, height, kWhite, 0.0, &frame, 1.0);
  if (!xlabel.empty()) doc.text(left + width / 2, top + height + 34, xlabel, 11, "middle");
  if (!ylabel.empty()) doc.text(left - 42, top + height / 2, ylabel, 11, "middle", -90);
  if (!title.empty()) doc.text(left + width / 2, top - 9, title, 12, "middle", 0, true);
}

void Axes::line(Document& doc, const std::vector<double>& xs, const std::vector<double>& ys,
                Color c, double width_px, const std::string& dash) const {
  Points pts;
  const std::size_t n = std::min(xs.size(), ys.size());
  for (std::size_t i = 0; i <= n; ++i) {
    if (i == n || !std::isfinite(xs[i]) || !std::isfinite(ys[i])) {
      doc.polyline(pts, c, width_px, dash);
      pts.clear();
      continue;
    }
    const double y = std::clamp(ys[i], std::min(y0, y1), std::max(y0, y1));
    pts.emplace_back(px(xs[i]), py(y));
  }
}

void Axes::band(Document& doc, const std::vector<double>& xs, const std::vector<double>& lo,
                const std::vector<double>& hi, Color c, double opacity) const {
  const std::size_t n = std::min({xs.size(), lo.size(), hi.size()});
  std::size_t i = 0;
  const double ylo = std::min(y0, y1), yhi = std::max(y0, y1);
  while (i < n) {
    while (i < n && !(std::isfinite(lo[i]) && std::isfinite(hi[i]))) ++i;
    std::size_t j = i;
    while (j < n && std::isfinite(lo[j]) && std::isfinite(hi[j])) ++j;
    if (j > i + 1) {
      Points poly;
      for (std::size_t k = i; k < j; ++k) {
        poly.emplace_back(px(xs[k]), py(std::clamp(hi[k], ylo, yhi)));
      }
      for (std::size_t k = j; k-- > i;) {
        poly.emplace_back(px(xs[k]), py(std::clamp(lo[k], ylo, yhi)));
      }
      doc.polygon(poly, c, opacity);
    }
    i = j;
  }
}

void Axes::legend(Document& doc, const std::vector<std::pair<std::string, Color>>& entries) const {
  const double w = 110, row = 15;
  const double x = left + width - w - 6, y = top + 6;
  const Color frame = kGrey;
  doc.rect(x, y, w, row * double(entries.size()) + 6, kWhite, 0.85, &frame, 0.6);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const double yy = y + 3 + row * (double(i) + 0.5);
    doc.line(x + 6, yy, x + 26, yy, entries[i].second, 2.5);
    doc.text(x + 31, yy + 4, entries[i].first, 10);
  }
}

void colorbar(Document& doc, double x, double y, double w, double h, double vmin, double vmax,
              const std::string& label) {
  const int steps = 64;
  for (int i = 0; i < steps; ++i) {
    const double t = (i + 0.5) / steps;
    doc.rect(x, y + h - (i + 1) * h / steps, w, h / steps + 0.5, viridis(t));
  }
  const Color frame = kBlack;
  doc.rect(x, y, w, h, kWhite, 0.0, &frame, 0.8);
  const std::vector<double> ticks = nice_ticks(vmin, vmax, 5);
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0;
  for (double v : ticks) {
    if (!(vmax > vmin)) break;
    const double yy = y + h - (v - vmin) / (vmax - vmin) * h;
    doc.line(x + w, yy, x + w + 4, yy, kBlack);
    doc.text(x + w + 7, yy + 3.5, tick_label(v, step), 10);
  }
  doc.text(x + w + 44, y + h / 2, label, 11, "middle", -90);
}

}  // namespace phasesync_sim::svg
