// capstep_sim: drives a MuJoCo humanoid with a joint-target source and reports what happened.
//
//   capstep_sim [--model FILE.xml] [--leg-joints 12 names] [--vx M_S] [--vy M_S] [--vyaw RAD_S]
//               [--schedule T:VX:VY:VYAW,...] [--duration S] [--rate HZ] [--balance on|off]
//               [--push T:FX:FY:DUR]... [--noise on|off] [--seed N] [--json] [--csv FILE]
//               [--plot FILE] [--gif FILE] [--source standing|open_loop] [--servo-correction on|off]
//               [--set NAME=VALUE]...
//   capstep_sim --scenario FILE.json [options that override the file's]
//   capstep_sim --push-sweep [--json]
//   capstep_sim --walk-table [--seeds N] [--model ... --leg-joints ...]
//   capstep_sim --help
//
// The joint targets come from capstep's walker (gait/walker.hpp, the default) or from a placeholder
// source: `standing` (closed-form leg geometry) or `open_loop` (sinusoidal stepping without
// feedback, to validate the model); --balance has no effect on those. --servo-correction on wraps
// any source in the servo-lag target correction of thesis 5.3.2 (off by default). --set
// overrides one walker parameter (walker_source.hpp lists them).
// --schedule changes the command during the run; the JSON then has each segment's mean velocity
// (after a settling window, simulation.hpp). A command beyond the walker's limits is reported
// (stderr, JSON command_clamped) and walked clamped, as the walker clamps it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "../cli_style.hpp"
#include "joint_sources.hpp"
#include "metrics_json.hpp"
#include "outputs.hpp"
#include "robot.hpp"
#include "scenario.hpp"
#include "simulation.hpp"
#include "walker_source.hpp"

namespace {

using namespace capstep_sim;

struct Options {
  std::string model = std::string(CAPSTEP_SIM_MODEL_DIR) + "/darwin_class.xml";
  std::array<std::string, kLegJoints> leg_joints = default_leg_joint_names();
  SimConfig config;
  bool balance = true;
  bool json = false;
  bool push_sweep = false;
  bool walk_table = false;
  int table_seeds = 0;  ///< --seeds: noisy runs per command of the walk table (seeds 1..N, 60 s)
  std::string csv, plot, gif;
  std::string source = "walker";
  bool servo_correction = false;  ///< --servo-correction: thesis 5.3.2 around the source
  std::vector<std::pair<std::string, double>> settings;  ///< --set NAME=VALUE (walker parameters)
};

const char kDescription[] =
    "usage: capstep_sim [--model FILE.xml] [--leg-joints 12 names] [--vx M_S] [--vy M_S]\n"
    "                   [--vyaw RAD_S] [--schedule T:VX:VY:VYAW,...] [--duration S] [--rate HZ]\n"
    "                   [--balance on|off] [--push T:FX:FY:DUR]... [--noise on|off] [--seed N]\n"
    "                   [--json] [--csv FILE] [--plot FILE] [--gif FILE]\n"
    "                   [--source standing|open_loop] [--servo-correction on|off] [--set NAME=VALUE]...\n"
    "       capstep_sim --scenario FILE.json [options that override the file's]\n"
    "       capstep_sim --push-sweep [--json]\n"
    "       capstep_sim --walk-table [--seeds N] [--model FILE.xml --leg-joints ...]\n"
    "       capstep_sim --help\n"
    "Drives a MuJoCo humanoid with a joint-target source and reports what happened;\n"
    "docs/simulation.md describes every option.";

/// A bad value found after parsing: CLI11's error, so it is reported like the parser's own.
[[noreturn]] void reject(const std::string& message) { throw CLI::ValidationError(message); }

std::string format_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

/// One field of a colon-separated value as a number.
bool field_number(const std::string& text, double& value) { return CLI::detail::lexical_cast(text, value); }

/// One schedule entry (start, vx, vy, vyaw; finite) after the others: start >= 0, strictly later.
template <typename Fail>
void add_schedule_entry(std::vector<ScheduleEntry>& out, const double* v, const Fail& fail) {
  if (v[0] < 0) fail("T is negative");
  if (!out.empty() && !(v[0] > out.back().start))
    fail("T is not after the previous entry's " + format_number(out.back().start) + " s");
  out.push_back({v[0], Command{v[1], v[2], v[3]}});
}

/// --schedule T:VX:VY:VYAW,...: finite numbers, T >= 0 strictly increasing.
std::vector<ScheduleEntry> parse_schedule(const std::string& text) {
  std::vector<ScheduleEntry> out;
  const std::vector<std::string> entries = capstep_examples::split_fields(text, ',');
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const std::string& entry = entries[k];
    auto fail = [&](const std::string& why) {
      reject("--schedule entry " + std::to_string(k + 1) + " '" + entry + "': " + why);
    };
    const std::vector<std::string> fields = capstep_examples::split_fields(entry, ':');
    if (fields.size() != 4)
      fail("takes T:VX:VY:VYAW (s, m/s, m/s, rad/s), got " + std::to_string(fields.size()) + " fields");
    const char* names[4] = {"T", "VX", "VY", "VYAW"};
    double v[4];
    for (int f = 0; f < 4; ++f) {
      if (!field_number(fields[f], v[f])) fail(std::string(names[f]) + " is not a number");
      if (!std::isfinite(v[f])) fail(std::string(names[f]) + " is not finite");
    }
    add_schedule_entry(out, v, fail);
  }
  return out;
}

/// --push T:FX:FY:DUR: finite numbers, DUR > 0.
Push parse_push(const std::string& text) {
  double v[4] = {};
  if (!capstep_examples::finite_fields(text, ':', 4, v) || !(v[3] > 0))
    reject("--push takes T:FX:FY:DUR (s, N, N, s; finite, DUR > 0), got '" + text + "'");
  return Push{v[0], v[1], v[2], v[3]};
}

/// --set NAME=VALUE.
std::pair<std::string, double> parse_setting(const std::string& text) {
  const std::size_t eq = text.find('=');
  double v = 0;
  if (eq == std::string::npos || !field_number(text.substr(eq + 1), v) || !std::isfinite(v))
    reject("--set takes NAME=VALUE with a finite VALUE, got '" + text + "'");
  return {text.substr(0, eq), v};
}

/// The scenario file's values into `o`, each unless the command line gives it (`given`).
template <typename Given>
void apply_scenario(const Scenario& s, const Given& given, Options& o) {
  if (s.model && !given("--model")) o.model = *s.model;
  if (s.leg_joints && !given("--leg-joints"))
    std::copy(s.leg_joints->begin(), s.leg_joints->end(), o.leg_joints.begin());
  const bool command_given = given("--vx") || given("--vy") || given("--vyaw") || given("--schedule");
  if (s.command && !command_given) o.config.command = *s.command;
  if (s.schedule && !command_given) {
    o.config.schedule.clear();
    for (std::size_t k = 0; k < s.schedule->size(); ++k)
      add_schedule_entry(o.config.schedule, (*s.schedule)[k].data(), [&](const std::string& why) {
        reject("--scenario: schedule[" + std::to_string(k) + "]: " + why);
      });
  }
  if (s.pushes && !given("--push")) o.config.pushes = *s.pushes;
  if (s.noise && !given("--noise")) o.config.noise = *s.noise;
  if (s.balance && !given("--balance")) o.balance = *s.balance;
  if (s.seed && !given("--seed")) o.config.seed = *s.seed;
  if (s.duration && !given("--duration")) o.config.duration = *s.duration;
  if (s.rate && !given("--rate")) o.config.rate = *s.rate;
  if (s.settings) o.settings.insert(o.settings.begin(), s.settings->begin(), s.settings->end());
}

/// The command line into `o`; -1 to go on, else the exit code (capstep_examples::parse).
int parse(int argc, char** argv, Options& o) {
  namespace cx = capstep_examples;
  o.config.duration = 20;
  CLI::App app(kDescription, "capstep_sim");
  cx::apply_style(app);
  std::vector<std::string> leg_joints, pushes, settings;
  std::string schedule;
  std::string scenario;
  app.add_option("--scenario", scenario,
                 "a run as a JSON file (docs/simulation.md, examples/sim/scenarios); options given on the "
                 "command line override its values")
      ->check(CLI::ExistingFile);
  app.add_option("--model", o.model, "the MJCF model");
  app.add_option("--leg-joints", leg_joints,
                 "the MJCF's 12 leg joints, space- or comma-separated: hip yaw, hip roll, hip pitch, knee, "
                 "ankle pitch, ankle roll, left leg first")
      ->delimiter(',')
      ->type_name("N1 ... N12")
      ->default_str("");
  auto* vx = app.add_option("--vx", o.config.command.vx, "forward command of the whole run [m/s]")
                 ->check(cx::finite());
  auto* vy = app.add_option("--vy", o.config.command.vy, "lateral command [m/s]")->check(cx::finite());
  auto* vyaw =
      app.add_option("--vyaw", o.config.command.vyaw, "turning command [rad/s]")->check(cx::finite());
  auto* sched = app.add_option("--schedule", schedule,
                               "the command from time T [s] on, T strictly increasing; zero before the "
                               "first T (e.g. 0:0:0:0,2:0.1:0:0,8:0:0:0)")
                    ->type_name("T:VX:VY:VYAW,...");
  app.add_option("--duration", o.config.duration, "simulated time [s]")->check(cx::positive());
  app.add_option("--rate", o.config.rate, "control rate [Hz]")->check(cx::finite_in(10, 1000));
  cx::add_on_off(app, "--balance", o.balance, "the walker's balance feedback");
  cx::add_on_off(app, "--noise", o.config.noise, "sensor noise");
  app.add_option("--seed", o.config.seed, "the noise's seed");
  cx::add_repeatable(app, "--push", pushes, "T:FX:FY:DUR", "a force [N] on the torso at T [s] for DUR [s]");
  app.add_flag("--json", o.json, "metrics (and per-segment mean velocities) as JSON on stdout");
  app.add_option("--csv", o.csv, "the recorded run as CSV");
  app.add_option("--plot", o.plot, "a PNG plot of the run (gnuplot)");
  app.add_option("--gif", o.gif, "an animated GIF of the run");
  app.add_option("--source", o.source, "the joint-target source")
      ->check(CLI::IsMember({"walker", "standing", "open_loop"}));
  cx::add_on_off(app, "--servo-correction", o.servo_correction, "the servo-lag correction of thesis 5.3.2");
  cx::add_repeatable(app, "--set", settings, "NAME=VALUE",
                     "a walker parameter (examples/sim/walker_source.hpp)");
  app.add_flag("--push-sweep", o.push_sweep, "the largest recoverable impulse in 8 directions");
  app.add_flag("--walk-table", o.walk_table,
               "the walk table: 30 s per command, no fall and each commanded component within 15%");
  app.add_option("--seeds", o.table_seeds, "--walk-table: noisy 60 s runs per command, seeds 1..N")
      ->check(CLI::Range(0, 100));
  app.callback([&] {
    if (*sched && (*vx || *vy || *vyaw))
      reject("--schedule replaces --vx/--vy/--vyaw (give the command as a schedule entry 0:VX:VY:VYAW)");
    if (app.count("--leg-joints") > 0) {
      if (leg_joints.size() != static_cast<std::size_t>(kLegJoints))
        reject("--leg-joints takes " + std::to_string(kLegJoints) +
               " joint names (space- or comma-separated), got " + std::to_string(leg_joints.size()));
      std::copy(leg_joints.begin(), leg_joints.end(), o.leg_joints.begin());
    }
    if (!schedule.empty()) o.config.schedule = parse_schedule(schedule);
    for (const std::string& p : pushes) o.config.pushes.push_back(parse_push(p));
    for (const std::string& s : settings) o.settings.push_back(parse_setting(s));
    if (!scenario.empty()) {
      try {
        apply_scenario(
            load_scenario(scenario), [&](const char* option) { return app.count(option) > 0; }, o);
      } catch (const std::runtime_error& e) {
        reject(e.what());
      }
    }
    if (!o.config.schedule.empty() && !(o.config.schedule.back().start < o.config.duration))
      reject("--schedule entry " + std::to_string(o.config.schedule.size()) + " starts at " +
             format_number(o.config.schedule.back().start) +
             " s, not before the end of the run (--duration " + format_number(o.config.duration) + " s)");
  });
  return cx::parse(app, argc, argv);
}

/// The walker's parameters for the robot: derived from its description, then the --set overrides.
capstep::gait::WalkerParamsd walker_params(const Options& o, const Robot& robot) {
  capstep::gait::WalkerParamsd params = walker_params_for(robot, o.balance, o.config.rate);
  for (const auto& [name, v] : o.settings)
    if (!set_walker_param(params, name, v)) {
      std::fprintf(stderr, "capstep_sim: --set: unknown walker parameter %s\n", name.c_str());
      std::exit(capstep_examples::kBadCommandLine);
    }
  return params;
}

std::unique_ptr<JointTargetSource> make_source(const Options& o, const Robot& robot) {
  const LegLayout layout = leg_layout(robot);
  const auto& dims = layout.legs;
  if (o.source == "standing") {
    const double leg = std::min(dims[0].thigh + dims[0].shin, dims[1].thigh + dims[1].shin);
    return std::make_unique<StandingSource>(layout, 0.95 * leg + dims[0].ankle_to_sole);
  }
  if (o.source == "walker") return std::make_unique<WalkerSource>(robot, walker_params(o, robot));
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
    trial.config.schedule.clear();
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

/// The walk table (issue 11): each command 30 s without noise, then (--seeds N) 60 s with sensor
/// noise for seeds 1..N; a run passes when it does not fall and each commanded component's mean
/// velocity is within 15% of the command. Prints a Markdown table; exit status 0 when all pass.
int walk_table(const Options& o, Robot& robot) {
  const std::array<Command, 9> commands = walk_table_commands(walker_params(o, robot).limits.max_velocity_y);
  std::printf(
      "%s\n\n| command vx vy vyaw | seed | fell [s] | mean vx | mean vy | mean vyaw | worst error | pass |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- |\n",
      o.model.substr(o.model.find_last_of('/') + 1).c_str());
  int runs = 0, passed = 0;
  for (const Command& c : commands) {
    for (int seed = 0; seed <= o.table_seeds; ++seed) {
      Options trial = o;
      trial.config.command = c;
      trial.config.schedule.clear();
      trial.config.record = false;
      trial.config.noise = seed > 0;
      trial.config.seed = static_cast<std::uint64_t>(seed);
      trial.config.duration = seed > 0 ? 60 : 30;
      auto source = make_source(trial, robot);
      const Metrics m = run_simulation(robot, *source, trial.config).metrics;
      const SegmentMetrics& seg = m.segments.back();
      double worst = 0;  // largest relative error of a commanded component
      const double pairs[3][2] = {{c.vx, seg.mean_vx}, {c.vy, seg.mean_vy}, {c.vyaw, seg.mean_vyaw}};
      for (const auto& pr : pairs)
        if (pr[0] != 0)
          worst = std::max(worst, std::isfinite(pr[1]) ? std::fabs(pr[1] - pr[0]) / std::fabs(pr[0]) : 1e9);
      const bool pass = !m.fell && worst <= 0.15;
      ++runs;
      passed += pass ? 1 : 0;
      std::printf("| %g %g %g | %s | %s | %.3f | %.3f | %.3f | %.0f%% | %s |\n", c.vx, c.vy, c.vyaw,
                  seed > 0 ? std::to_string(seed).c_str() : "-",
                  m.fell ? format_number(m.time_to_fall).c_str() : "-", seg.mean_vx, seg.mean_vy,
                  seg.mean_vyaw, 100 * std::min(worst, 9.99), pass ? "yes" : "**no**");
      std::fflush(stdout);
    }
  }
  std::printf("\n%d of %d runs pass\n", passed, runs);
  return passed == runs ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const int code = parse(argc, argv, o); code >= 0) return code;
  Robot robot;
  std::string error;
  if (!robot.load(o.model, o.leg_joints, error)) {
    std::fprintf(stderr, "capstep_sim: %s\n", error.c_str());
    return 1;
  }
  for (int side = 0; side < 2; ++side) {
    const LegDimensions& dim = robot.legs[side].dimensions;
    if (dim.closed_form_layout) continue;
    if (o.source == "walker") {  // the walker models such a leg from its axes (numeric IK)
      std::fprintf(stderr, "capstep_sim: %s: the walker solves the legs with the numeric IK\n",
                   describe_leg_layout(side, dim).c_str());
      continue;
    }
    std::fprintf(stderr,
                 "capstep_sim: %s; the placeholder sources need the closed-form leg: hip axes meeting "
                 "in one point and ankle axes in another within 1 mm, joint axes along the torso's x/y/z "
                 "at the zero pose, the hip joints yaw -> roll -> pitch from the torso\n",
                 describe_leg_layout(side, dim).c_str());
    return 1;
  }
  std::fprintf(stderr, "capstep_sim: %s, %.3f kg, source '%s'%s\n", o.model.c_str(), robot.total_mass,
               o.source.c_str(), o.source == "walker" ? "" : " (placeholder, not the capture-step walker)");
  if (o.source == "walker") {  // D23: servos too soft for the robot to stand on them
    const double margin = capstep::gait::derive_walker_params(robot.description).ankle_stiffness_margin;
    if (margin > 0 && margin < 1) {
      std::fprintf(stderr,
                   "capstep_sim: warning: the ankle pitch servos hold %.2f of the torque that a lean "
                   "takes (2 kp / (M g h_a), D23): the walker will not keep this robot upright\n",
                   margin);
    }
  }

  if (o.walk_table) return walk_table(o, robot);
  if (o.push_sweep) {
    nlohmann::ordered_json sweep = nlohmann::ordered_json::array();
    for (int k = 0; k < 8; ++k) {
      const double direction = 45.0 * k;
      Options on = o, off = o;
      on.balance = true;
      off.balance = false;
      const double i_on = max_impulse(on, robot, direction), i_off = max_impulse(off, robot, direction);
      std::fprintf(stderr, "direction %5.1f deg: max impulse %.3f N*s (balance on), %.3f N*s (off)\n",
                   direction, i_on, i_off);
      sweep.push_back({{"direction_deg", direction}, {"max_impulse_on", i_on}, {"max_impulse_off", i_off}});
    }
    const nlohmann::ordered_json out = {{"sweep", sweep}, {"source", o.source}};
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }

  o.config.record = !o.csv.empty() || !o.plot.empty() || !o.gif.empty();
  auto source = make_source(o, robot);
  ServoCorrected corrected(*source, capstep::gait::ServoCorrectionParamsd{});
  const bool wrap = o.servo_correction;
  JointTargetSource& driver = wrap ? static_cast<JointTargetSource&>(corrected) : *source;
  // Commands beyond the source's limits: reported, the source clamps them as it always does.
  const std::vector<ScheduleEntry> schedule = effective_schedule(o.config);
  std::vector<std::vector<CommandClamp>> clamps;
  for (const ScheduleEntry& entry : schedule) {
    clamps.push_back(source->command_clamps(entry.command));
    for (const CommandClamp& c : clamps.back()) {
      const char* unit = std::strcmp(c.component, "vyaw") == 0 ? "rad/s" : "m/s";
      std::fprintf(stderr, "capstep_sim: command %s %g %s%s clamped to %g %s (%s)\n", c.component,
                   c.commanded, unit,
                   schedule.size() > 1 ? (" from " + format_number(entry.start) + " s").c_str() : "", c.used,
                   unit, c.limit);
    }
  }
  const SimResult result = run_simulation(robot, driver, o.config);
  const Metrics& m = result.metrics;
  std::fprintf(stderr,
               "simulated %.2f s in %.2f s wall (x%.1f); fell %s; mean vx %.3f vy %.3f m/s, vyaw %.3f rad/s; "
               "CoM height %.4f [%.4f, %.4f] m; saturation %.1f%%; foot slip %.4f m/s\n",
               m.simulated, m.wall, m.wall > 0 ? m.simulated / m.wall : 0.0, m.fell ? "yes" : "no", m.mean_vx,
               m.mean_vy, m.mean_vyaw, m.com_height_mean, m.com_height_min, m.com_height_max,
               100 * m.saturation, m.foot_slip);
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
  if (schedule.size() > 1) {
    for (const SegmentMetrics& seg : m.segments)
      std::fprintf(stderr,
                   "segment %.2f-%.2f s: command vx %g vy %g vyaw %g; mean from %.2f s: vx %.3f vy %.3f m/s, "
                   "vyaw %.3f rad/s\n",
                   seg.start, seg.end, seg.command.vx, seg.command.vy, seg.command.vyaw, seg.measured_from,
                   seg.mean_vx, seg.mean_vy, seg.mean_vyaw);
  }
  if (o.json) std::printf("%s\n", metrics_json(m, source->name(), clamps).dump().c_str());
  return status;
}
