// capstep_sim's JSON (nlohmann/json, Debian nlohmann-json3-dev): the metrics line and the push
// sweep. Keys in the order written, numbers at full precision, NaN and infinities as null; the
// keys are documented in docs/simulation.md ("JSON output").
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "simulation.hpp"

namespace capstep_sim {

/// The metrics as one JSON object, with the joint-target source's name, the schedule's segments
/// and `command_clamped` (any segment's command beyond the source's limits; `clamps[k]` are
/// segment k's clamped components, listed in `command_clamps` with the segment's start).
nlohmann::ordered_json metrics_json(const Metrics& metrics, const std::string& source_name,
                                    const std::vector<std::vector<CommandClamp>>& clamps = {});

}  // namespace capstep_sim
