#include "outputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "../plot_layout.hpp"
#include "gif.hpp"

namespace capstep_sim {
namespace {

/// A number for gnuplot's titles.
std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

}  // namespace
bool write_csv(const std::string& path, const SimResult& result, const Robot& robot) {
  std::ofstream f(path);
  if (!f) return false;
  f << "time,com_x,com_y,com_z,roll,pitch,yaw,cop_x,cop_y,cop_valid,l_sole_x,l_sole_y,l_sole_z,"
       "r_sole_x,r_sole_y,r_sole_z,l_force,r_force,push_x,push_y";
  for (const char* kind : {"target", "measured", "torque"}) {
    for (int i = 0; i < kLegJoints; ++i) {
      f << ',' << mj_id2name(robot.model, mjOBJ_JOINT, robot.joint(i).joint_id) << '_' << kind;
    }
  }
  f << '\n';
  char buffer[64];
  auto put = [&](double v) {
    std::snprintf(buffer, sizeof buffer, ",%.6g", v);
    f << buffer;
  };
  for (const Sample& s : result.samples) {
    std::snprintf(buffer, sizeof buffer, "%.4f", s.time);
    f << buffer;
    for (int k = 0; k < 3; ++k) put(s.com[k]);
    for (int k = 0; k < 3; ++k) put(s.torso_rpy[k]);
    put(s.cop.x());
    put(s.cop.y());
    put(s.cop_valid ? 1 : 0);
    for (int side = 0; side < 2; ++side)
      for (int k = 0; k < 3; ++k) put(s.sole[side][k]);
    put(s.foot_force[0]);
    put(s.foot_force[1]);
    put(s.push.x());
    put(s.push.y());
    for (const JointVector* v : {&s.target, &s.measured, &s.torque})
      for (double x : *v) put(x);
    f << '\n';
  }
  return static_cast<bool>(f);
}

namespace {

using capstep_examples::plot_panel;

constexpr int kPlotWidth = 1400, kPlotHeight = 1800;
constexpr double kTopViewTop = 0.97, kTopViewBottom = 0.75;
constexpr double kTopViewPath = 1.0;     // [m] of CoM path the top view shows, the latest
constexpr double kTrackingWindow = 5.0;  // [s] of joint tracking shown, the latest

capstep_examples::TopViewWindow top_view_window(const SimResult& result) {
  std::vector<capstep_examples::TopViewPoint> points;
  points.reserve(result.samples.size());
  for (const Sample& s : result.samples) {
    points.push_back({s.com.x(), s.com.y(), s.cop_valid ? s.cop.x() : NAN, s.cop_valid ? s.cop.y() : NAN});
  }
  constexpr double aspect = (capstep_examples::kPlotRight - capstep_examples::kPlotLeft) * kPlotWidth /
                            ((kTopViewTop - kTopViewBottom) * kPlotHeight);
  constexpr double pad = 0.05;  // [m] room for the footstep markers
  return capstep_examples::top_view_window(points, kTopViewPath, aspect, pad);
}

}  // namespace

bool write_plot(const std::string& path, const SimResult& result, const Robot& robot, std::string& error) {
  const std::string data = path + ".samples.dat", steps = path + ".steps.dat", script = path + ".gp";
  {
    std::ofstream f(data);
    for (const Sample& s : result.samples) {
      f << s.time << ' ' << s.com.x() << ' ' << s.com.y() << ' ' << s.com.z() << ' ';
      if (s.cop_valid) {
        f << s.cop.x() << ' ' << s.cop.y();
      } else {
        f << "NaN NaN";
      }
      f << ' ' << s.torso_rpy.x() << ' ' << s.torso_rpy.y();
      for (int i = 0; i < kJointsPerLeg; ++i) f << ' ' << s.target[i] << ' ' << s.measured[i];
      f << '\n';
    }
    std::ofstream g(steps);
    for (const Footstep& st : result.footsteps) {
      g << st.sole.x() << ' ' << st.sole.y() << ' ' << st.side << ' ' << st.yaw << '\n';
    }
    if (!f || !g) {
      error = "cannot write the plot's data next to " + path;
      return false;
    }
  }
  auto joint_name = [&](int i) {
    return std::string(mj_id2name(robot.model, mjOBJ_JOINT, robot.joint(i).joint_id));
  };
  // Columns of the samples file: 1 t, 2-4 CoM, 5-6 CoP, 7-8 roll pitch, then target/measured pairs
  // of the left leg's joints from column 9. One colour per joint: target dashed, measured solid.
  auto tracking = [&](int joint, int colour) {
    const int c = 9 + 2 * joint;
    std::ostringstream o;
    o << "'" << data << "' u 1:" << c << " w l lw 2 dt 2 lc " << colour << " t '" << joint_name(joint)
      << " target', '' u 1:" << c + 1 << " w l lc " << colour << " t '" << joint_name(joint) << " measured'";
    return o.str();
  };
  const capstep_examples::TopViewWindow view = top_view_window(result);
  const double end_time = result.samples.empty() ? 0 : result.samples.back().time;
  const double tracking_from = std::max(0.0, end_time - kTrackingWindow);
  {
    std::ofstream s(script);
    s << "set terminal pngcairo size " << kPlotWidth << ',' << kPlotHeight << " noenhanced font ',11'\n"
      << "set output '" << path << "'\nset multiplot\nset datafile missing 'NaN'\nset grid\n"
      << "set key outside right top Left reverse\n"
      << plot_panel(kTopViewTop, kTopViewBottom) << "set title 'top view, equal axes, "
      << (view.whole_path ? "whole path" : "last " + number(kTopViewPath) + " m of CoM path")
      << ": CoM, measured CoP (ZMP), footsteps'\nset xlabel 'x [m]'\nset ylabel 'y [m]'\n"
      << "set xrange [" << view.x0 << ':' << view.x1 << "]\nset yrange [" << view.y0 << ':' << view.y1
      << "]\n"
      << "plot '" << data
      << "' u 2:3 w l lw 2 t 'CoM', '' u 5:6 w p pt 7 ps 0.4 lc rgb '#8000a060' t 'CoP', '" << steps
      << "' u 1:($3==0?$2:1/0) w p pt 5 ps 1.5 t 'left steps', '' u 1:($3==1?$2:1/0) w p pt 4 ps 1.5 t "
         "'right steps'\n"
      << "set autoscale xy\nset xrange [0:" << end_time << "]\nset xlabel 't [s]'\n"
      << plot_panel(0.70, 0.59) << "set title 'forward: CoM and CoP x'\nset ylabel 'x [m]'\n"
      << "plot '" << data << "' u 1:2 w l lw 2 t 'CoM x', '' u 1:5 w l t 'CoP x'\n"
      << plot_panel(0.54, 0.43) << "set title 'lateral: CoM and CoP y'\nset ylabel 'y [m]'\n"
      << "plot '" << data << "' u 1:3 w l lw 2 t 'CoM y', '' u 1:6 w l t 'CoP y'\n"
      << plot_panel(0.38, 0.24) << "set title 'joint tracking, left leg, " << number(tracking_from) << " to "
      << number(end_time) << " s: target dashed, measured solid'\nset ylabel 'angle [rad]'\n"
      << "set xrange [" << tracking_from << ':' << end_time << "]\n"
      << "plot " << tracking(hip_roll, 1) << ", " << tracking(hip_pitch, 2) << ", " << tracking(knee, 3)
      << ", " << tracking(ankle_pitch, 4) << "\n"
      << "set xrange [0:" << end_time << "]\n"
      << plot_panel(0.19, 0.05) << "set title 'CoM height and torso attitude'\nset ylabel 'z [m]'\n"
      << "set y2label 'angle [rad]'\nset y2tics\n"
      << "plot '" << data << "' u 1:4 w l lw 2 t 'CoM z', '' u 1:7 axes x1y2 w l lw 0.7 t 'roll', "
      << "'' u 1:8 axes x1y2 w l lw 0.7 t 'pitch'\n"
      << "unset multiplot\n";
  }
  const std::string command = "gnuplot '" + script + "' 2>&1";
  const int status = std::system(command.c_str());
  std::remove(data.c_str());
  std::remove(steps.c_str());
  std::remove(script.c_str());
  if (status != 0) {
    error = "gnuplot failed (is gnuplot-nox installed?)";
    return false;
  }
  return true;
}

bool write_gif(const std::string& path, const SimResult& result, double frame_rate) {
  enum : std::uint8_t { white, black, grey, red, blue, green, orange, light };
  const std::vector<GifWriter::Colour> palette = {{255, 255, 255}, {20, 20, 20},   {120, 120, 120},
                                                  {210, 40, 40},   {40, 80, 220},  {30, 160, 60},
                                                  {240, 140, 0},   {225, 225, 225}};
  constexpr int panel = 260, height = 260, ground = height - 24;
  constexpr double scale = 420;  // [px/m]
  GifWriter gif;
  if (!gif.open(path, 2 * panel, height, palette)) return false;
  const int delay = std::max(2, static_cast<int>(std::lround(100.0 / frame_rate)));
  const double end_time = result.frames.empty() ? 1.0 : std::max(1e-9, result.frames.back().time);
  for (const StickFrame& f : result.frames) {
    Canvas c(2 * panel, height, white);
    c.line(panel, 0, panel, height, light, 1);
    c.line(0, 3, 2 * panel * f.time / end_time, 3, grey, 3);  // progress bar
    const Eigen::Vector3d centre = f.point[StickFrame::com];
    for (int view = 0; view < 2; ++view) {
      const int axis = view == 0 ? 0 : 1;  // side view: world x to the right; front view: world y
      const double x0 = view * panel + panel / 2.0;
      auto px = [&](const Eigen::Vector3d& p) { return x0 + (p[axis] - centre[axis]) * scale; };
      auto py = [&](const Eigen::Vector3d& p) { return ground - p.z() * scale; };
      c.line(view * panel + 2, ground + 1, view * panel + panel - 2, ground + 1, grey, 2);
      // Ground ticks every 0.1 m, fixed in the world, so the motion is visible.
      const double first = std::ceil((centre[axis] - panel / (2 * scale)) / 0.1) * 0.1;
      for (double g = first; g < centre[axis] + panel / (2 * scale); g += 0.1) {
        const double x = x0 + (g - centre[axis]) * scale;
        c.line(x, ground + 2, x, ground + 8, grey, 1);
      }
      auto seg = [&](int a, int b, std::uint8_t colour, int w) {
        c.line(px(f.point[a]), py(f.point[a]), px(f.point[b]), py(f.point[b]), colour, w);
      };
      // Side view: the left leg is the far one, drawn first; front view: both legs visible.
      for (int side : {left, right}) {
        const int o = side == left ? StickFrame::hip_l : StickFrame::hip_r;
        const std::uint8_t colour = side == left ? red : blue;
        seg(o, o + 1, colour, 3);
        seg(o + 1, o + 2, colour, 3);
        seg(o + 2, o + 3, colour, 2);
        seg(o + 2, o + 4, colour, 2);
        seg(o + 3, o + 4, colour, 2);
        c.disc(px(f.point[o + 1]), py(f.point[o + 1]), 2.5, black);
      }
      seg(StickFrame::hip_l, StickFrame::hip_r, black, 3);
      seg(StickFrame::pelvis, StickFrame::head, black, 4);
      c.disc(px(f.point[StickFrame::head]), py(f.point[StickFrame::head]), 9, black);
      const Eigen::Vector3d& com = f.point[StickFrame::com];
      c.disc(px(com), py(com), 4, green);
      c.line(px(com), ground - 2, px(com), ground + 2, green, 3);  // CoM projected on the ground
      if (f.push.norm() > 0) {
        const double dir = f.push[axis] / std::max(1.0, f.push.norm());
        c.line(px(com) - 50 * dir, py(com), px(com), py(com), orange, 3);
      }
    }
    if (!gif.add_frame(c, delay)) return false;
  }
  return gif.close();
}

}  // namespace capstep_sim
