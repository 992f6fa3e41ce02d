// capstep_lipm_walk: the capture-step controller walking the two-pendulum plant in closed loop
// (RK4 at 1 kHz, controller at --rate), with pushes, measurement noise, CSV log, gnuplot plot and
// a push-recovery sweep. Prints one JSON object on stdout; the rules for "fell" and "recovered"
// are in examples/pendulum_sim/capstep/sim/lipm_walk.hpp and the README.
//
//   capstep_lipm_walk [--vx M_S] [--vy M_S] [--duration S] [--rate HZ] [--balance on|off]
//                     [--push T:DVX:DVY]... [--noise SIGMA_M] [--seed N] [--csv FILE] [--plot FILE]
//                     [--observer-bw RAD_S] [--min-step-time S]
//   capstep_lipm_walk --sweep [--rate HZ] [--observer-bw RAD_S] [--min-step-time S]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <capstep/sim/lipm_walk.hpp>
#include <nlohmann/json.hpp>

#include "../cli_style.hpp"
#include "../plot_layout.hpp"

namespace {

using capstep::sim::CycleLog;
using capstep::sim::WalkConfig;
using capstep::sim::WalkResult;

const char kDescription[] =
    "usage: capstep_lipm_walk [--vx M_S] [--vy M_S] [--duration S] [--rate HZ]\n"
    "                         [--balance on|off] [--push T:DVX:DVY]... [--noise SIGMA_M]\n"
    "                         [--seed N] [--csv FILE] [--plot FILE] [--observer-bw RAD_S]\n"
    "                         [--min-step-time S]\n"
    "       capstep_lipm_walk --sweep [--rate HZ] [--observer-bw RAD_S] [--min-step-time S]\n"
    "The capture-step controller walking the two-pendulum plant in closed loop; one JSON object on\n"
    "stdout (README, \"capstep_lipm_walk\").";

std::string plot_number(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

struct CsvLog {
  std::ofstream* out;
  std::vector<capstep_examples::TopViewPoint>* top_view;  // the plot's, or null
  void operator()(const CycleLog<double>& l) const {
    if (top_view != nullptr) {
      top_view->push_back({l.com.position.x(), l.com.position.y(), l.zmp.x(), l.zmp.y()});
    }
    if (out == nullptr) return;
    const auto& o = *l.output;
    *out << l.time << ',' << l.com.position.x() << ',' << l.com.position.y() << ',' << l.com.velocity.x()
         << ',' << l.com.velocity.y() << ',' << l.foot.x() << ',' << l.foot.y() << ',' << l.zmp.x() << ','
         << l.zmp.y() << ',' << l.footstep.x() << ',' << l.footstep.y() << ',' << o.remaining_time << ','
         << (o.support == capstep::Side::left ? "left" : "right") << ',' << o.phase << ','
         << (o.exchanged ? 1 : 0) << ',' << o.viability.margin << ',' << capstep::to_string(o.status) << '\n';
  }
};

const char* kCsvHeader =
    "time,com_x,com_y,com_vx,com_vy,foot_x,foot_y,zmp_x,zmp_y,target_x,target_y,remaining_time,"
    "support,phase,exchanged,viability_margin,status\n";

// Three panels: the top view with equal axes over the last 2 m of CoM path, then x and y over time
// each on its own axis; the support foot is drawn first so the ZMP shows on it.
bool write_plot(const std::string& plot, const std::string& csv,
                const std::vector<capstep_examples::TopViewPoint>& top_view) {
  using capstep_examples::plot_panel;
  constexpr int width = 1400, height = 1300;
  constexpr double view_top = 0.95, view_bottom = 0.65, view_path = 2.0;  // [m] of CoM path shown
  constexpr double aspect = (capstep_examples::kPlotRight - capstep_examples::kPlotLeft) * width /
                            ((view_top - view_bottom) * height);
  const auto view = capstep_examples::top_view_window(top_view, view_path, aspect, 0.05);
  const std::string script = plot + ".gp";
  std::ofstream gp(script);
  if (!gp) return false;
  gp << "set terminal pngcairo size " << width << ',' << height << " noenhanced font ',11'\n"
     << "set output '" << plot << "'\n"
     << "set datafile separator ','\n"
     << "set key outside right top Left reverse\nset grid\nset multiplot\n"
     << plot_panel(view_top, view_bottom) << "set title 'capstep_lipm_walk, top view, equal axes, "
     << (view.whole_path ? "whole path" : "last " + plot_number(view_path) + " m of CoM path") << "'\n"
     << "set xlabel 'x [m]'; set ylabel 'y [m]'\n"
     << "set xrange [" << view.x0 << ':' << view.x1 << "]; set yrange [" << view.y0 << ':' << view.y1 << "]\n"
     << "plot '" << csv
     << "' every ::1 using 2:3 with lines lw 2 title 'CoM', '' every ::1 using 8:9 with points "
        "pt 7 ps 0.4 title 'ZMP', '' every ::1 using ($15==1&&$13<0?$6:1/0):7 with points pt 5 ps 1.5 title "
        "'left steps', '' every ::1 using ($15==1&&$13>0?$6:1/0):7 with points pt 4 ps 1.5 title 'right "
        "steps'\n"
     << "set autoscale xy\nset xlabel 't [s]'\n"
     << plot_panel(0.57, 0.37) << "set title 'forward: CoM, ZMP and support foot x'; set ylabel 'x [m]'\n"
     << "plot '" << csv
     << "' every ::1 using 1:6 with steps lw 3 lc 3 title 'support foot x', '' every ::1 "
        "using 1:8 with lines lc 2 title 'ZMP x', '' every ::1 using 1:2 with lines lw 2 lc 1 title 'CoM x'\n"
     << plot_panel(0.29, 0.09) << "set title 'lateral: CoM, ZMP and support foot y'; set ylabel 'y [m]'\n"
     << "plot '" << csv
     << "' every ::1 using 1:7 with steps lw 3 lc 3 title 'support foot y', '' every ::1 "
        "using 1:9 with lines lc 2 title 'ZMP y', '' every ::1 using 1:3 with lines lw 2 lc 1 title 'CoM y'\n"
     << "unset multiplot\n";
  gp.close();
  const std::string cmd = "gnuplot '" + script + "'";
  return std::system(cmd.c_str()) == 0;
}

int sweep(const WalkConfig<double>& base) {
  WalkConfig<double> cfg = base;
  cfg.command = {0, 0};
  cfg.push_count = 0;
  nlohmann::ordered_json directions = nlohmann::ordered_json::array();
  for (int d = 0; d < 8; ++d) {
    const double angle = d * 3.14159265358979323846 / 4;
    cfg.balance = true;
    const double on = capstep::sim::max_recoverable_push(cfg, angle);
    cfg.balance = false;
    const double off = capstep::sim::max_recoverable_push(cfg, angle);
    directions.push_back({{"direction_deg", d * 45}, {"max_push_on", on}, {"max_push_off", off}});
  }
  std::cout << nlohmann::ordered_json{{"sweep", directions}}.dump() << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace cx = capstep_examples;
  WalkConfig<double> cfg;
  bool do_sweep = false;
  std::string csv_path, plot_path;
  std::vector<std::string> pushes;
  CLI::App app(kDescription, "capstep_lipm_walk");
  cx::apply_style(app);
  app.add_option("--vx", cfg.command.vx, "forward command [m/s]")->check(cx::finite());
  app.add_option("--vy", cfg.command.vy, "lateral command [m/s]")->check(cx::finite());
  app.add_option("--duration", cfg.duration, "simulated time [s]")->check(cx::positive());
  app.add_option("--rate", cfg.rate, "controller rate [Hz]")->check(cx::finite_in(1, 10000));
  cx::add_on_off(app, "--balance", cfg.balance, "the capture-step balance feedback");
  cx::add_repeatable(app, "--push", pushes, "T:DVX:DVY",
                     "a velocity change [m/s] of the CoM at T [s], at most 16");
  app.add_option("--noise", cfg.noise, "sigma of the measured CoM position noise [m]")
      ->check(cx::finite_in(0, HUGE_VAL));
  app.add_option("--seed", cfg.seed, "the noise's seed");
  app.add_option("--csv", csv_path, "the run's log as CSV");
  app.add_option("--plot", plot_path, "a PNG plot of the run (gnuplot)");
  app.add_option("--observer-bw", cfg.observer_bandwidth, "the state observer's bandwidth [rad/s]")
      ->check(cx::finite());
  app.add_option("--min-step-time", cfg.limits.min_step_time, "the shortest step [s]")
      ->check(cx::finite_in(0, 1));
  app.add_flag("--sweep", do_sweep, "the largest recoverable push in 8 directions, balance on and off");
  app.callback([&] {
    for (const std::string& p : pushes) {
      double v[3] = {};
      if (!cx::finite_fields(p, ':', 3, v) || !cfg.add_push(v[0], v[1], v[2]))
        throw CLI::ValidationError("--push takes T:DVX:DVY (finite numbers; at most " +
                                   std::to_string(capstep::sim::max_pushes) + "), got '" + p + "'");
    }
  });
  if (const int code = cx::parse(app, argc, argv); code >= 0) return code;
  if (do_sweep) return sweep(cfg);

  if (!plot_path.empty() && csv_path.empty()) csv_path = plot_path + ".csv";
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    if (!csv) {
      std::cerr << "capstep_lipm_walk: cannot write " << csv_path << '\n';
      return 1;
    }
    csv << kCsvHeader;
  }
  std::vector<capstep_examples::TopViewPoint> top_view;
  const WalkResult<double> r = capstep::sim::run_walk(
      cfg, CsvLog{csv.is_open() ? &csv : nullptr, plot_path.empty() ? nullptr : &top_view});
  csv.close();
  nlohmann::ordered_json result = {{"fell", r.fell},           {"mean_vx", r.mean_vx},
                                   {"mean_vy", r.mean_vy},     {"steps", r.steps},
                                   {"recovered", r.recovered}, {"steps_to_recover", nullptr}};
  if (r.steps_to_recover >= 0) result["steps_to_recover"] = r.steps_to_recover;
  std::cout << result.dump() << '\n';
  if (!plot_path.empty() && !write_plot(plot_path, csv_path, top_view)) {
    std::cerr << "capstep_lipm_walk: gnuplot failed (is gnuplot-nox installed?)\n";
    return 1;
  }
  return 0;
}
