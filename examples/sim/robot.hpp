// The simulated robot: an MJCF humanoid loaded with MuJoCo, its 12 leg joints found by name, and
// the kinematic model (joint axes, offsets, inertials, sole frames) read back from the model so
// any humanoid with the usual leg layout can be driven. Example code: it may allocate at load.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <mujoco/mujoco.h>

#include "capstep/robot/description.hpp"
#include "capstep/robot/leg_geometry.hpp"

namespace capstep_sim {

constexpr int kJointsPerLeg = 6;
constexpr int kLegJoints = 2 * kJointsPerLeg;
using JointVector = std::array<double, kLegJoints>;  ///< left leg first, order of LegJoint

/// Order of the joints within one leg (the --leg-joints order).
enum LegJoint : int { hip_yaw = 0, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll };
enum Side : int { left = 0, right = 1 };

/// One leg joint as found in the MJCF, in the frames MuJoCo uses.
struct JointInfo {
  int joint_id = -1;
  int body_id = -1;  ///< the body the joint moves
  int qpos_adr = -1;
  int dof_adr = -1;
  int actuator_id = -1;                     ///< the position actuator driving this joint
  double force_limit = 0;                   ///< [N*m] actuator forcerange (max |.|)
  double range_lower = 0, range_upper = 0;  ///< [rad] joint range (when limited)
  bool limited = false;
  Eigen::Vector3d axis_in_body = Eigen::Vector3d::Zero();    ///< unit joint axis, body frame
  Eigen::Vector3d anchor_in_body = Eigen::Vector3d::Zero();  ///< joint position, body frame [m]
  Eigen::Vector3d body_in_parent = Eigen::Vector3d::Zero();  ///< body origin in parent [m]
  Eigen::Quaterniond parent_from_body = Eigen::Quaterniond::Identity();
  double mass = 0;                                         ///< body mass [kg]
  Eigen::Vector3d com_in_body = Eigen::Vector3d::Zero();   ///< body CoM [m]
  Eigen::Vector3d inertia_diag = Eigen::Vector3d::Zero();  ///< principal inertia [kg*m^2]
  Eigen::Quaterniond body_from_inertia = Eigen::Quaterniond::Identity();
  Eigen::Vector3d axis_in_torso = Eigen::Vector3d::Zero();    ///< axis at the zero pose
  Eigen::Vector3d anchor_in_torso = Eigen::Vector3d::Zero();  ///< anchor at the zero pose [m]
};

/// The sole of one foot: the bottom face of the foot's lowest collision box.
struct Sole {
  int geom_id = -1;
  int foot_body_id = -1;                                     ///< body of the ankle roll joint
  Eigen::Vector3d centre_in_foot = Eigen::Vector3d::Zero();  ///< bottom face centre [m]
  Eigen::Matrix3d foot_from_sole = Eigen::Matrix3d::Identity();
  Eigen::Vector2d half_size = Eigen::Vector2d::Zero();  ///< sole half length, width [m]
};

/// Leg dimensions at the zero pose, in the torso frame, for closed-form leg geometry: measured
/// from the joint axis LINES (capstep/robot/leg_geometry.hpp), wherever the anchors sit on them.
struct LegDimensions {
  Eigen::Vector3d hip_in_torso = Eigen::Vector3d::Zero();    ///< hip centre (hip axes' closest point) [m]
  Eigen::Vector3d ankle_in_torso = Eigen::Vector3d::Zero();  ///< ankle centre (ankle axes' closest point) [m]
  double thigh = 0;                                          ///< hip to knee [m]
  double shin = 0;                                           ///< knee to ankle [m]
  double ankle_to_sole = 0;                                  ///< ankle to sole plane, vertical [m]
  Eigen::Vector3d sole_in_ankle = Eigen::Vector3d::Zero();   ///< sole centre - ankle, torso axes
  /// The check of the leg's axes (1 mm, 1 mrad); its axis_sign holds each joint's sign against
  /// the canonical axis, its issue/joint/miss what is wrong when not ok.
  capstep::robot::LegGeometryCheck<double> geometry{};
  /// The leg's joints in the order the MJCF body tree mounts them from the torso (the hip's three
  /// in any order; capstep/robot/leg_chain.hpp).
  capstep::robot::LegChainOrder chain{};
  bool closed_form_layout = false;  ///< geometry.status == ok and the canonical chain
};

struct Leg {
  std::array<JointInfo, kJointsPerLeg> joints;
  Sole sole;
  LegDimensions dimensions;
};

/// The loaded model plus everything the harness found in it.
class Robot {
 public:
  Robot() = default;
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;
  Robot(Robot&& other) noexcept;
  Robot& operator=(Robot&& other) noexcept;
  ~Robot();

  /// Loads `model_path` and finds the 12 `leg_joint_names` (hip yaw, hip roll, hip pitch, knee,
  /// ankle pitch, ankle roll; left leg first). Returns false and sets `error` on failure.
  bool load(const std::string& model_path, const std::array<std::string, kLegJoints>& leg_joint_names,
            std::string& error);

  mjModel* model = nullptr;
  mjData* data = nullptr;
  int torso_body = -1;      ///< the body with the free joint
  int torso_qpos_adr = -1;  ///< its 7 qpos (position, quaternion w x y z)
  int torso_dof_adr = -1;
  std::array<Leg, 2> legs;
  double total_mass = 0;  ///< [kg]
  int imu_site = -1;      ///< site of the gyro (-1: derive IMU readings from the torso body)
  int gyro_adr = -1, accel_adr = -1, quat_adr = -1;  ///< sensordata addresses (-1: missing)
  std::vector<double> qpos_initial;            ///< the model's qpos0, held by joints other than the legs
  std::vector<int> foot_geoms;                 ///< every collision geom on either foot subtree
  std::vector<int> nonfoot_geoms;              ///< the robot's other collision geoms (fall contact)
  std::vector<Eigen::Vector3d> body_com_zero;  ///< each body's CoM at the zero pose, torso frame [m]
  std::vector<int> robot_bodies;               ///< bodies of the robot (the torso's subtree)
  Eigen::Quaterniond torso_from_imu = Eigen::Quaterniond::Identity();  ///< IMU site in the torso
  /// The robot as capstep sees it, from the MJCF: each leg joint's axis sign (from the geometry
  /// check), zero offset (the joint's ref, qpos0), limits (joint range within the actuator's
  /// ctrlrange) and stiffness (the actuator's kp); the left leg's geometry; every body's mass
  /// lumped into the leg frame that moves it (the torso for the rest); the left sole's size.
  capstep::robot::RobotDescription<double> description{};

  /// Joint index (0..11) -> JointInfo.
  const JointInfo& joint(int index) const {
    return legs[index / kJointsPerLeg].joints[index % kJointsPerLeg];
  }

 private:
  void build_description(const mjModel* m);
};

/// "left hip_pitch": a leg joint's name for messages.
std::string leg_joint_label(int side, int joint);

/// What is wrong with a leg's geometry, naming the joints and the miss in mm (or degrees).
std::string describe_geometry_issue(int side, const capstep::robot::LegGeometryCheck<double>& check);

/// Why a leg is not the closed form: its hip joints' chain order when that is not the canonical
/// one, else describe_geometry_issue.
std::string describe_leg_layout(int side, const LegDimensions& dim);

/// MuJoCo's arrays as Eigen values: a 3-vector and a row-major 3x3 matrix.
inline Eigen::Vector3d to_vec3(const mjtNum* p) { return Eigen::Vector3d(p[0], p[1], p[2]); }
inline Eigen::Matrix3d to_mat3(const mjtNum* r) {
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = r[3 * i + j];
  return out;
}

/// The default leg joint names of the project's own model (examples/sim/models/darwin_class.xml).
std::array<std::string, kLegJoints> default_leg_joint_names();

}  // namespace capstep_sim
