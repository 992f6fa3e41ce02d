#include "robot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace capstep_sim {
namespace {

bool is_descendant(const mjModel* m, int body, int ancestor) {
  for (int b = body; b > 0; b = m->body_parentid[b]) {
    if (b == ancestor) return true;
  }
  return ancestor == 0;
}

Eigen::Quaterniond quat(const mjtNum* q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]); }

// Joint a is above joint b on one chain: b's body is below a's, or both turn one body and a comes
// first in it (MuJoCo applies a body's joints in their order, the first nearest the parent).
bool joint_above(const mjModel* m, const JointInfo& a, const JointInfo& b) {
  if (a.body_id == b.body_id) return a.joint_id < b.joint_id;
  return is_descendant(m, b.body_id, a.body_id);
}

bool is_collision_geom(const mjModel* m, int geom) {
  return m->geom_contype[geom] != 0 || m->geom_conaffinity[geom] != 0;
}

}  // namespace

std::string leg_joint_label(int side, int joint) {
  static const char* const names[kJointsPerLeg] = {"hip_yaw", "hip_roll",    "hip_pitch",
                                                   "knee",    "ankle_pitch", "ankle_roll"};
  return std::string(side == left ? "left " : "right ") +
         (joint >= 0 && joint < kJointsPerLeg ? names[joint] : "?");
}

std::string describe_geometry_issue(int side, const capstep::robot::LegGeometryCheck<double>& g) {
  using capstep::robot::LegGeometryIssue;
  char text[256];
  const std::string who = leg_joint_label(side, g.joint);
  const std::string other = g.other >= 0 ? leg_joint_label(side, g.other) : std::string();
  switch (g.issue) {
    case LegGeometryIssue::none: return "none";
    case LegGeometryIssue::bad_axis:
      std::snprintf(text, sizeof text, "%s: zero or non-finite joint axis", who.c_str());
      break;
    case LegGeometryIssue::not_aligned:
      std::snprintf(text, sizeof text, "%s: axis %.2f deg off the torso's x/y/z at the zero pose",
                    who.c_str(), g.miss * 180 / M_PI);
      break;
    case LegGeometryIssue::axes_miss:
      std::snprintf(text, sizeof text, "%s axis misses the %s axis by %.2f mm (tolerance 1 mm)", who.c_str(),
                    other.c_str(), g.miss * 1e3);
      break;
    case LegGeometryIssue::not_parallel:
      std::snprintf(text, sizeof text, "%s axis is %.2f deg from parallel to the %s axis", who.c_str(),
                    g.miss * 180 / M_PI, other.c_str());
      break;
    case LegGeometryIssue::offset:
      std::snprintf(text, sizeof text, "%s centre is %.2f mm off the line below the %s centre (a leg offset)",
                    who.c_str(), g.miss * 1e3, other.c_str());
      break;
  }
  return text;
}

std::string describe_leg_layout(int side, const LegDimensions& dim) {
  if (dim.chain.canonical()) return describe_geometry_issue(side, dim.geometry);
  static const char* const hip[3] = {"yaw", "roll", "pitch"};
  std::string text = std::string(side == left ? "left" : "right") + " hip joints mounted";
  for (int n = 0; n < 3; ++n) text += std::string(n == 0 ? " " : " -> ") + hip[dim.chain.joint[n]];
  return text + " from the torso (the closed form's order: yaw -> roll -> pitch)";
}

std::array<std::string, kLegJoints> default_leg_joint_names() {
  return {"l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll",
          "r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll"};
}

void Robot::build_description(const mjModel* m) {
  capstep::robot::RobotDescription<double>& d = description;
  for (int i = 0; i < kLegJoints; ++i) {
    const JointInfo& j = joint(i);
    capstep::robot::ServoJoint<double>& servo = d.joints[i];
    servo.axis_sign = legs[i / kJointsPerLeg].dimensions.geometry.axis_sign[i % kJointsPerLeg];
    servo.zero_offset = m->qpos0[j.qpos_adr];
    servo.lower = j.limited ? j.range_lower : -std::numeric_limits<double>::infinity();
    servo.upper = j.limited ? j.range_upper : std::numeric_limits<double>::infinity();
    const int a = j.actuator_id;
    if (m->actuator_ctrllimited[a]) {
      servo.lower = std::max(servo.lower, m->actuator_ctrlrange[2 * a]);
      servo.upper = std::min(servo.upper, m->actuator_ctrlrange[2 * a + 1]);
    }
    servo.stiffness = m->actuator_gainprm[mjNGAIN * a];
    // No-load speed: the stall torque (forcerange) over the damping (the motor's torque-speed
    // slope, as the MJCF models it): the joint's, plus the servo's velocity gain kv where its
    // bias has one (bias -kp q - kv q', as a <position kv=...> writes; Booster T1's kv 5).
    const double damping = m->dof_damping[j.dof_adr] - m->actuator_biasprm[mjNBIAS * a + 2];
    servo.max_speed = j.force_limit > 0 && damping > 0 ? j.force_limit / damping : 0;
  }
  // Each leg's axis lines as the MJCF mounts them, along the canonical directions, and the order
  // of its joints along the chain: the walker models a leg the closed form does not fit from
  // these and solves it numerically.
  d.has_leg_axes = true;
  for (int side = 0; side < 2; ++side) {
    const Leg& leg = legs[side];
    d.leg_chain[side] = leg.dimensions.chain;
    for (int k = 0; k < kJointsPerLeg; ++k) {
      const JointInfo& j = leg.joints[k];
      d.leg_axes[side].joint[k] = {j.anchor_in_torso,
                                   double(leg.dimensions.geometry.axis_sign[k]) * j.axis_in_torso};
    }
    d.sole_in_torso[side] = leg.dimensions.ankle_in_torso + leg.dimensions.sole_in_ankle;
  }
  const LegDimensions& dim = legs[left].dimensions;
  d.leg.hip_in_root = dim.hip_in_torso;
  d.leg.thigh_length = dim.thigh;
  d.leg.shin_length = dim.shin;
  d.leg.sole_in_ankle = dim.sole_in_ankle;
  d.foot_size = 2 * legs[left].sole.half_size;
  // Each body's mass goes to the frame of the deepest leg joint above it (the torso otherwise),
  // its CoM relative to that frame's origin in capstep's leg (leg_model.hpp: the hip centre for
  // the hip joints, the knee below it, the ankle below that; the right leg mirrors the left).
  std::array<double, kLegJoints + 1> mass{};  // [kLegJoints]: the torso
  std::array<Eigen::Vector3d, kLegJoints + 1> moment;
  moment.fill(Eigen::Vector3d::Zero());
  for (int b : robot_bodies) {
    int frame = kLegJoints;
    for (int i = kLegJoints - 1; i >= 0 && frame == kLegJoints; --i) {  // deepest joint first
      const int side = i / kJointsPerLeg,
                f = side * kJointsPerLeg + legs[side].dimensions.chain.joint[i % kJointsPerLeg];
      if (is_descendant(m, b, joint(f).body_id)) frame = f;
    }
    mass[frame] += m->body_mass[b];
    moment[frame] += m->body_mass[b] * body_com_zero[b];
  }
  for (int f = 0; f <= kLegJoints; ++f) {
    capstep::robot::LinkMass<double>& link = f == kLegJoints ? d.torso : d.links[f];
    link.mass = mass[f];
    if (!(mass[f] > 0)) continue;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    if (f < kLegJoints) {
      const int k = f % kJointsPerLeg;
      origin = d.leg.hip_for(f < kJointsPerLeg ? capstep::leg::Side::left : capstep::leg::Side::right);
      if (k >= knee) origin.z() -= d.leg.thigh_length;
      if (k >= ankle_pitch) origin.z() -= d.leg.shin_length;
    }
    link.com = moment[f] / mass[f] - origin;
  }
}

Robot::Robot(Robot&& other) noexcept { *this = std::move(other); }

Robot& Robot::operator=(Robot&& other) noexcept {
  if (this != &other) {
    if (data != nullptr) mj_deleteData(data);
    if (model != nullptr) mj_deleteModel(model);
    model = std::exchange(other.model, nullptr);
    data = std::exchange(other.data, nullptr);
    torso_body = other.torso_body;
    torso_qpos_adr = other.torso_qpos_adr;
    torso_dof_adr = other.torso_dof_adr;
    legs = other.legs;
    total_mass = other.total_mass;
    imu_site = other.imu_site;
    gyro_adr = other.gyro_adr;
    accel_adr = other.accel_adr;
    quat_adr = other.quat_adr;
    qpos_initial = std::move(other.qpos_initial);
    foot_geoms = std::move(other.foot_geoms);
    nonfoot_geoms = std::move(other.nonfoot_geoms);
    body_com_zero = std::move(other.body_com_zero);
    robot_bodies = std::move(other.robot_bodies);
    torso_from_imu = other.torso_from_imu;
    description = other.description;
  }
  return *this;
}

Robot::~Robot() {
  if (data != nullptr) mj_deleteData(data);
  if (model != nullptr) mj_deleteModel(model);
}

bool Robot::load(const std::string& model_path, const std::array<std::string, kLegJoints>& names,
                 std::string& error) {
  char load_error[1024] = "";
  model = mj_loadXML(model_path.c_str(), nullptr, load_error, sizeof load_error);
  if (model == nullptr) {
    error = "cannot load " + model_path + ": " + load_error;
    return false;
  }
  data = mj_makeData(model);
  const mjModel* m = model;

  // The floating base: the (single) body with a free joint.
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_FREE) continue;
    if (torso_body >= 0) {
      error = "more than one free joint: the harness drives one robot";
      return false;
    }
    torso_body = m->jnt_bodyid[j];
    torso_qpos_adr = m->jnt_qposadr[j];
    torso_dof_adr = m->jnt_dofadr[j];
  }
  if (torso_body < 0) {
    error = "no free joint: the robot's torso must be a floating body";
    return false;
  }

  for (int index = 0; index < kLegJoints; ++index) {
    JointInfo& info = legs[index / kJointsPerLeg].joints[index % kJointsPerLeg];
    const int j = mj_name2id(m, mjOBJ_JOINT, names[index].c_str());
    if (j < 0) {
      error = "leg joint '" + names[index] + "' not found in " + model_path;
      return false;
    }
    if (m->jnt_type[j] != mjJNT_HINGE) {
      error = "leg joint '" + names[index] + "' is not a hinge";
      return false;
    }
    info.joint_id = j;
    info.body_id = m->jnt_bodyid[j];
    if (!is_descendant(m, info.body_id, torso_body)) {
      error = "leg joint '" + names[index] + "' is not on the robot's torso";
      return false;
    }
    info.qpos_adr = m->jnt_qposadr[j];
    info.dof_adr = m->jnt_dofadr[j];
    info.limited = m->jnt_limited[j] != 0;
    info.range_lower = m->jnt_range[2 * j];
    info.range_upper = m->jnt_range[2 * j + 1];
    info.axis_in_body = to_vec3(m->jnt_axis + 3 * j).normalized();
    info.anchor_in_body = to_vec3(m->jnt_pos + 3 * j);
    const int b = info.body_id;
    info.body_in_parent = to_vec3(m->body_pos + 3 * b);
    info.parent_from_body = quat(m->body_quat + 4 * b);
    info.mass = m->body_mass[b];
    info.com_in_body = to_vec3(m->body_ipos + 3 * b);
    info.inertia_diag = to_vec3(m->body_inertia + 3 * b);
    info.body_from_inertia = quat(m->body_iquat + 4 * b);
    for (int a = 0; a < m->nu; ++a) {
      if (m->actuator_trntype[a] != mjTRN_JOINT || m->actuator_trnid[2 * a] != j) continue;
      // A position servo: gain kp on ctrl, bias -kp on the joint position.
      const bool position_servo = m->actuator_gaintype[a] == mjGAIN_FIXED &&
                                  m->actuator_biastype[a] == mjBIAS_AFFINE &&
                                  m->actuator_biasprm[mjNBIAS * a + 1] < 0;
      if (!position_servo) continue;
      info.actuator_id = a;
      info.force_limit = m->actuator_forcelimited[a] ? std::max(std::fabs(m->actuator_forcerange[2 * a]),
                                                                std::fabs(m->actuator_forcerange[2 * a + 1]))
                                                     : std::numeric_limits<double>::infinity();
    }
    if (info.actuator_id < 0) {
      error = "leg joint '" + names[index] + "' has no position actuator";
      return false;
    }
  }
  // Each leg's chain from the MJCF body tree: the three hip joints in any order (pitch, roll, yaw
  // on Booster T1), then the knee, ankle pitch and ankle roll, each below the one before.
  for (int side = 0; side < 2; ++side) {
    const auto& leg_joints = legs[side].joints;
    capstep::robot::LegChainOrder& chain = legs[side].dimensions.chain;
    for (int i = 1; i < 3; ++i) {  // insertion sort of the hip joints, the topmost first
      for (int n = i; n > 0 && joint_above(m, leg_joints[chain.joint[n]], leg_joints[chain.joint[n - 1]]);
           --n)
        std::swap(chain.joint[n], chain.joint[n - 1]);
    }
    for (int n = 1; n < kJointsPerLeg; ++n) {
      const int prev = chain.joint[n - 1], cur = chain.joint[n];
      if (!joint_above(m, leg_joints[prev], leg_joints[cur])) {
        error = "leg joints out of order: '" + names[side * kJointsPerLeg + cur] + "' is not below '" +
                names[side * kJointsPerLeg + prev] + "'";
        return false;
      }
    }
  }

  // The zero pose: model qpos0 (each joint at its ref, the pose the MJCF's bodies are written
  // in), torso upright at the origin.
  qpos_initial.assign(m->qpos0, m->qpos0 + m->nq);
  mju_copy(data->qpos, m->qpos0, m->nq);
  for (int i = 0; i < 7; ++i) data->qpos[torso_qpos_adr + i] = (i == 3 ? 1.0 : 0.0);
  mj_kinematics(model, data);
  const Eigen::Vector3d torso_pos = to_vec3(data->xpos + 3 * torso_body);
  const Eigen::Matrix3d torso_rot = to_mat3(data->xmat + 9 * torso_body);
  auto in_torso = [&](const Eigen::Vector3d& world) -> Eigen::Vector3d {
    return torso_rot.transpose() * (world - torso_pos);
  };
  for (auto& leg : legs) {
    for (auto& info : leg.joints) {
      info.axis_in_torso = torso_rot.transpose() * to_vec3(data->xaxis + 3 * info.joint_id);
      info.anchor_in_torso = in_torso(to_vec3(data->xanchor + 3 * info.joint_id));
    }
  }

  // Masses and collision geoms of the robot; each foot's sole from its lowest collision box.
  total_mass = 0;
  body_com_zero.assign(m->nbody, Eigen::Vector3d::Zero());
  for (int b = 0; b < m->nbody; ++b) {
    body_com_zero[b] = in_torso(to_vec3(data->xipos + 3 * b));
    if (!is_descendant(m, b, torso_body)) continue;
    total_mass += m->body_mass[b];
    robot_bodies.push_back(b);
  }
  for (int side = 0; side < 2; ++side) {
    Leg& leg = legs[side];
    Sole& sole = leg.sole;
    sole.foot_body_id = leg.joints[ankle_roll].body_id;
    double lowest = std::numeric_limits<double>::infinity();
    Eigen::Vector3d lowest_centre = Eigen::Vector3d::Zero();
    for (int g = 0; g < m->ngeom; ++g) {
      if (!is_collision_geom(m, g) || !is_descendant(m, m->geom_bodyid[g], sole.foot_body_id)) continue;
      foot_geoms.push_back(g);
      if (m->geom_type[g] != mjGEOM_BOX) continue;
      const Eigen::Matrix3d rot = torso_rot.transpose() * to_mat3(data->geom_xmat + 9 * g);
      const Eigen::Vector3d centre = in_torso(to_vec3(data->geom_xpos + 3 * g));
      const Eigen::Vector3d size = to_vec3(m->geom_size + 3 * g);
      // The local axis closest to the torso's vertical is the sole normal.
      int normal_axis = 0;
      for (int k = 1; k < 3; ++k) {
        if (std::fabs(rot(2, k)) > std::fabs(rot(2, normal_axis))) normal_axis = k;
      }
      const double down = rot(2, normal_axis) > 0 ? -1.0 : 1.0;
      const Eigen::Vector3d bottom = centre + rot.col(normal_axis) * (down * size[normal_axis]);
      if (bottom.z() >= lowest) continue;
      lowest = bottom.z();
      lowest_centre = bottom;
      sole.geom_id = g;
      // Sole length along the torso's x, width along y.
      const int a = (normal_axis + 1) % 3, c = (normal_axis + 2) % 3;
      const bool a_is_x = std::fabs(rot(0, a)) >= std::fabs(rot(0, c));
      sole.half_size = a_is_x ? Eigen::Vector2d(size[a], size[c]) : Eigen::Vector2d(size[c], size[a]);
    }
    if (sole.geom_id < 0) {
      error = std::string(side == left ? "left" : "right") + " foot has no collision box (the sole)";
      return false;
    }
    const Eigen::Matrix3d foot_rot = torso_rot.transpose() * to_mat3(data->xmat + 9 * sole.foot_body_id);
    const Eigen::Vector3d foot_pos = in_torso(to_vec3(data->xpos + 3 * sole.foot_body_id));
    sole.centre_in_foot = foot_rot.transpose() * (lowest_centre - foot_pos);
    sole.foot_from_sole = foot_rot.transpose();  // sole axes = torso axes at the zero pose

    LegDimensions& dim = leg.dimensions;
    capstep::robot::LegAxes<double> axes;
    for (int k = 0; k < kJointsPerLeg; ++k)
      axes.joint[k] = {leg.joints[k].anchor_in_torso, leg.joints[k].axis_in_torso};
    dim.geometry = capstep::robot::check_leg_geometry(axes);
    dim.closed_form_layout = dim.geometry.status == capstep::Status::ok && dim.chain.canonical();
    dim.hip_in_torso = dim.geometry.hip_centre;
    dim.ankle_in_torso = dim.geometry.ankle_centre;
    dim.thigh = dim.geometry.thigh;
    dim.shin = dim.geometry.shin;
    dim.ankle_to_sole = dim.ankle_in_torso.z() - lowest_centre.z();
    dim.sole_in_ankle = lowest_centre - dim.ankle_in_torso;
  }
  build_description(m);
  for (int g = 0; g < m->ngeom; ++g) {
    const int b = m->geom_bodyid[g];
    if (!is_collision_geom(m, g) || !is_descendant(m, b, torso_body)) continue;
    if (is_descendant(m, b, legs[left].sole.foot_body_id) ||
        is_descendant(m, b, legs[right].sole.foot_body_id))
      continue;
    nonfoot_geoms.push_back(g);
  }

  // IMU: the first gyro, accelerometer and framequat sensors (on the torso's sites).
  for (int s = 0; s < m->nsensor; ++s) {
    const int type = m->sensor_type[s];
    if (type == mjSENS_GYRO && gyro_adr < 0) {
      gyro_adr = m->sensor_adr[s];
      imu_site = m->sensor_objid[s];
      const Eigen::Matrix3d site_rot = torso_rot.transpose() * to_mat3(data->site_xmat + 9 * imu_site);
      torso_from_imu = Eigen::Quaterniond(site_rot);
    } else if (type == mjSENS_ACCELEROMETER && accel_adr < 0) {
      accel_adr = m->sensor_adr[s];
    } else if (type == mjSENS_FRAMEQUAT && quat_adr < 0) {
      quat_adr = m->sensor_adr[s];
    }
  }
  return true;
}

}  // namespace capstep_sim
