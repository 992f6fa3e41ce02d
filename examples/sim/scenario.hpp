// capstep_sim --scenario FILE.json: a run as a file (nlohmann/json): model, leg joints, command or
// command schedule, pushes, noise, seed, duration, rate, balance, walker settings. Every key is
// optional; an unknown key, a wrong type or a value out of range is an error naming the file and
// the key. docs/simulation.md ("Scenario files") lists the keys.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "simulation.hpp"

namespace capstep_sim {

struct Scenario {
  std::optional<std::string> model;  ///< resolved against the file's folder when relative
  std::optional<std::vector<std::string>> leg_joints;
  std::optional<Command> command;
  std::optional<std::vector<std::array<double, 4>>> schedule;  ///< start, vx, vy, vyaw
  std::optional<std::vector<Push>> pushes;
  std::optional<bool> noise, balance;
  std::optional<std::uint64_t> seed;
  std::optional<double> duration, rate;
  std::optional<std::vector<std::pair<std::string, double>>> settings;
};

/// Reads `path`; throws std::runtime_error("FILE: key: why") on any error.
Scenario load_scenario(const std::string& path);

}  // namespace capstep_sim
