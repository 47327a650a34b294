// A small SVG writer for the evaluation figures: a document of primitives (lines, polylines,
// filled polygons, rectangles, text) and plot axes that map data to pixels and draw the frame,
// ticks and labels. No dependencies; coordinates in pixels with y down, as in SVG.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace phasesync_sim::svg {

struct Color {
  std::uint8_t r = 0, g = 0, b = 0;
  std::string hex() const;
};
inline constexpr Color kBlack{0, 0, 0};
inline constexpr Color kGrey{150, 150, 150};
inline constexpr Color kLightGrey{225, 225, 225};
inline constexpr Color kWhite{255, 255, 255};

// Perceptually ordered colour map (viridis, piecewise linear), t in [0, 1].
Color viridis(double t);
// Distinct line colours (tab10-like), cycling.
Color palette(int i);

using Points = std::vector<std::pair<double, double>>;

class Document {
 public:
  Document(double width, double height);
  double width() const { return width_; }
  double height() const { return height_; }

  void rect(double x, double y, double w, double h, Color fill, double opacity = 1.0,
            const Color* stroke = nullptr, double stroke_width = 1.0);
  void line(double x1, double y1, double x2, double y2, Color stroke, double width = 1.0,
            const std::string& dash = "");
  void polyline(const Points& points, Color stroke, double width = 1.5,
                const std::string& dash = "", double opacity = 1.0);
  void polygon(const Points& points, Color fill, double opacity = 1.0);
  void circle(double cx, double cy, double r, Color fill);
  // anchor: "start", "middle" or "end"; rotate in degrees about (x, y).
  void text(double x, double y, const std::string& s, double size = 12.0,
            const std::string& anchor = "start", double rotate = 0.0, bool bold = false,
            Color fill = kBlack);

  std::string str() const;
  void save(const std::string& path) const;  // throws std::runtime_error on I/O failure

 private:
  double width_, height_;
  std::ostringstream body_;
};

// Escapes &, <, >, " for SVG text and attributes.
std::string escape(const std::string& s);
// About n "nice" tick values (1, 2, 5 x 10^k steps) covering [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int n = 5);
// Tick label with as many decimals as the tick step needs.
std::string tick_label(double v, double step);

// A data rectangle in the document: [x0, x1] x [y0, y1] mapped onto the pixel box.
struct Axes {
  double left = 60, top = 30, width = 400, height = 250;  // pixel box
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;                  // data limits

  double px(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  double py(double y) const { return top + height - (y - y0) / (y1 - y0) * height; }

  // Frame, grid lines, ticks with labels, axis labels and a title above.
  void draw(Document& doc, const std::string& xlabel, const std::string& ylabel,
            const std::string& title, int xticks = 6, int yticks = 5) const;
  // A data line; NaN values break it into separate polylines. Points are clipped to the y range.
  void line(Document& doc, const std::vector<double>& xs, const std::vector<double>& ys, Color c,
            double width = 1.5, const std::string& dash = "") const;
  // A filled band between lo and hi (NaN breaks it).
  void band(Document& doc, const std::vector<double>& xs, const std::vector<double>& lo,
            const std::vector<double>& hi, Color c, double opacity = 0.25) const;
  // A legend box in the top-right corner.
  void legend(Document& doc, const std::vector<std::pair<std::string, Color>>& entries) const;
};

// A vertical colour bar with ticks for [vmin, vmax] (viridis).
void colorbar(Document& doc, double x, double y, double w, double h, double vmin, double vmax,
              const std::string& label);

}  // namespace phasesync_sim::svg
