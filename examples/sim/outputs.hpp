// What capstep_sim writes (the JSON metrics line: metrics_json.hpp): the per-cycle CSV, the gnuplot PNG and the
// stick-figure GIF.
#pragma once

#include <string>
#include <vector>

#include "robot.hpp"
#include "simulation.hpp"

namespace capstep_sim {

/// One row per control cycle: time, CoM, torso attitude, CoP, soles, foot forces, push, and each
/// leg joint's target, measured angle and torque (named after the MJCF joints).
bool write_csv(const std::string& path, const SimResult& result, const Robot& robot);

/// A PNG (gnuplot-nox), one column of panels with the legends outside: the top view of CoM, CoP
/// and footsteps (equal axes, the last 1 m of CoM path); CoM and CoP x over time; the same for y;
/// tracking of the left leg's pitch and roll joints over the last 5 s; CoM height and torso attitude.
bool write_plot(const std::string& path, const SimResult& result, const Robot& robot, std::string& error);

/// An animated GIF: side view (x-z) and front view (y-z) stick figures following the robot.
bool write_gif(const std::string& path, const SimResult& result, double frame_rate);

}  // namespace capstep_sim
