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

#include <capstep/sim/lipm_walk.hpp>

namespace {

using capstep::sim::CycleLog;
using capstep::sim::WalkConfig;
using capstep::sim::WalkResult;

void usage() {
  std::cerr << "usage: capstep_lipm_walk [--vx M_S] [--vy M_S] [--duration S] [--rate HZ]\n"
               "                         [--balance on|off] [--push T:DVX:DVY]... [--noise SIGMA_M]\n"
               "                         [--seed N] [--csv FILE] [--plot FILE] [--observer-bw RAD_S]\n"
               "                         [--min-step-time S]\n"
               "       capstep_lipm_walk --sweep [--rate HZ] [--observer-bw RAD_S] [--min-step-time S]\n";
}

bool parse_double(const char* text, double& out) {
  char* end = nullptr;
  out = std::strtod(text, &end);
  return end != text && *end == '\0' && std::isfinite(out);
}

std::string json_number(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

struct CsvLog {
  std::ofstream* out;
  void operator()(const CycleLog<double>& l) const {
    if (out == nullptr) return;
    const auto& o = *l.output;
    *out << l.time << ',' << l.com.position.x() << ',' << l.com.position.y() << ','
         << l.com.velocity.x() << ',' << l.com.velocity.y() << ',' << l.foot.x() << ',' << l.foot.y()
         << ',' << l.zmp.x() << ',' << l.zmp.y() << ',' << l.footstep.x() << ',' << l.footstep.y()
         << ',' << o.remaining_time << ',' << o.support_side << ',' << o.phase << ','
         << (o.exchanged ? 1 : 0) << ',' << o.viability.margin << ',' << capstep::to_string(o.status)
         << '\n';
  }
};

const char* kCsvHeader =
    "time,com_x,com_y,com_vx,com_vy,foot_x,foot_y,zmp_x,zmp_y,target_x,target_y,remaining_time,"
    "support_side,phase,exchanged,viability_margin,status\n";

bool write_plot(const std::string& plot, const std::string& csv) {
  const std::string script = plot + ".gp";
  std::ofstream gp(script);
  if (!gp) return false;
  gp << "set terminal pngcairo size 1400,1000\n"
     << "set output '" << plot << "'\n"
     << "set termoption noenhanced\n"
     << "set datafile separator ','\n"
     << "set key autotitle columnhead outside\n"
     << "set multiplot layout 3,1 title 'capstep_lipm_walk: CoM, ZMP and footsteps'\n"
     << "set xlabel 't [s]'; set ylabel 'x [m]'\n"
     << "plot '" << csv << "' using 1:2 with lines lw 2 title 'CoM x', '' using 1:8 with lines "
        "title 'ZMP x', '' using 1:6 with steps lw 2 title 'support foot x'\n"
     << "set ylabel 'y [m]'\n"
     << "plot '" << csv << "' using 1:3 with lines lw 2 title 'CoM y', '' using 1:9 with lines "
        "title 'ZMP y', '' using 1:7 with steps lw 2 title 'support foot y'\n"
     << "set xlabel 'x [m]'; set ylabel 'y [m]'; set size ratio -1\n"
     << "plot '" << csv << "' using 2:3 with lines lw 2 title 'CoM (top view)', '' using "
        "($15==1?$6:1/0):($15==1?$7:1/0) with points pt 5 ps 1.5 title 'footsteps', '' using 8:9 "
        "with dots title 'ZMP'\n"
     << "unset multiplot\n";
  gp.close();
  const std::string cmd = "gnuplot '" + script + "'";
  return std::system(cmd.c_str()) == 0;
}

int sweep(const WalkConfig<double>& base) {
  WalkConfig<double> cfg = base;
  cfg.command = {0, 0};
  cfg.push_count = 0;
  std::cout << "{\"sweep\":[";
  for (int d = 0; d < 8; ++d) {
    const double angle = d * 3.14159265358979323846 / 4;
    cfg.balance = true;
    const double on = capstep::sim::max_recoverable_push(cfg, angle);
    cfg.balance = false;
    const double off = capstep::sim::max_recoverable_push(cfg, angle);
    std::cout << (d ? "," : "") << "{\"direction_deg\":" << d * 45
              << ",\"max_push_on\":" << json_number(on) << ",\"max_push_off\":" << json_number(off)
              << "}";
  }
  std::cout << "]}\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  WalkConfig<double> cfg;
  bool do_sweep = false;
  std::string csv_path, plot_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](double& out) {
      if (i + 1 >= argc || !parse_double(argv[++i], out)) {
        std::cerr << "capstep_lipm_walk: " << arg << " needs a number\n";
        std::exit(2);
      }
    };
    double v = 0;
    if (arg == "--vx") { value(v); cfg.command.vx = v; }
    else if (arg == "--vy") { value(v); cfg.command.vy = v; }
    else if (arg == "--duration") { value(v); cfg.duration = v; }
    else if (arg == "--rate") { value(v); cfg.rate = v; }
    else if (arg == "--noise") { value(v); cfg.noise = v; }
    else if (arg == "--observer-bw") { value(v); cfg.observer_bandwidth = v; }
    else if (arg == "--min-step-time") { value(v); cfg.limits.min_step_time = v; }
    else if (arg == "--seed") { value(v); cfg.seed = static_cast<std::uint64_t>(v); }
    else if (arg == "--balance" && i + 1 < argc) {
      const std::string b = argv[++i];
      if (b != "on" && b != "off") { usage(); return 2; }
      cfg.balance = b == "on";
    } else if (arg == "--push" && i + 1 < argc) {
      double t = 0, dvx = 0, dvy = 0;
      char extra = 0;
      if (std::sscanf(argv[++i], "%lf:%lf:%lf%c", &t, &dvx, &dvy, &extra) != 3 ||
          !cfg.add_push(t, dvx, dvy)) {
        std::cerr << "capstep_lipm_walk: --push T:DVX:DVY (at most " << capstep::sim::max_pushes
                  << ")\n";
        return 2;
      }
    } else if (arg == "--csv" && i + 1 < argc) { csv_path = argv[++i]; }
    else if (arg == "--plot" && i + 1 < argc) { plot_path = argv[++i]; }
    else if (arg == "--sweep") { do_sweep = true; }
    else if (arg == "--help" || arg == "-h") { usage(); return 0; }
    else { usage(); return 2; }
  }
  if (!(cfg.rate >= 1 && cfg.rate <= 10000) || !(cfg.duration > 0) || !(cfg.noise >= 0) ||
      !(cfg.limits.min_step_time >= 0 && cfg.limits.min_step_time <= 1)) {
    std::cerr << "capstep_lipm_walk: need 1 <= rate <= 10000, duration > 0, noise >= 0, "
                 "0 <= min-step-time <= 1\n";
    return 2;
  }
  if (do_sweep) return sweep(cfg);

  if (!plot_path.empty() && csv_path.empty()) csv_path = plot_path + ".csv";
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    if (!csv) { std::cerr << "capstep_lipm_walk: cannot write " << csv_path << '\n'; return 1; }
    csv << kCsvHeader;
  }
  const WalkResult<double> r = capstep::sim::run_walk(cfg, CsvLog{csv.is_open() ? &csv : nullptr});
  csv.close();
  std::cout << "{\"fell\":" << (r.fell ? "true" : "false") << ",\"mean_vx\":" << json_number(r.mean_vx)
            << ",\"mean_vy\":" << json_number(r.mean_vy) << ",\"steps\":" << r.steps
            << ",\"recovered\":" << (r.recovered ? "true" : "false") << ",\"steps_to_recover\":"
            << (r.steps_to_recover >= 0 ? std::to_string(r.steps_to_recover) : std::string("null"))
            << "}\n";
  if (!plot_path.empty() && !write_plot(plot_path, csv_path)) {
    std::cerr << "capstep_lipm_walk: gnuplot failed (is gnuplot-nox installed?)\n";
    return 1;
  }
  return 0;
}
