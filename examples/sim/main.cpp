// capstep_sim: drives a MuJoCo humanoid with a joint-target source and reports what happened.
//
//   capstep_sim [--model FILE.xml] [--leg-joints 12 names] [--vx M_S] [--vy M_S] [--vyaw RAD_S]
//               [--duration S] [--rate HZ] [--balance on|off] [--push T:FX:FY:DUR]...
//               [--noise on|off] [--seed N] [--json] [--csv FILE] [--plot FILE] [--gif FILE]
//               [--source standing|open_loop] [--servo-correction on|off] [--set NAME=VALUE]...
//   capstep_sim --push-sweep [--json]
//
// The joint targets come from capstep's walker (gait/walker.hpp, the default) or from a placeholder
// source: `standing` (closed-form leg geometry) or `open_loop` (sinusoidal stepping without
// feedback, to validate the model); --balance has no effect on those. --servo-correction is on by
// default for the walker. --set overrides one walker parameter (walker_source.hpp lists them).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "joint_sources.hpp"
#include "outputs.hpp"
#include "robot.hpp"
#include "simulation.hpp"
#ifdef CAPSTEP_SIM_HAVE_WALKER
#include "walker_source.hpp"
#endif

namespace {

using namespace capstep_sim;

struct Options {
  std::string model = std::string(CAPSTEP_SIM_MODEL_DIR) + "/darwin_class.xml";
  std::array<std::string, kLegJoints> leg_joints = default_leg_joint_names();
  SimConfig config;
  bool balance = true;
  bool json = false;
  bool push_sweep = false;
  std::string csv, plot, gif;
#ifdef CAPSTEP_SIM_HAVE_WALKER
  std::string source = "walker";
#else
  std::string source = "open_loop";
#endif
  int servo_correction = -1;  ///< --servo-correction: -1 unset (on for the walker, off otherwise)
  std::vector<std::pair<std::string, double>> settings;  ///< --set NAME=VALUE (walker parameters)
};

[[noreturn]] void usage(const char* message) {
  std::fprintf(stderr,
               "capstep_sim: %s\n"
               "usage: capstep_sim [--model FILE.xml] [--leg-joints 12 names] [--vx M_S] [--vy M_S]\n"
               "                   [--vyaw RAD_S] [--duration S] [--rate HZ] [--balance on|off]\n"
               "                   [--push T:FX:FY:DUR]... [--noise on|off] [--seed N] [--json]\n"
               "                   [--csv FILE] [--plot FILE] [--gif FILE] [--source standing|open_loop]\n"
               "                   [--servo-correction on|off] [--set NAME=VALUE]...\n"
               "       capstep_sim --push-sweep [--json]\n",
               message);
  std::exit(2);
}

double parse_number(const char* text, const char* option) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(v)) usage((std::string("bad number for ") + option).c_str());
  return v;
}

bool parse_on_off(const char* text, const char* option) {
  if (std::strcmp(text, "on") == 0) return true;
  if (std::strcmp(text, "off") == 0) return false;
  usage((std::string(option) + " takes on or off").c_str());
}

Options parse(int argc, char** argv) {
  Options o;
  o.config.duration = 20;
  auto value = [&](int& i) -> const char* {
    if (i + 1 >= argc) usage((std::string(argv[i]) + " needs a value").c_str());
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--model") {
      o.model = value(i);
    } else if (a == "--leg-joints") {
      for (int k = 0; k < kLegJoints; ++k) o.leg_joints[k] = value(i);
    } else if (a == "--vx") {
      o.config.command.vx = parse_number(value(i), "--vx");
    } else if (a == "--vy") {
      o.config.command.vy = parse_number(value(i), "--vy");
    } else if (a == "--vyaw") {
      o.config.command.vyaw = parse_number(value(i), "--vyaw");
    } else if (a == "--duration") {
      o.config.duration = parse_number(value(i), "--duration");
      if (!(o.config.duration > 0)) usage("--duration must be positive");
    } else if (a == "--rate") {
      o.config.rate = parse_number(value(i), "--rate");
      if (!(o.config.rate >= 10 && o.config.rate <= 1000)) usage("--rate must be in [10, 1000] Hz");
    } else if (a == "--balance") {
      o.balance = parse_on_off(value(i), "--balance");
    } else if (a == "--noise") {
      o.config.noise = parse_on_off(value(i), "--noise");
    } else if (a == "--seed") {
      o.config.seed = static_cast<std::uint64_t>(parse_number(value(i), "--seed"));
    } else if (a == "--push") {
      Push p;
      const char* text = value(i);
      if (std::sscanf(text, "%lf:%lf:%lf:%lf", &p.time, &p.fx, &p.fy, &p.duration) != 4 || !(p.duration > 0))
        usage("--push takes T:FX:FY:DUR (s, N, N, s)");
      o.config.pushes.push_back(p);
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "--csv") {
      o.csv = value(i);
    } else if (a == "--plot") {
      o.plot = value(i);
    } else if (a == "--gif") {
      o.gif = value(i);
    } else if (a == "--source") {
      o.source = value(i);
      if (o.source != "standing" && o.source != "open_loop" && o.source != "walker")
        usage("--source is walker, standing or open_loop");
#ifndef CAPSTEP_SIM_HAVE_WALKER
      if (o.source == "walker") usage("this build has no walker (its headers are not in the tree yet)");
#endif
    } else if (a == "--servo-correction") {
      o.servo_correction = parse_on_off(value(i), "--servo-correction") ? 1 : 0;
    } else if (a == "--set") {
      const std::string text = value(i);
      const std::size_t eq = text.find('=');
      if (eq == std::string::npos) usage("--set takes NAME=VALUE");
      o.settings.emplace_back(text.substr(0, eq), parse_number(text.c_str() + eq + 1, "--set"));
    } else if (a == "--push-sweep") {
      o.push_sweep = true;
    } else if (a == "--help" || a == "-h") {
      usage("help");
    } else {
      usage(("unknown argument " + a).c_str());
    }
  }
  return o;
}

std::unique_ptr<JointTargetSource> make_source(const Options& o, const Robot& robot) {
  const LegLayout layout = leg_layout(robot);
  const auto& dims = layout.legs;
  if (o.source == "standing") {
    const double leg = std::min(dims[0].thigh + dims[0].shin, dims[1].thigh + dims[1].shin);
    return std::make_unique<StandingSource>(layout, 0.95 * leg + dims[0].ankle_to_sole);
  }
#ifdef CAPSTEP_SIM_HAVE_WALKER
  if (o.source == "walker") {
    capstep::gait::WalkerParamsd params = walker_params_for(robot, o.balance, o.servo_correction != 0);
    for (const auto& [name, v] : o.settings)
      if (!set_walker_param(params, name, v)) usage(("--set: unknown walker parameter " + name).c_str());
    return std::make_unique<WalkerSource>(robot, params);
  }
#endif
  return std::make_unique<OpenLoopGait>(layout, OpenLoopGaitParams{});
}

/// Largest impulse [N*s] in `direction_deg` (a force for 0.1 s, 2.5 s into walking in place) that
/// does not make the robot fall, by bisection.
double max_impulse(const Options& o, Robot& robot, double direction_deg) {
  constexpr double push_time = 2.5, push_duration = 0.1, run = 5.0;
  auto survives = [&](double impulse) {
    Options trial = o;
    trial.config.duration = run;
    trial.config.record = false;
    trial.config.command = Command{};
    const double force = impulse / push_duration, a = direction_deg * M_PI / 180;
    trial.config.pushes = {Push{push_time, force * std::cos(a), force * std::sin(a), push_duration}};
    auto source = make_source(trial, robot);
    return !run_simulation(robot, *source, trial.config).metrics.fell;
  };
  double lo = 0, hi = 3.0;
  if (!survives(lo)) return 0;
  if (survives(hi)) return hi;
  for (int k = 0; k < 7; ++k) {
    const double mid = 0.5 * (lo + hi);
    (survives(mid) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

int main(int argc, char** argv) {
  Options o = parse(argc, argv);
  Robot robot;
  std::string error;
  if (!robot.load(o.model, o.leg_joints, error)) {
    std::fprintf(stderr, "capstep_sim: %s\n", error.c_str());
    return 1;
  }
  for (int side = 0; side < 2; ++side) {
    const LegDimensions& dim = robot.legs[side].dimensions;
    if (!dim.closed_form_layout) {
      std::fprintf(stderr, "capstep_sim: %s; the closed-form leg (walker and placeholders) needs the hip axes "
                           "meeting in one point and the ankle axes in another within 1 mm, with the joint axes "
                           "along the torso's x/y/z at the zero pose\n",
                   describe_geometry_issue(side, dim.geometry).c_str());
      return 1;
    }
  }
  std::fprintf(stderr, "capstep_sim: %s, %.3f kg, source '%s'%s\n", o.model.c_str(), robot.total_mass,
               o.source.c_str(), o.source == "walker" ? "" : " (placeholder, not the capture-step walker)");

  if (o.push_sweep) {
    std::string out = "{\"sweep\":[";
    for (int k = 0; k < 8; ++k) {
      const double direction = 45.0 * k;
      Options on = o, off = o;
      on.balance = true;
      off.balance = false;
      const double i_on = max_impulse(on, robot, direction), i_off = max_impulse(off, robot, direction);
      std::fprintf(stderr, "direction %5.1f deg: max impulse %.3f N*s (balance on), %.3f N*s (off)\n", direction,
                   i_on, i_off);
      char item[160];
      std::snprintf(item, sizeof item, "%s{\"direction_deg\":%g,\"max_impulse_on\":%.4g,\"max_impulse_off\":%.4g}",
                    k == 0 ? "" : ",", direction, i_on, i_off);
      out += item;
    }
    out += "],\"source\":\"" + o.source + "\"}";
    std::printf("%s\n", out.c_str());
    return 0;
  }

  o.config.record = !o.csv.empty() || !o.plot.empty() || !o.gif.empty();
  auto source = make_source(o, robot);
  ServoCorrected corrected(*source, capstep::gait::ServoCorrectionParamsd{});
  // The walker corrects its own targets (WalkerParams::servo_correction); placeholders get a wrapper.
  const bool wrap = o.source != "walker" && o.servo_correction == 1;
  JointTargetSource& driver = wrap ? static_cast<JointTargetSource&>(corrected) : *source;
  const SimResult result = run_simulation(robot, driver, o.config);
  const Metrics& m = result.metrics;
  std::fprintf(stderr,
               "simulated %.2f s in %.2f s wall (x%.1f); fell %s; mean vx %.3f vy %.3f m/s, vyaw %.3f rad/s; "
               "CoM height %.4f [%.4f, %.4f] m; saturation %.1f%%; foot slip %.4f m/s\n",
               m.simulated, m.wall, m.wall > 0 ? m.simulated / m.wall : 0.0, m.fell ? "yes" : "no", m.mean_vx,
               m.mean_vy, m.mean_vyaw, m.com_height_mean, m.com_height_min, m.com_height_max, 100 * m.saturation,
               m.foot_slip);
  int status = 0;
  if (!o.csv.empty() && !write_csv(o.csv, result, robot)) {
    std::fprintf(stderr, "capstep_sim: cannot write %s\n", o.csv.c_str());
    status = 1;
  }
  if (!o.plot.empty() && !write_plot(o.plot, result, robot, error)) {
    std::fprintf(stderr, "capstep_sim: %s\n", error.c_str());
    status = 1;
  }
  if (!o.gif.empty() && !write_gif(o.gif, result, o.config.frame_rate)) {
    std::fprintf(stderr, "capstep_sim: cannot write %s\n", o.gif.c_str());
    status = 1;
  }
  if (o.json) std::printf("%s\n", metrics_json(m, source->name()).c_str());
  return status;
}
