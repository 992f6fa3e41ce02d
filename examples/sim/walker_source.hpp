// capstep's walker (include/capstep/gait/walker.hpp) as the harness' joint-target source: its
// body model (leg geometry, link masses) is built from the loaded MJCF.
#pragma once

#include "capstep/gait/walker.hpp"
#include "joint_sources.hpp"
#include "robot.hpp"

namespace capstep_sim {

/// The walker's body model from the MJCF: leg parameters from the left leg's dimensions (the
/// right leg mirrors it), each body's mass lumped into the leg frame that moves it (the torso
/// frame for everything else, arms and head included).
capstep::gait::BodyModel<double> body_model_from(const Robot& robot);

/// Walker parameters for a robot: CoM height from its standing pose, lateral offset from its hips.
capstep::gait::WalkerParamsd walker_params_for(const Robot& robot, bool balance);

class WalkerSource final : public JointTargetSource {
 public:
  WalkerSource(const Robot& robot, const capstep::gait::WalkerParamsd& params) noexcept;
  const char* name() const noexcept override { return "walker"; }
  void update(double dt, const SensorFrame& sensors, const Command& command,
              JointVector& targets) noexcept override;
  const capstep::gait::WalkerOutput<double>& last() const noexcept { return last_; }

 private:
  capstep::gait::Walkerd walker_;
  Eigen::Quaterniond imu_from_torso_;
  capstep::gait::WalkerOutput<double> last_{};
  JointVector standing_{};
  bool started_ = false;
};

}  // namespace capstep_sim
