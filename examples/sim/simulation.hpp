// The control loop against MuJoCo: sensors (with optional noise) -> joint-target source -> servo
// targets, several physics steps per control cycle, pushes on the torso, fall detection, and the
// metrics and traces the command line reports.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "joint_sources.hpp"
#include "robot.hpp"

namespace capstep_sim {

/// A force on the torso's centre of mass, world frame, for `duration` [s] from `time` [s].
struct Push {
  double time = 0;      ///< [s]
  double fx = 0;        ///< [N]
  double fy = 0;        ///< [N]
  double duration = 0;  ///< [s]
};

/// Standard deviations of the optional sensor noise (Gaussian, per reading).
struct SensorNoise {
  double joint_position = 0.0015;  ///< [rad] about one MX-28 encoder tick (0.088 deg)
  double joint_velocity = 0.05;    ///< [rad/s]
  double gyro = 0.02;              ///< [rad/s]
  double accel = 0.2;              ///< [m/s^2]
  double orientation = 0.005;      ///< [rad] small random rotation of the IMU orientation
};

/// One entry of a command schedule: the command from `start` [s] until the next entry's start.
struct ScheduleEntry {
  double start = 0;  ///< [s]
  Command command;
};

struct SimConfig {
  double duration = 10;  ///< [s] simulated
  double rate = 100;     ///< [Hz] control cycles; physics steps per cycle = 1/(rate*timestep)
  Command command;       ///< the command of the whole run when `schedule` is empty
  /// Command changes during the run (capstep_sim --schedule), start times strictly increasing;
  /// before the first entry's start the command is zero. Empty: `command` from 0 s.
  std::vector<ScheduleEntry> schedule;
  std::vector<Push> pushes;
  bool noise = false;
  SensorNoise noise_sigma;
  std::uint64_t seed = 1;
  bool record = true;        ///< keep per-cycle samples and animation frames
  double frame_rate = 25;    ///< [Hz] animation frames recorded
  double fall_tilt = 0.8;    ///< [rad] torso tilt from vertical that counts as fallen
  double fall_height = 0.6;  ///< fallen when the torso is below this fraction of its start height
  double after_fall = 0.5;   ///< [s] keep simulating after a fall (for the plots), then stop
};

/// One control cycle, for the CSV and the plot.
struct Sample {
  double time = 0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();        ///< world [m]
  Eigen::Vector3d torso_rpy = Eigen::Vector3d::Zero();  ///< roll, pitch, yaw [rad]
  Eigen::Vector2d cop = Eigen::Vector2d::Zero();        ///< measured centre of pressure (the ZMP) [m]
  bool cop_valid = false;                               ///< some foot touches the floor
  std::array<Eigen::Vector3d, 2> sole{};                ///< sole centres, world [m]
  std::array<double, 2> foot_force{};                   ///< normal floor force on each foot [N]
  JointVector target{}, measured{}, torque{};           ///< [rad], [rad], [N*m]
  Eigen::Vector2d push = Eigen::Vector2d::Zero();       ///< applied force [N]
};

/// Body points of one animation frame (world, [m]).
struct StickFrame {
  enum Point : int {
    pelvis,
    head,
    hip_l,
    knee_l,
    ankle_l,
    heel_l,
    toe_l,
    hip_r,
    knee_r,
    ankle_r,
    heel_r,
    toe_r,
    com,
    count
  };
  double time = 0;
  std::array<Eigen::Vector3d, count> point{};
  Eigen::Vector2d push = Eigen::Vector2d::Zero();  ///< [N]
};

struct Footstep {
  double time = 0;
  int side = left;
  Eigen::Vector3d sole = Eigen::Vector3d::Zero();  ///< world [m]
  double yaw = 0;                                  ///< [rad]
};

/// The schedule as it runs: `config.schedule`, or `config.command` from 0 s when that is empty, with
/// a zero command from 0 s prepended when the first entry starts later.
std::vector<ScheduleEntry> effective_schedule(const SimConfig& config);

/// One schedule segment: its command and the mean velocity measured over it.
struct SegmentMetrics {
  double start = 0, end = 0;  ///< [s] the segment (end: the next entry's start, or the run's end)
  Command command;            ///< as commanded (before any limit of the source)
  /// Start of the measured window [s]: the segment's start plus its settling window,
  /// min(kSegmentSettling, half the segment).
  double measured_from = 0;
  double measured = 0;              ///< [s] measured before a fall or the end; 0: no means (NaN)
  double mean_vx = 0, mean_vy = 0;  ///< heading frame [m/s]
  double mean_vyaw = 0;             ///< [rad/s]
};

/// Settling window [s] skipped at the start of each segment before its mean velocity is measured.
/// The walker's command filter ramps V_x at 0.4 m/s^2 (0.1 m/s in 0.25 s, a stop from 0.3 m/s in
/// 0.75 s) and V_theta at 1.5 rad/s^2 (0.8 rad/s in 0.53 s); the CoM then takes a few steps (0.2 s
/// each) to follow the new footsteps. 1 s covers both, so the mean is that of the new gait rather
/// than of the transition; a segment shorter than 2 s skips its first half instead.
constexpr double kSegmentSettling = 1.0;

struct Metrics {
  bool fell = false;
  double time_to_fall = 0;  ///< [s], meaningful when fell
  double distance_x = 0;    ///< CoM displacement, world [m]
  double distance_y = 0;
  double mean_vx = 0;  ///< second half of the run, heading frame [m/s]
  double mean_vy = 0;
  double mean_vyaw = 0;                                                ///< [rad/s]
  double simulated = 0;                                                ///< [s]
  double wall = 0;                                                     ///< [s] wall-clock time of the loop
  double com_height_mean = 0, com_height_min = 0, com_height_max = 0;  ///< second half [m]
  double saturation = 0;    ///< fraction of leg servo samples at their torque limit
  double foot_slip = 0;     ///< mean horizontal sole speed while it bears >= 30% weight [m/s]
  double tracking_rms = 0;  ///< RMS of desired - measured angle over the leg joints [rad]
  int footsteps = 0;
  std::vector<SegmentMetrics> segments;  ///< one per effective_schedule() entry
};

struct SimResult {
  Metrics metrics;
  std::vector<Sample> samples;
  std::vector<StickFrame> frames;
  std::vector<Footstep> footsteps;
};

/// Places the robot upright at the origin in the source's first pose (its soles on the floor),
/// then runs `config.duration` seconds of the control loop.
SimResult run_simulation(Robot& robot, JointTargetSource& source, const SimConfig& config);

}  // namespace capstep_sim
