#include "simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

namespace capstep_sim {
namespace {

double wrap_angle(double a) { return std::remainder(a, 2 * M_PI); }

/// Roll, pitch, yaw (Z-Y-X) of a rotation.
Eigen::Vector3d rpy(const Eigen::Matrix3d& R) {
  return Eigen::Vector3d(std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)),
                         std::atan2(R(1, 0), R(0, 0)));
}

/// Height of the torso's top above its origin, along its z axis: for the animation's head point.
double torso_top(const mjModel* m, int torso) {
  double top = 0.1;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] != torso) continue;
    const double* size = m->geom_size + 3 * g;
    const double extent = m->geom_type[g] == mjGEOM_SPHERE ? size[0]
                          : m->geom_type[g] == mjGEOM_BOX  ? size[2]
                                                           : m->geom_rbound[g];
    top = std::max(top, m->geom_pos[3 * g + 2] + extent);
  }
  return top;
}

struct FootContact {
  double force = 0;                                  ///< normal force [N]
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  ///< sum of force * contact position
};

class Loop {
 public:
  Loop(Robot& robot, JointTargetSource& source, const SimConfig& config)
      : robot_(robot),
        m_(robot.model),
        d_(robot.data),
        source_(source),
        config_(config),
        rng_(config.seed),
        gauss_(0.0, 1.0) {}

  SimResult run() {
    place_robot();
    const double dt_control = 1.0 / config_.rate;
    const int substeps = std::max(1, static_cast<int>(std::lround(dt_control / m_->opt.timestep)));
    const double dt = substeps * m_->opt.timestep;
    const int cycles = static_cast<int>(std::lround(config_.duration / dt));
    const int frame_every = std::max(1, static_cast<int>(std::lround(1.0 / (config_.frame_rate * dt))));
    const double weight = robot_.total_mass * std::fabs(m_->opt.gravity[2]);
    start_torso_height_ = d_->xpos[3 * robot_.torso_body + 2];
    const Eigen::Vector3d com_start = com();
    const double half = 0.5 * config_.duration;

    SimResult result;
    Metrics& M = result.metrics;
    if (config_.record) result.samples.reserve(cycles + 1);
    double fall_stop_time = -1;
    double sum_height = 0, slip_distance = 0, slip_time = 0, tracking_sq = 0;
    long height_samples = 0, saturated = 0, servo_samples = 0, tracking_samples = 0;
    M.com_height_min = 1e9;
    M.com_height_max = -1e9;
    Eigen::Vector2d heading_displacement = Eigen::Vector2d::Zero();
    double yaw_change = 0;
    const std::vector<ScheduleEntry> schedule = effective_schedule(config_);
    M.segments.resize(schedule.size());
    std::vector<Eigen::Vector3d> segment_motion(schedule.size(), Eigen::Vector3d::Zero());  // x, y, yaw
    for (std::size_t k = 0; k < schedule.size(); ++k) {
      SegmentMetrics& seg = M.segments[k];
      seg.start = schedule[k].start;
      seg.end = k + 1 < schedule.size() ? schedule[k + 1].start : config_.duration;
      seg.command = schedule[k].command;
      seg.measured_from = seg.start + std::min(kSegmentSettling, 0.5 * (seg.end - seg.start));
    }
    std::size_t segment = 0;
    std::array<bool, 2> loaded{false, false};
    std::array<Eigen::Vector3d, 2> previous_sole{sole_world(left), sole_world(right)};

    const auto wall_start = std::chrono::steady_clock::now();
    JointVector targets{};
    for (int cycle = 0; cycle < cycles; ++cycle) {
      const double t = d_->time;
      while (segment + 1 < schedule.size() && t >= schedule[segment + 1].start) ++segment;
      const SensorFrame sensors = read_sensors(t);
      source_.update(dt, sensors, schedule[segment].command, targets);
      apply_targets(targets);
      const Eigen::Vector3d com_before = com();
      const double yaw_before = torso_yaw();
      Eigen::Vector2d push = Eigen::Vector2d::Zero();
      for (int s = 0; s < substeps; ++s) {
        push = apply_pushes(d_->time);
        mj_step(m_, d_);
      }
      const double now = d_->time;
      const Eigen::Vector3d com_after = com();

      // CoM displacement in the heading frame and yaw change of this cycle, for the means over the
      // second half of the run and over each segment's measured window.
      const Eigen::Vector2d delta = (com_after - com_before).head<2>();
      const double cy = std::cos(yaw_before), sy = std::sin(yaw_before);
      const Eigen::Vector2d heading_delta(cy * delta.x() + sy * delta.y(), -sy * delta.x() + cy * delta.y());
      const double yaw_delta = wrap_angle(torso_yaw() - yaw_before);
      SegmentMetrics& seg = M.segments[segment];
      if (!M.fell && t >= seg.measured_from) {
        segment_motion[segment] += Eigen::Vector3d(heading_delta.x(), heading_delta.y(), yaw_delta);
        seg.measured += dt;
      }
      if (t >= half && !M.fell) {
        heading_displacement += heading_delta;
        yaw_change += yaw_delta;
        sum_height += com_after.z();
        ++height_samples;
        M.com_height_min = std::min(M.com_height_min, com_after.z());
        M.com_height_max = std::max(M.com_height_max, com_after.z());
      }
      std::array<FootContact, 2> contact = foot_contacts();
      for (int side = 0; side < 2; ++side) {
        const Eigen::Vector3d sole = sole_world(side);
        if (!M.fell && contact[side].force >= 0.3 * weight) {
          slip_distance += (sole - previous_sole[side]).head<2>().norm();
          slip_time += dt;
        }
        // Touchdown: the foot takes >= 30% of the weight after carrying < 10%.
        if (!loaded[side] && contact[side].force >= 0.3 * weight) {
          loaded[side] = true;
          const Eigen::Matrix3d R = to_mat3(d_->xmat + 9 * robot_.legs[side].sole.foot_body_id);
          result.footsteps.push_back({now, side, sole, std::atan2(R(1, 0), R(0, 0))});
        } else if (loaded[side] && contact[side].force < 0.1 * weight) {
          loaded[side] = false;
        }
        previous_sole[side] = sole;
      }
      for (int i = 0; i < kLegJoints; ++i) {
        const JointInfo& j = robot_.joint(i);
        const double tau = d_->actuator_force[j.actuator_id];
        if (!M.fell) {
          ++servo_samples;
          if (std::fabs(tau) >= 0.98 * j.force_limit) ++saturated;
          const double wanted = source_.desired() != nullptr ? (*source_.desired())[i] : targets[i];
          const double e = wanted - d_->qpos[j.qpos_adr];
          tracking_sq += e * e;
          ++tracking_samples;
        }
      }

      if (!M.fell && fallen()) {
        M.fell = true;
        M.time_to_fall = now;
        fall_stop_time = now + config_.after_fall;
      }
      if (config_.record) {
        result.samples.push_back(sample(now, targets, contact, push));
        if (cycle % frame_every == 0) result.frames.push_back(frame(now, push));
      }
      if (M.fell && now >= fall_stop_time) break;
    }
    const auto wall_end = std::chrono::steady_clock::now();

    M.simulated = d_->time;
    M.wall = std::chrono::duration<double>(wall_end - wall_start).count();
    const Eigen::Vector3d com_end = com();
    M.distance_x = com_end.x() - com_start.x();
    M.distance_y = com_end.y() - com_start.y();
    const double measured_half = height_samples * dt;
    if (measured_half > 0) {
      M.mean_vx = heading_displacement.x() / measured_half;
      M.mean_vy = heading_displacement.y() / measured_half;
      M.mean_vyaw = yaw_change / measured_half;
      M.com_height_mean = sum_height / static_cast<double>(height_samples);
    } else {
      M.com_height_min = M.com_height_max = 0;
    }
    for (std::size_t k = 0; k < schedule.size(); ++k) {
      SegmentMetrics& seg = M.segments[k];
      const Eigen::Vector3d mean = seg.measured > 0 ? Eigen::Vector3d(segment_motion[k] / seg.measured)
                                                    : Eigen::Vector3d::Constant(std::nan(""));
      seg.mean_vx = mean.x();
      seg.mean_vy = mean.y();
      seg.mean_vyaw = mean.z();
    }
    M.saturation =
        servo_samples > 0 ? static_cast<double>(saturated) / static_cast<double>(servo_samples) : 0;
    M.foot_slip = slip_time > 0 ? slip_distance / slip_time : 0;
    M.tracking_rms =
        tracking_samples > 0 ? std::sqrt(tracking_sq / static_cast<double>(tracking_samples)) : 0;
    M.footsteps = static_cast<int>(result.footsteps.size());
    return result;
  }

 private:
  /// The source's first pose, torso upright at the origin, the lowest sole point on the floor.
  void place_robot() {
    mj_resetData(m_, d_);
    mju_copy(d_->qpos, robot_.qpos_initial.data(), m_->nq);
    const int q0 = robot_.torso_qpos_adr;
    for (int i = 0; i < 7; ++i) d_->qpos[q0 + i] = (i == 3 ? 1.0 : 0.0);
    d_->qpos[q0 + 2] = 1.0;
    JointVector pose{};
    source_.update(0.0, SensorFrame{}, effective_schedule(config_).front().command, pose);
    for (int i = 0; i < kLegJoints; ++i) d_->qpos[robot_.joint(i).qpos_adr] = pose[i];
    mj_kinematics(m_, d_);
    double lowest = 1e9;
    for (int side = 0; side < 2; ++side) {
      const Sole& sole = robot_.legs[side].sole;
      const Eigen::Matrix3d R = to_mat3(d_->xmat + 9 * sole.foot_body_id) * sole.foot_from_sole;
      const Eigen::Vector3d c = sole_world(side);
      for (int corner = 0; corner < 4; ++corner) {
        const Eigen::Vector3d local((corner & 1 ? 1 : -1) * sole.half_size.x(),
                                    (corner & 2 ? 1 : -1) * sole.half_size.y(), 0);
        lowest = std::min(lowest, (c + R * local).z());
      }
    }
    d_->qpos[q0 + 2] -= lowest;
    apply_targets(pose);
    mj_forward(m_, d_);
  }

  Eigen::Vector3d com() const { return to_vec3(d_->subtree_com + 3 * robot_.torso_body); }
  double torso_yaw() const {
    const mjtNum* R = d_->xmat + 9 * robot_.torso_body;
    return std::atan2(R[3], R[0]);
  }
  Eigen::Vector3d sole_world(int side) const {
    const Sole& sole = robot_.legs[side].sole;
    return to_vec3(d_->xpos + 3 * sole.foot_body_id) +
           to_mat3(d_->xmat + 9 * sole.foot_body_id) * sole.centre_in_foot;
  }

  double noise(double sigma) { return config_.noise ? sigma * gauss_(rng_) : 0.0; }

  SensorFrame read_sensors(double t) {
    SensorFrame s;
    s.time = t;
    const SensorNoise& n = config_.noise_sigma;
    for (int i = 0; i < kLegJoints; ++i) {
      const JointInfo& j = robot_.joint(i);
      s.joint_position[i] = d_->qpos[j.qpos_adr] + noise(n.joint_position);
      s.joint_velocity[i] = d_->qvel[j.dof_adr] + noise(n.joint_velocity);
    }
    const int b = robot_.torso_body;
    const Eigen::Matrix3d R = to_mat3(d_->xmat + 9 * b);
    s.gyro = robot_.gyro_adr >= 0
                 ? to_vec3(d_->sensordata + robot_.gyro_adr)
                 : Eigen::Vector3d(R.transpose() * to_vec3(d_->qvel + robot_.torso_dof_adr + 3));
    s.accel = robot_.accel_adr >= 0
                  ? to_vec3(d_->sensordata + robot_.accel_adr)
                  : Eigen::Vector3d(R.transpose() * Eigen::Vector3d(0, 0, -m_->opt.gravity[2]));
    if (robot_.quat_adr >= 0) {
      const mjtNum* q = d_->sensordata + robot_.quat_adr;
      s.world_from_imu = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    } else {
      s.world_from_imu = Eigen::Quaterniond(R);
    }
    for (int k = 0; k < 3; ++k) {
      s.gyro[k] += noise(n.gyro);
      s.accel[k] += noise(n.accel);
    }
    if (config_.noise) {
      const Eigen::Vector3d tilt(noise(n.orientation), noise(n.orientation), noise(n.orientation));
      if (tilt.norm() > 0) {
        s.world_from_imu =
            s.world_from_imu * Eigen::Quaterniond(Eigen::AngleAxisd(tilt.norm(), tilt.normalized()));
      }
    }
    return s;
  }

  void apply_targets(const JointVector& targets) {
    for (int a = 0; a < m_->nu; ++a) {  // other joints hold their initial position
      if (m_->actuator_trntype[a] == mjTRN_JOINT) {
        d_->ctrl[a] = robot_.qpos_initial[m_->jnt_qposadr[m_->actuator_trnid[2 * a]]];
      }
    }
    for (int i = 0; i < kLegJoints; ++i) {
      const int a = robot_.joint(i).actuator_id;
      double u = std::isfinite(targets[i]) ? targets[i] : d_->qpos[robot_.joint(i).qpos_adr];
      if (m_->actuator_ctrllimited[a])
        u = std::clamp(u, m_->actuator_ctrlrange[2 * a], m_->actuator_ctrlrange[2 * a + 1]);
      d_->ctrl[a] = u;
    }
  }

  Eigen::Vector2d apply_pushes(double t) {
    Eigen::Vector2d force = Eigen::Vector2d::Zero();
    for (const Push& p : config_.pushes) {
      if (t >= p.time && t < p.time + p.duration) force += Eigen::Vector2d(p.fx, p.fy);
    }
    mjtNum* f = d_->xfrc_applied + 6 * robot_.torso_body;
    f[0] = force.x();
    f[1] = force.y();
    return force;
  }

  std::array<FootContact, 2> foot_contacts() const {
    std::array<FootContact, 2> out{};
    for (int c = 0; c < d_->ncon; ++c) {
      const mjContact& con = d_->contact[c];
      const int b1 = m_->geom_bodyid[con.geom1], b2 = m_->geom_bodyid[con.geom2];
      const bool robot1 = m_->body_rootid[b1] == robot_.torso_body,
                 robot2 = m_->body_rootid[b2] == robot_.torso_body;
      if (robot1 == robot2) continue;  // robot-robot (feet) or world-world
      const int robot_geom = robot1 ? con.geom1 : con.geom2;
      for (int side = 0; side < 2; ++side) {
        const int foot = robot_.legs[side].sole.foot_body_id;
        int b = m_->geom_bodyid[robot_geom];
        while (b > 0 && b != foot) b = m_->body_parentid[b];
        if (b != foot) continue;
        mjtNum wrench[6];
        mj_contactForce(m_, d_, c, wrench);
        const double normal = std::fabs(wrench[0]);
        out[side].force += normal;
        out[side].moment += normal * to_vec3(con.pos);
      }
    }
    return out;
  }

  bool fallen() const {
    const int b = robot_.torso_body;
    const double up = d_->xmat[9 * b + 8];  // torso z axis . world z
    if (std::acos(std::clamp(up, -1.0, 1.0)) > config_.fall_tilt) return true;
    if (d_->xpos[3 * b + 2] < config_.fall_height * start_torso_height_) return true;
    for (int c = 0; c < d_->ncon; ++c) {  // a torso, arm or head geom touching the world
      const mjContact& con = d_->contact[c];
      for (int g : robot_.nonfoot_geoms) {
        const int other = con.geom1 == g ? con.geom2 : (con.geom2 == g ? con.geom1 : -1);
        if (other >= 0 && m_->body_rootid[m_->geom_bodyid[other]] != robot_.torso_body) return true;
      }
    }
    return false;
  }

  Sample sample(double t, const JointVector& targets, const std::array<FootContact, 2>& contact,
                const Eigen::Vector2d& push) const {
    Sample s;
    s.time = t;
    s.com = com();
    s.torso_rpy = rpy(to_mat3(d_->xmat + 9 * robot_.torso_body));
    const double total = contact[left].force + contact[right].force;
    if (total > 1e-6) {
      s.cop = ((contact[left].moment + contact[right].moment) / total).head<2>();
      s.cop_valid = true;
    }
    for (int side = 0; side < 2; ++side) {
      s.sole[side] = sole_world(side);
      s.foot_force[side] = contact[side].force;
    }
    s.target = targets;
    for (int i = 0; i < kLegJoints; ++i) {
      s.measured[i] = d_->qpos[robot_.joint(i).qpos_adr];
      s.torque[i] = d_->actuator_force[robot_.joint(i).actuator_id];
    }
    s.push = push;
    return s;
  }

  StickFrame frame(double t, const Eigen::Vector2d& push) const {
    StickFrame f;
    f.time = t;
    const int b = robot_.torso_body;
    const Eigen::Matrix3d R = to_mat3(d_->xmat + 9 * b);
    const Eigen::Vector3d p = to_vec3(d_->xpos + 3 * b);
    auto anchor = [&](int side, int joint) {
      return to_vec3(d_->xanchor + 3 * robot_.legs[side].joints[joint].joint_id);
    };
    const std::array<int, 2> hip_idx{StickFrame::hip_l, StickFrame::hip_r};
    for (int side = 0; side < 2; ++side) {
      const int o = hip_idx[side];
      f.point[o] = anchor(side, hip_pitch);
      f.point[o + 1] = anchor(side, knee);
      f.point[o + 2] = anchor(side, ankle_pitch);
      const Sole& sole = robot_.legs[side].sole;
      const Eigen::Matrix3d Rs = to_mat3(d_->xmat + 9 * sole.foot_body_id) * sole.foot_from_sole;
      const Eigen::Vector3d c = sole_world(side);
      f.point[o + 3] = c - Rs.col(0) * sole.half_size.x();
      f.point[o + 4] = c + Rs.col(0) * sole.half_size.x();
    }
    f.point[StickFrame::pelvis] = 0.5 * (f.point[StickFrame::hip_l] + f.point[StickFrame::hip_r]);
    f.point[StickFrame::head] = p + R.col(2) * head_height_;
    f.point[StickFrame::com] = com();
    f.push = push;
    return f;
  }

  Robot& robot_;
  const mjModel* m_;
  mjData* d_;
  JointTargetSource& source_;
  const SimConfig& config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_;
  double start_torso_height_ = 0;
  double head_height_ = torso_top(robot_.model, robot_.torso_body);
};

}  // namespace

std::vector<ScheduleEntry> effective_schedule(const SimConfig& config) {
  if (config.schedule.empty()) return {ScheduleEntry{0.0, config.command}};
  std::vector<ScheduleEntry> out;
  if (config.schedule.front().start > 0) out.push_back(ScheduleEntry{0.0, Command{}});
  out.insert(out.end(), config.schedule.begin(), config.schedule.end());
  return out;
}

SimResult run_simulation(Robot& robot, JointTargetSource& source, const SimConfig& config) {
  Loop loop(robot, source, config);
  return loop.run();
}

}  // namespace capstep_sim
