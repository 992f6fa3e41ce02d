#include "metrics_json.hpp"

#include <cmath>

namespace capstep_sim {
namespace {

/// A finite number, or null (JSON has no NaN).
nlohmann::ordered_json number(double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nullptr; }

}  // namespace

nlohmann::ordered_json metrics_json(const Metrics& m, const std::string& source_name,
                                    const std::vector<std::vector<CommandClamp>>& clamps) {
  nlohmann::ordered_json j;
  j["fell"] = m.fell;
  j["time_to_fall"] = m.fell ? number(m.time_to_fall) : nullptr;
  j["distance_x"] = number(m.distance_x);
  j["distance_y"] = number(m.distance_y);
  j["mean_vx"] = number(m.mean_vx);
  j["mean_vy"] = number(m.mean_vy);
  j["mean_vyaw"] = number(m.mean_vyaw);
  j["source"] = source_name;
  j["simulated_s"] = number(m.simulated);
  j["wall_s"] = number(m.wall);
  j["realtime_factor"] = number(m.wall > 0 ? m.simulated / m.wall : 0);
  j["com_height_mean"] = number(m.com_height_mean);
  j["com_height_min"] = number(m.com_height_min);
  j["com_height_max"] = number(m.com_height_max);
  j["saturation"] = number(m.saturation);
  j["foot_slip"] = number(m.foot_slip);
  j["tracking_rms"] = number(m.tracking_rms);
  j["footsteps"] = m.footsteps;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < clamps.size() && k < m.segments.size(); ++k) {
    for (const CommandClamp& c : clamps[k]) {
      list.push_back({{"start", number(m.segments[k].start)},
                      {"component", c.component},
                      {"commanded", number(c.commanded)},
                      {"used", number(c.used)},
                      {"limit", c.limit}});
    }
  }
  j["command_clamped"] = !list.empty();
  j["command_clamps"] = list;
  nlohmann::ordered_json segments = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < m.segments.size(); ++k) {
    const SegmentMetrics& s = m.segments[k];
    segments.push_back({{"start", number(s.start)},
                        {"end", number(s.end)},
                        {"vx", number(s.command.vx)},
                        {"vy", number(s.command.vy)},
                        {"vyaw", number(s.command.vyaw)},
                        {"command_clamped", k < clamps.size() && !clamps[k].empty()},
                        {"measured_from", number(s.measured_from)},
                        {"measured_s", number(s.measured)},
                        {"mean_vx", number(s.mean_vx)},
                        {"mean_vy", number(s.mean_vy)},
                        {"mean_vyaw", number(s.mean_vyaw)}});
  }
  j["segments"] = segments;
  return j;
}

}  // namespace capstep_sim
