// What capstep_sim writes: the JSON metrics line, the per-cycle CSV, the gnuplot PNG and the
// stick-figure GIF.
#pragma once

#include <string>
#include <vector>

#include "robot.hpp"
#include "simulation.hpp"

namespace capstep_sim {

/// The metrics as one JSON object (one line), with the joint-target source's name, the schedule's
/// segments and `command_clamped` (any segment's command beyond the source's limits; `clamps[k]`
/// are segment k's clamped components, listed in `command_clamps` with the segment's start).
std::string metrics_json(const Metrics& metrics, const char* source_name,
                         const std::vector<std::vector<CommandClamp>>& clamps = {});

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
