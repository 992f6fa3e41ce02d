// capstep_dxl_walk: drives a joint map's servos on a Dynamixel bus (real port or simulator).
//
//   capstep_dxl_walk --port DEV --map FILE [--baud B] [--protocol 1|2] [--rate HZ]
//                    [--soft-start S] [--vx V --vy V --vyaw W] [--duration S]
//                    [--torque-off-on-exit] [--no-stdin] [--turnaround-us US]
//                    [--stale-cycles N] [--bus-budget-us US] [--trace FILE]
//
// Sequence: ping every mapped servo, torque on, soft start from the present pose to the walker's
// standing pose (smoothstep over --soft-start seconds, in servo space), then the control loop at
// --rate: present positions -> the map's robot description (sign, offset) -> walker -> joint
// targets -> description (sign, offset, servo limits) -> ticks -> sync write, sync read;
// velocity commands from the command line and, live, from stdin (one "vx vy vyaw" line at a
// time); a live status line on stderr (achieved cycle rate, walker state, steps, bus errors).
// SIGINT/SIGTERM (or --duration) stops: the command goes to zero, the walker stops to standing
// (at most 5 s), the pose is held for 0.5 s, torque is switched off only with
// --torque-off-on-exit. The last line on stdout is one JSON object (cycles, seconds, servos,
// missing, steps, state, walker_state, fault_joint, stale, torque_off).
//
// Per-joint validity: a servo whose reading is missing (timeout, absent, error reply), whose
// status reports a hardware-error shutdown (alert: torque off) or whose Torque Enable reads 0
// (switched off by a user, a brown-out reset or a reboot: no alert) is stale. Torque Enable is
// read from one servo a cycle in turn (an absent one skipped), with the bus's short timeout and
// only while that still fits in the period, so a cycle gains at most one short timeout; a servo
// is checked every `servos` cycles. The walker gets each
// leg joint's validity (gait::WalkerInput::joint_valid) and holds a stale joint's last reading
// for --stale-cycles cycles (WalkerParams::max_stale_time); a leg servo stale beyond that puts
// the walker in joint_fault (latched until the stop: this tool never resets it): it stops
// stepping and every servo holds its last target. An arm or head servo stale beyond that is
// reported and walking goes on. The sync read
// gets --bus-budget-us per cycle (default 80% of the period; the rest is the walker's, the
// sync write's and the torque check's), so a dead servo cannot stretch the period. The bus
// marks a silent servo absent (skipped, re-probed) only after --stale-cycles + 1 misses, when
// the walker has given up on it too: marked earlier, a servo silent for fewer cycles than the
// bound would stay out until its re-probe (K cycles later) and be faulted although it answered.
// The bus's timeouts follow from the baud, the servos' Return Delay Time (read at the start)
// and the period. --trace FILE writes a CSV line a cycle: time, walker state, and every servo's
// goal and present position [ticks] (present empty when no reading arrived, "absent" when the
// bus did not ask the servo).
//
// The joint targets come from capstep's reference walker (WalkerTargetSource below), fed with the
// joint angles read back from the servos every cycle.
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "capstep/gait/body_model.hpp"
#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/derive_params.hpp"
#include "capstep/gait/walker.hpp"
#include "capstep/robot/description.hpp"
#include "dxl/bus.hpp"
#include "dxl/clock.hpp"
#include "dxl/control_table.hpp"
#include "dxl/serial_port.hpp"
#include "../../cli_style.hpp"
#include <nlohmann/json.hpp>

namespace {

using namespace capstep::dxl;
using capstep::dxl::Status;

constexpr const char* kLegJointNames[6] = {"hip_yaw", "hip_roll",  "hip_pitch",
                                           "knee",    "ank_pitch", "ank_roll"};

/// "l_hip_yaw" .. "r_ank_roll" for walker joint k (0..11).
std::string leg_joint_name(int k) { return std::string(k < 6 ? "l_" : "r_") + kLegJointNames[k % 6]; }

/// The walker joint index of a map name, -1 for a joint that is not a leg joint.
int leg_joint_index(const std::string& name) {
  for (int k = 0; k < capstep::gait::walker_joints; ++k) {
    if (name == leg_joint_name(k)) return k;
  }
  return -1;
}

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

/// One servo of the map. Its angle in the joint convention the walker uses (capstep's canonical
/// axes for the leg joints) maps to the servo's angle through `servo` (sign, zero offset, limits
/// in servo space; capstep/robot/description.hpp, equation (1)).
struct Joint {
  std::string name;
  std::uint8_t id;
  capstep::robot::ServoJoint<double> servo;
  double initial_rad;  ///< [rad] joint convention
};

/// Reads a joint map: one servo a line (name id direction zero_offset_rad min_rad max_rad
/// initial_rad; min/max in the joint convention, turned into servo-space limits here) and, optionally,
/// "body KEY VALUES" lines describing the robot (defaults: capstep's DARwIn-OP-class description):
///   body hip_in_torso X Y Z      left hip centre [m]     body thigh L / body shin L     [m]
///   body sole_in_ankle X Y Z     left sole centre [m]    body foot_size LENGTH WIDTH    [m]
///   body torso M CX CY CZ        [kg], CoM [m]           body link JOINT M CX CY CZ     [kg], [m]
///   body stiffness KP            every leg servo's kp [N*m/rad]
///   body max_speed W             every leg servo's no-load speed [rad/s] (its datasheet's)
bool parse_body_line(std::istringstream& ss, capstep::robot::RobotDescription<double>& d) {
  std::string key;
  if (!(ss >> key)) return false;
  auto vec3 = [&](Eigen::Vector3d& v) { return static_cast<bool>(ss >> v.x() >> v.y() >> v.z()); };
  if (key == "hip_in_torso") return vec3(d.leg.hip_in_root);
  if (key == "sole_in_ankle") return vec3(d.leg.sole_in_ankle);
  if (key == "thigh") return static_cast<bool>(ss >> d.leg.thigh_length);
  if (key == "shin") return static_cast<bool>(ss >> d.leg.shin_length);
  if (key == "foot_size") return static_cast<bool>(ss >> d.foot_size.x() >> d.foot_size.y());
  if (key == "torso") return static_cast<bool>(ss >> d.torso.mass) && vec3(d.torso.com);
  if (key == "stiffness") {
    double kp = 0;
    if (!(ss >> kp)) return false;
    for (auto& j : d.joints) j.stiffness = kp;
    return true;
  }
  if (key == "max_speed") {
    double w = 0;
    if (!(ss >> w) || !(w >= 0)) return false;
    for (auto& j : d.joints) j.max_speed = w;
    return true;
  }
  if (key == "link") {
    std::string joint;
    if (!(ss >> joint)) return false;
    const int k = leg_joint_index(joint);
    return k >= 0 && static_cast<bool>(ss >> d.links[k].mass) && vec3(d.links[k].com);
  }
  return false;
}

bool load_map(const std::string& path, std::vector<Joint>& joints,
              capstep::robot::RobotDescription<double>& body) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ss(line);
    Joint j;
    int id = 0;
    if (!(ss >> j.name)) continue;
    if (j.name == "body") {
      if (!parse_body_line(ss, body)) {
        std::fprintf(stderr, "capstep_dxl_walk: bad body line: %s\n", line.c_str());
        return false;
      }
      continue;
    }
    double min_rad = 0, max_rad = 0;
    if (!(ss >> id >> j.servo.axis_sign >> j.servo.zero_offset >> min_rad >> max_rad >> j.initial_rad) ||
        id < 0 || id > 252 || (j.servo.axis_sign != 1 && j.servo.axis_sign != -1) || !(min_rad <= max_rad)) {
      std::fprintf(stderr, "capstep_dxl_walk: bad joint map line: %s\n", line.c_str());
      return false;
    }
    const double a = j.servo.axis_sign * min_rad + j.servo.zero_offset,
                 b = j.servo.axis_sign * max_rad + j.servo.zero_offset;
    j.servo.lower = std::min(a, b);
    j.servo.upper = std::max(a, b);
    j.id = static_cast<std::uint8_t>(id);
    joints.push_back(j);
  }
  return !joints.empty() && joints.size() <= 32 && body.validate() == capstep::Status::ok;
}

struct Command {
  double vx = 0, vy = 0, vyaw = 0;  // [m/s], [m/s], [rad/s]
};

/// The joint targets: capstep's reference walker (capstep/gait/walker.hpp) on the map's robot
/// description (its "body" lines over capstep/gait/darwin_op.hpp's DARwIn-OP-class defaults).
/// Leg joints are found in the map by name (l_/r_ + hip_yaw, hip_roll, hip_pitch, knee,
/// ank_pitch, ank_roll); their sign, zero offset and limits become the description's servos, which
/// map the servos' angles to the walker's canonical joint space and its targets back. Joints that
/// are not leg joints (arms, head) hold their initial pose. The bus has no IMU: the torso is taken
/// as upright, so a fall is not detected here; give the walker your IMU's orientation.
class WalkerTargetSource {
 public:
  /// Builds the walker on `description` with the map's leg servos and the parameters derived from
  /// it. Empty string on success, else what is wrong (the first missing leg joint, or no gait).
  std::string bind(const std::vector<Joint>& joints, capstep::robot::RobotDescription<double> description,
                   double max_stale_time) {
    for (int k = 0; k < capstep::gait::walker_joints; ++k) {
      walker_index_of_[k] = -1;
      for (std::size_t i = 0; i < joints.size(); ++i) {
        if (leg_joint_index(joints[i].name) == k) walker_index_of_[k] = static_cast<int>(i);
      }
      if (walker_index_of_[k] < 0) return "lacks the leg joint " + leg_joint_name(k);
      const double kp = description.joints[k].stiffness;
      const double max_speed = description.joints[k].max_speed;
      description.joints[k] = joints[walker_index_of_[k]].servo;
      description.joints[k].stiffness = kp;
      description.joints[k].max_speed = max_speed;
    }
    description_ = description;
    // Every walker parameter from the description (gait/derive_params.hpp); no IMU here, so no
    // heading feedback.
    const capstep::gait::DerivedWalkerParams<double> derived =
        capstep::gait::derive_walker_params(description);
    if (derived.status != capstep::Status::ok)
      return "describes a robot for which derive_walker_params finds no gait";
    capstep::gait::WalkerParamsd params = derived.params;
    params.max_stale_time = max_stale_time;
    walker_ = capstep::gait::Walkerd(capstep::gait::make_body_model(description), params);
    return {};
  }

  /// One control cycle. servo_rad: every servo's angle read back, NaN where this cycle's reading
  /// is not valid (the walker holds the last valid one); out_servo_rad: every servo's target.
  void update(double dt, const Command& cmd, const std::vector<Joint>& joints, const double* servo_rad,
              double* out_servo_rad) {
    capstep::gait::WalkerInput<double> in;
    in.dt = dt;
    capstep::gait::JointVector<double> measured;
    for (int k = 0; k < capstep::gait::walker_joints; ++k) measured[k] = servo_rad[walker_index_of_[k]];
    in.joint_valid =
        capstep::gait::all_joints_valid &
        ~capstep::robot::servo_to_canonical(description_, measured, in.joint_position).non_finite;
    in.command = capstep::gait::VelocityCommand<double>{cmd.vx, cmd.vy, cmd.vyaw};
    last_ = walker_.update(in);
    if (last_.exchanged) ++steps_;
    for (std::size_t i = 0; i < joints.size(); ++i)
      (void)joints[i].servo.to_servo(joints[i].initial_rad, out_servo_rad[i]);
    capstep::gait::JointVector<double> target;
    for (int k = 0; k < capstep::gait::walker_joints; ++k) target[k] = out_servo_rad[walker_index_of_[k]];
    (void)capstep::robot::canonical_to_servo(description_, last_.joint_target, target);
    for (int k = 0; k < capstep::gait::walker_joints; ++k) out_servo_rad[walker_index_of_[k]] = target[k];
  }

  capstep::gait::WalkerState state() const { return last_.state; }
  /// The map's index of the first leg joint missing beyond the bound, -1 without one.
  int faulted_joint() const {
    for (int k = 0; k < capstep::gait::walker_joints; ++k)
      if ((last_.faulted_joints >> k) & 1u) return walker_index_of_[k];
    return -1;
  }
  long steps() const { return steps_; }

 private:
  capstep::robot::RobotDescription<double> description_ = capstep::gait::darwin_op_description<double>();
  capstep::gait::Walkerd walker_{capstep::gait::darwin_op_body<double>(),
                                 capstep::gait::darwin_op_walker_params<double>()};
  capstep::gait::WalkerOutput<double> last_{};
  int walker_index_of_[capstep::gait::walker_joints] = {};
  long steps_ = 0;
};

/// A servo angle [rad] as goal ticks, clamped to the servo's limits (a non-finite angle: the
/// servo's initial pose).
std::int32_t servo_to_ticks(const Joint& j, double servo_rad) {
  double initial = 0;
  (void)j.servo.to_servo(j.initial_rad, initial);
  const double u =
      std::isfinite(servo_rad) ? std::min(j.servo.upper, std::max(j.servo.lower, servo_rad)) : initial;
  return Unitsd::rad_to_ticks(u);
}

/// Reads complete "vx vy vyaw" lines available on stdin without blocking.
void poll_stdin(Command& cmd, std::string& pending, bool& open) {
  if (!open) return;
  pollfd p{STDIN_FILENO, POLLIN, 0};
  while (poll(&p, 1, 0) > 0 && (p.revents & (POLLIN | POLLHUP))) {
    char buf[256];
    const ssize_t n = read(STDIN_FILENO, buf, sizeof buf);
    if (n <= 0) {
      open = false;
      return;
    }
    pending.append(buf, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = pending.find('\n')) != std::string::npos) {
      Command c;
      if (std::sscanf(pending.substr(0, nl).c_str(), "%lf %lf %lf", &c.vx, &c.vy, &c.vyaw) == 3 &&
          std::isfinite(c.vx) && std::isfinite(c.vy) && std::isfinite(c.vyaw)) {
        cmd = c;
        std::fprintf(stderr, "capstep_dxl_walk: command vx %.3f vy %.3f vyaw %.3f\n", c.vx, c.vy, c.vyaw);
      } else {
        std::fprintf(stderr, "capstep_dxl_walk: ignored command line (want \"vx vy vyaw\")\n");
      }
      pending.erase(0, nl + 1);
    }
  }
}

const char kDescription[] =
    "usage: capstep_dxl_walk --port DEV --map FILE [--baud B] [--protocol 1|2] [--rate HZ]\n"
    "       [--soft-start S] [--vx V --vy V --vyaw W] [--duration S] [--torque-off-on-exit] [--no-stdin]\n"
    "       [--turnaround-us US] [--stale-cycles N] [--bus-budget-us US] [--trace FILE]\n"
    "capstep's walker on a joint map's Dynamixel servos; the last line on stdout is one JSON object.";

}  // namespace

int main(int argc, char** argv) {
  namespace cx = capstep_examples;
  std::string port_path, map_path, trace_path;
  long baud = 1000000;
  int protocol_number = 2;
  double rate = 100, soft_start = 2.0, duration = -1;
  long turnaround_us = 10000, stale_cycles = -1, bus_budget_us = -1;
  bool torque_off_on_exit = false, use_stdin = true;
  Command cmd;
  CLI::App app(kDescription, "capstep_dxl_walk");
  cx::apply_style(app);
  app.add_option("--port", port_path, "the serial port (or the bus simulator's pty)")->required();
  app.add_option("--map", map_path, "the joint map (examples/dynamixel/joint_maps)")->required();
  app.add_option("--baud", baud, "baud rate")->check(CLI::Range(1L, 12000000L));
  app.add_option("--protocol", protocol_number, "Dynamixel protocol")->check(CLI::IsMember({1, 2}));
  app.add_option("--rate", rate, "control rate [Hz]")->check(cx::finite_in(1e-3, 2000));
  app.add_option("--soft-start", soft_start, "the move to the standing pose [s]")
      ->check(cx::finite_in(0, HUGE_VAL));
  app.add_option("--duration", duration, "stop after this time [s] (default: at SIGINT/SIGTERM)")
      ->check(cx::finite_in(0, HUGE_VAL))
      ->default_str("");
  app.add_flag("--torque-off-on-exit", torque_off_on_exit, "switch the torque off at the end");
  app.add_flag("!--no-stdin", use_stdin, "no live \"vx vy vyaw\" commands from stdin");
  app.add_option("--turnaround-us", turnaround_us, "the bus turnaround [us]")
      ->check(CLI::Range(0L, 1000000L));
  app.add_option("--stale-cycles", stale_cycles, "cycles a leg joint may be stale (default: 50 ms)")
      ->check(CLI::Range(0L, 100000L))
      ->default_str("");
  app.add_option("--bus-budget-us", bus_budget_us, "the sync read's time per cycle [us] (default: 80% of it)")
      ->check(CLI::Range(0L, 10000000L))
      ->default_str("");
  app.add_option("--trace", trace_path, "a CSV line a cycle: t, walker state, each servo's goal and present");
  app.add_option("--vx", cmd.vx, "forward command [m/s]")->check(cx::finite());
  app.add_option("--vy", cmd.vy, "lateral command [m/s]")->check(cx::finite());
  app.add_option("--vyaw", cmd.vyaw, "turning command [rad/s]")->check(cx::finite());
  if (const int code = cx::parse(app, argc, argv); code >= 0) return code;
  // Default: 50 ms of stale readings (a step lasts ~0.3 s), and never fewer than the bus needs
  // to mark a dead servo absent.
  if (stale_cycles < 0) stale_cycles = std::max<long>(3, std::lround(0.05 * rate));
  if (bus_budget_us < 0) bus_budget_us = std::lround(0.8e6 / rate);
  std::vector<Joint> joints;
  capstep::robot::RobotDescription<double> body = capstep::gait::darwin_op_description<double>();
  if (!load_map(map_path, joints, body)) {
    std::fprintf(stderr, "capstep_dxl_walk: cannot read joint map %s\n", map_path.c_str());
    return 2;
  }
  static WalkerTargetSource source;  // static: the walker's state stays off the stack
  const std::string bind_error = source.bind(joints, body, static_cast<double>(stale_cycles) / rate);
  if (!bind_error.empty()) {
    std::fprintf(stderr, "capstep_dxl_walk: joint map %s %s\n", map_path.c_str(), bind_error.c_str());
    return 2;
  }
  const Protocol protocol = protocol_number == 1 ? Protocol::v1 : Protocol::v2;
  const ControlTable& ct = protocol == Protocol::v2 ? xm430_w350_table : mx28_p1_table;
  std::ofstream trace;
  if (!trace_path.empty()) {
    trace.open(trace_path);
    if (!trace) {
      std::fprintf(stderr, "capstep_dxl_walk: cannot write %s\n", trace_path.c_str());
      return 2;
    }
    trace << "t_s,walker_state";
    for (const Joint& j : joints) trace << ',' << j.name << "_goal," << j.name << "_present";
    trace << '\n';
  }
  static SerialPort port;
  if (port.open(port_path.c_str(), static_cast<std::uint32_t>(baud)) != Status::ok) {
    std::fprintf(stderr, "capstep_dxl_walk: cannot open %s\n", port_path.c_str());
    return 1;
  }
  if (port.info().latency_warning) {
    std::fprintf(stderr, "capstep_dxl_walk: warning: FTDI latency timer %d ms; set it to 1\n",
                 port.info().ftdi_latency_timer_ms);
  }
  BusConfig config;
  config.protocol = protocol;
  config.baud = static_cast<std::uint32_t>(baud);
  config.turnaround_us = static_cast<std::uint32_t>(turnaround_us);
  static Bus<SerialPort> bus(port, config);
  config.cycle_budget_us = static_cast<std::uint32_t>(bus_budget_us);  // from the control loop on
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  const std::size_t n = joints.size();
  std::uint8_t ids[32];
  for (std::size_t i = 0; i < n; ++i) ids[i] = joints[i].id;
  int missing = 0;
  bool delay_read = false;  // the bus's return delay: the largest Return Delay Time of the servos
  for (std::size_t i = 0; i < n; ++i) {
    bool answered = false;
    for (int attempt = 0; attempt < 3 && !answered; ++attempt)
      answered = bus.ping(ids[i]).reply.status == Status::ok;
    std::uint8_t rdt = 0;
    if (!answered) {
      std::fprintf(stderr, "capstep_dxl_walk: servo %u (%s) does not answer\n", ids[i],
                   joints[i].name.c_str());
      ++missing;
    } else if (bus.read(ids[i], ct.return_delay_time.address, 1, &rdt).data_ok(protocol)) {
      config.return_delay_us = std::max(delay_read ? config.return_delay_us : 0u, 2u * rdt);
      delay_read = true;
    }
  }
  if (missing == static_cast<int>(n)) {
    std::fprintf(stderr, "capstep_dxl_walk: no servo answers; stopping\n");
    return 1;
  }
  // Absent (skipped, re-probed) only once the walker has given up on the servo (see the top).
  config.health.absent_after_misses = static_cast<std::uint16_t>(std::min<long>(stale_cycles + 1, 0xFFFF));
  const std::uint8_t gsize = ct.goal_position.size, psize = ct.present_position.size;
  std::uint8_t on[32], goals[32 * 4], present[32 * 4];
  std::fill(on, on + 32, 1);
  ServoReply replies[32];
  double start_rad[32], target_rad[32];  // servo space [rad]
  // Start from where the servos are (a servo that does not answer starts at its initial pose).
  (void)bus.sync_read(ct.present_position.address, psize, ids, n, present, replies);
  for (std::size_t i = 0; i < n; ++i) {
    (void)joints[i].servo.to_servo(joints[i].initial_rad, start_rad[i]);
    if (replies[i].status == Status::ok)
      start_rad[i] = Unitsd::ticks_to_rad(static_cast<std::int32_t>(read_le(present + psize * i, psize)));
  }
  if (bus.sync_write(ct.torque_enable.address, 1, ids, n, on) != Status::ok) {
    std::fprintf(stderr, "capstep_dxl_walk: torque-on write failed\n");
    return 1;
  }
  std::fprintf(
      stderr,
      "capstep_dxl_walk: %zu servos, torque on, soft start %.1f s (joint targets: capstep gait::Walker)\n", n,
      soft_start);
  bus.set_config(config);

  const std::int64_t period = static_cast<std::int64_t>(1e9 / rate);
  const double dt = 1.0 / rate;
  const std::int64_t t0 = monotonic_ns();
  std::int64_t next = t0, report_at = t0 + 500000000, stop_at = -1, hold_at = -1, window_start = t0;
  long cycles = 0, window_cycles = 0;
  std::string pending;
  bool stdin_open = use_stdin;
  double measured_rad[32], last_rad[32];
  long stale[32] = {};  // cycles in a row without a valid reading (or in shutdown, or torque off)
  bool torque_on[32];   // Torque Enable as last read back (one servo a cycle, in turn)
  std::fill(torque_on, torque_on + 32, true);
  std::size_t torque_next = 0;  // the servo whose Torque Enable is read next
  for (std::size_t i = 0; i < n; ++i) measured_rad[i] = last_rad[i] = start_rad[i];
  int fault_joint = -1;  // the leg joint that put the walker in joint_fault
  auto state_name = [&] { return capstep::gait::to_string(source.state()); };
  while (true) {
    const std::int64_t now = monotonic_ns();
    const double t = static_cast<double>(now - t0) * 1e-9;
    if (stop_at < 0 && (g_stop || (duration >= 0 && t >= duration))) {
      stop_at = now + 5000000000LL;  // the walker stops to standing within 5 s
      cmd = Command{};
      std::fprintf(stderr, "capstep_dxl_walk: stopping to standing\n");
    }
    if (stop_at >= 0 && hold_at < 0 &&
        (fault_joint >= 0 || source.state() == capstep::gait::WalkerState::standing || now >= stop_at)) {
      // Standing (the walker reports it once the CoM is back between the feet), or already
      // holding after a fault: hold the pose 0.5 s.
      hold_at = now + 500000000;
      std::fprintf(stderr, "capstep_dxl_walk: %s, holding the pose\n", state_name());
    }
    if (hold_at >= 0 && now >= hold_at) break;
    poll_stdin(cmd, pending, stdin_open);
    if (stop_at >= 0) cmd = Command{};
    {  // in joint_fault the walker holds its targets
      const bool soft_starting = t < soft_start;
      const capstep::gait::WalkerState before = source.state();
      source.update(dt, soft_starting ? Command{} : cmd, joints, measured_rad, target_rad);
      if (fault_joint < 0 && source.state() == capstep::gait::WalkerState::joint_fault) {
        fault_joint = source.faulted_joint();
        const std::size_t f = static_cast<std::size_t>(std::max(fault_joint, 0));
        std::fprintf(
            stderr,
            "capstep_dxl_walk: joint_fault: leg servo %u (%s) lost while %s after %ld steps; the walker "
            "stops stepping and every servo holds its last target\n",
            ids[f], joints[f].name.c_str(), capstep::gait::to_string(before), source.steps());
      }
      const double blend = soft_start > 0 ? std::min(1.0, t / soft_start) : 1.0;
      const double s = blend * blend * (3 - 2 * blend);  // smoothstep
      for (std::size_t i = 0; i < n; ++i) {
        const double q = start_rad[i] + s * (target_rad[i] - start_rad[i]);
        write_le(static_cast<std::uint32_t>(servo_to_ticks(joints[i], q)), goals + gsize * i, gsize);
      }
    }
    (void)bus.sync_write(ct.goal_position.address, gsize, ids, n, goals);
    (void)bus.sync_read(ct.present_position.address, psize, ids, n, present, replies);
    // Torque Enable of the next present servo, if its short timeout still fits in the period
    // (else it is the next cycle's).
    for (std::size_t tried = 0; tried < n && monotonic_ns() + bus.probe_timeout_ns(1) <= now + period;
         ++tried) {
      const std::size_t i = torque_next;
      torque_next = (torque_next + 1) % n;
      if (bus.health(ids[i]).absent) continue;
      std::uint8_t enabled = 1;
      if (bus.read_short(ids[i], ct.torque_enable.address, 1, &enabled).data_ok(protocol) &&
          torque_on[i] != (enabled != 0)) {
        torque_on[i] = enabled != 0;
        std::fprintf(stderr, "capstep_dxl_walk: servo %u (%s) Torque Enable reads %u\n", ids[i],
                     joints[i].name.c_str(), enabled);
      }
      break;
    }
    if (trace.is_open()) trace << static_cast<double>(now - t0) * 1e-9 << ',' << state_name();
    for (std::size_t i = 0; i < n; ++i) {
      const bool reading = replies[i].data_ok(protocol);
      const auto ticks = reading ? static_cast<std::int32_t>(read_le(present + psize * i, psize)) : 0;
      if (reading) last_rad[i] = Unitsd::ticks_to_rad(ticks);
      if (trace.is_open()) {
        trace << ',' << static_cast<std::int32_t>(read_le(goals + gsize * i, gsize)) << ',';
        if (reading) {
          trace << ticks;
        } else if (replies[i].absent) {
          trace << "absent";
        }
      }
      // alert: hardware-error shutdown (torque off); torque_on: Torque Enable as read back.
      const bool valid = reading && !replies[i].alert(protocol) && torque_on[i];
      const long before = stale[i];
      stale[i] = valid ? 0 : stale[i] + 1;
      // NaN: not valid this cycle (the walker holds the last valid reading up to its bound).
      measured_rad[i] = valid ? last_rad[i] : std::numeric_limits<double>::quiet_NaN();
      const bool leg = leg_joint_index(joints[i].name) >= 0;
      const char* why = bus.health(ids[i]).absent    ? "absent"
                        : !reading                   ? "not answering"
                        : replies[i].alert(protocol) ? "in shutdown (hardware error)"
                                                     : "torque off (Torque Enable 0)";
      if (stale[i] == stale_cycles + 1) {
        std::fprintf(stderr, "capstep_dxl_walk: servo %u (%s) %s for %ld cycles%s\n", ids[i],
                     joints[i].name.c_str(), why, stale[i], leg ? "" : ": not a leg joint, walking on");
      } else if (valid && before > stale_cycles) {
        std::fprintf(stderr, "capstep_dxl_walk: servo %u (%s) back after %ld cycles\n", ids[i],
                     joints[i].name.c_str(), before);
      }
    }
    if (trace.is_open()) trace << '\n';
    ++cycles;
    ++window_cycles;
    if (now >= report_at) {
      std::uint32_t timeouts = 0, crc = 0, alerts = 0;
      for (std::size_t i = 0; i < n; ++i) {
        timeouts += bus.stats(ids[i]).timeouts;
        crc += bus.stats(ids[i]).crc_errors;
        alerts += bus.stats(ids[i]).alerts;
      }
      const double hz = static_cast<double>(window_cycles) / (static_cast<double>(now - window_start) * 1e-9);
      int absent = 0, limp = 0;
      for (std::size_t i = 0; i < n; ++i) {
        absent += bus.health(ids[i]).absent ? 1 : 0;
        limp += torque_on[i] ? 0 : 1;
      }
      std::fprintf(stderr,
                   "capstep_dxl_walk: %.1f Hz (target %.0f) | cmd %.2f %.2f %.2f | %s, %ld steps | timeouts "
                   "%u crc %u alerts %u absent %d torque-off %d\n",
                   hz, rate, cmd.vx, cmd.vy, cmd.vyaw, state_name(), source.steps(), timeouts, crc, alerts,
                   absent, limp);
      window_start = now;
      window_cycles = 0;
      report_at = now + 500000000;
    }
    next += period;
    const std::int64_t sleep_ns = next - monotonic_ns();
    if (sleep_ns > 0) {
      timespec ts{static_cast<time_t>(sleep_ns / 1000000000), static_cast<long>(sleep_ns % 1000000000)};
      nanosleep(&ts, nullptr);
    } else {
      next = monotonic_ns();  // overrun: do not try to catch up
    }
  }
  if (torque_off_on_exit) {
    std::uint8_t off[32] = {};
    (void)bus.sync_write(ct.torque_enable.address, 1, ids, n, off);
    std::fprintf(stderr, "capstep_dxl_walk: torque off\n");
  }
  nlohmann::ordered_json stale_names = nlohmann::ordered_json::array();
  nlohmann::ordered_json torque_off_names = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < n; ++i) {
    if (stale[i] > stale_cycles) stale_names.push_back(joints[i].name);
    if (!torque_on[i]) torque_off_names.push_back(joints[i].name);
  }
  const nlohmann::ordered_json out = {
      {"cycles", cycles},
      {"seconds", static_cast<double>(monotonic_ns() - t0) * 1e-9},
      {"servos", n},
      {"missing", missing},
      {"steps", source.steps()},
      {"state", state_name()},
      {"walker_state", capstep::gait::to_string(source.state())},
      {"fault_joint", fault_joint >= 0
                          ? nlohmann::ordered_json(joints[static_cast<std::size_t>(fault_joint)].name)
                          : nlohmann::ordered_json(nullptr)},
      {"stale", stale_names},
      {"torque_off", torque_off_names}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
