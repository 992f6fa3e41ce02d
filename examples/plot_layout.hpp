// What the examples' gnuplot PNGs share: panels stacked in one column with the same left and right
// edges, so time axes line up and every legend sits in the right margin, off the data; and a top
// view with equal axes over the latest stretch of walking, so footsteps stay legible on a long walk.
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace capstep_examples {

constexpr double kPlotLeft = 0.07, kPlotRight = 0.80;  // screen fractions of every panel's plot area

/// Gnuplot commands placing the next plot between `top` and `bottom` (screen fractions).
inline std::string plot_panel(double top, double bottom) {
  std::ostringstream o;
  o << "set lmargin at screen " << kPlotLeft << "; set rmargin at screen " << kPlotRight
    << "; set tmargin at screen " << top << "; set bmargin at screen " << bottom << '\n';
  return o.str();
}

/// One control cycle seen from above [m]; the CoP (ZMP) is NaN when unknown.
struct TopViewPoint {
  double com_x, com_y, cop_x, cop_y;
};

struct TopViewWindow {
  double x0, x1, y0, y1;  ///< [m]
  bool whole_path;        ///< the walk was no longer than the window's path
};

/// The box around the CoM and CoP of the last `path` metres of CoM travel (all of it when shorter),
/// padded by `pad` [m] and widened to `aspect` (width over height), the shape of the panel's plot
/// area, so that equal axes fill it.
inline TopViewWindow top_view_window(const std::vector<TopViewPoint>& points, double path, double aspect,
                                     double pad) {
  TopViewWindow b{INFINITY, -INFINITY, INFINITY, -INFINITY, true};
  auto add = [&](double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    b = {std::min(b.x0, x), std::max(b.x1, x), std::min(b.y0, y), std::max(b.y1, y), true};
  };
  double travelled = 0;
  for (std::size_t k = points.size(); k-- > 0 && travelled <= path;) {
    add(points[k].com_x, points[k].com_y);
    add(points[k].cop_x, points[k].cop_y);
    if (k > 0)
      travelled += std::hypot(points[k].com_x - points[k - 1].com_x, points[k].com_y - points[k - 1].com_y);
  }
  if (!(b.x0 <= b.x1)) b = {0, 0, 0, 0, true};
  const double cx = (b.x0 + b.x1) / 2, cy = (b.y0 + b.y1) / 2;
  const double half_w = std::max((b.x1 - b.x0) / 2 + pad, ((b.y1 - b.y0) / 2 + pad) * aspect);
  return {cx - half_w, cx + half_w, cy - half_w / aspect, cy + half_w / aspect, travelled <= path};
}

}  // namespace capstep_examples
