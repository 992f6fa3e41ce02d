#include "scenario.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace capstep_sim {
namespace {

using Json = nlohmann::json;

/// Errors carry the file and the key's path.
struct Reader {
  std::string file;
  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw std::runtime_error(file + ": " + key + ": " + why);
  }
  double number(const Json& v, const std::string& key, double lo, double hi) const {
    if (!v.is_number()) fail(key, std::string("must be a number, not ") + v.type_name());
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi)
      fail(key, "must be in [" + Json(lo).dump() + ", " + Json(hi).dump() + "], not " + v.dump());
    return x;
  }
  bool boolean(const Json& v, const std::string& key) const {
    if (!v.is_boolean()) fail(key, std::string("must be true or false, not ") + v.type_name());
    return v.get<bool>();
  }
  const Json& array(const Json& v, const std::string& key) const {
    if (!v.is_array()) fail(key, std::string("must be an array, not ") + v.type_name());
    return v;
  }
  /// An object with only `allowed` keys.
  const Json& object(const Json& v, const std::string& key,
                     std::initializer_list<const char*> allowed) const {
    if (!v.is_object()) fail(key, std::string("must be an object, not ") + v.type_name());
    for (const auto& item : v.items()) {
      bool known = false;
      for (const char* a : allowed) known = known || item.key() == a;
      if (!known) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(key.empty() ? item.key() : key + "." + item.key(), "unknown key (known: " + list + ")");
      }
    }
    return v;
  }
  /// v[name] as a number, `fallback` when absent.
  double field(const Json& v, const std::string& key, const char* name, double lo, double hi,
               double fallback) const {
    return v.contains(name) ? number(v.at(name), key + "." + name, lo, hi) : fallback;
  }
};

Command command(const Reader& r, const Json& v, const std::string& key) {
  r.object(v, key, {"vx", "vy", "vyaw"});
  return Command{r.field(v, key, "vx", -HUGE_VAL, HUGE_VAL, 0), r.field(v, key, "vy", -HUGE_VAL, HUGE_VAL, 0),
                 r.field(v, key, "vyaw", -HUGE_VAL, HUGE_VAL, 0)};
}

}  // namespace

Scenario load_scenario(const std::string& path) {
  const Reader r{"--scenario " + path};
  std::ifstream in(path);
  if (!in) throw std::runtime_error(r.file + ": cannot read the file");
  Json j;
  try {
    j = Json::parse(in);
  } catch (const Json::parse_error& e) {
    throw std::runtime_error(r.file + ": not JSON: " + e.what());
  }
  r.object(j, "",
           {"model", "leg_joints", "command", "schedule", "pushes", "noise", "seed", "duration", "rate",
            "balance", "settings", "description"});
  Scenario s;
  if (j.contains("model")) {
    if (!j.at("model").is_string()) r.fail("model", "must be a string (an MJCF file)");
    std::string model = j.at("model").get<std::string>();
    const std::size_t slash = path.find_last_of('/');
    if (!model.empty() && model[0] != '/' && slash != std::string::npos)
      model = path.substr(0, slash + 1) + model;
    s.model = model;
  }
  if (j.contains("leg_joints")) {
    std::vector<std::string> names;
    for (const Json& n : r.array(j.at("leg_joints"), "leg_joints")) {
      if (!n.is_string()) r.fail("leg_joints", "must be joint names (strings)");
      names.push_back(n.get<std::string>());
    }
    if (names.size() != 12) r.fail("leg_joints", "takes 12 joint names, got " + std::to_string(names.size()));
    s.leg_joints = names;
  }
  if (j.contains("command")) s.command = command(r, j.at("command"), "command");
  if (j.contains("schedule")) {
    if (j.contains("command"))
      r.fail("schedule", "replaces command (give the command as an entry at start 0)");
    std::vector<std::array<double, 4>> entries;
    const Json& list = r.array(j.at("schedule"), "schedule");
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::string key = "schedule[" + std::to_string(k) + "]";
      r.object(list[k], key, {"start", "vx", "vy", "vyaw"});
      if (!list[k].contains("start")) r.fail(key, "needs a start [s]");
      Json rest = list[k];
      rest.erase("start");
      const Command c = command(r, rest, key);
      entries.push_back({r.number(list[k].at("start"), key + ".start", 0, HUGE_VAL), c.vx, c.vy, c.vyaw});
    }
    s.schedule = entries;
  }
  if (j.contains("pushes")) {
    std::vector<Push> pushes;
    const Json& list = r.array(j.at("pushes"), "pushes");
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::string key = "pushes[" + std::to_string(k) + "]";
      r.object(list[k], key, {"time", "fx", "fy", "duration"});
      for (const char* need : {"time", "duration"})
        if (!list[k].contains(need)) r.fail(key, std::string("needs ") + need + " [s]");
      pushes.push_back(Push{r.field(list[k], key, "time", 0, HUGE_VAL, 0),
                            r.field(list[k], key, "fx", -HUGE_VAL, HUGE_VAL, 0),
                            r.field(list[k], key, "fy", -HUGE_VAL, HUGE_VAL, 0),
                            r.field(list[k], key, "duration", 1e-9, HUGE_VAL, 0)});
    }
    s.pushes = pushes;
  }
  if (j.contains("noise")) s.noise = r.boolean(j.at("noise"), "noise");
  if (j.contains("balance")) s.balance = r.boolean(j.at("balance"), "balance");
  if (j.contains("seed")) {
    if (!j.at("seed").is_number_unsigned())
      r.fail("seed", "must be a whole number >= 0, not " + j.at("seed").dump());
    s.seed = j.at("seed").get<std::uint64_t>();
  }
  if (j.contains("duration")) s.duration = r.number(j.at("duration"), "duration", 1e-9, HUGE_VAL);
  if (j.contains("rate")) s.rate = r.number(j.at("rate"), "rate", 10, 1000);
  if (j.contains("settings")) {
    const Json& v = j.at("settings");
    if (!v.is_object()) r.fail("settings", "must be an object of walker parameters");
    std::vector<std::pair<std::string, double>> settings;
    for (const auto& item : v.items())
      settings.emplace_back(item.key(),
                            r.number(item.value(), "settings." + item.key(), -HUGE_VAL, HUGE_VAL));
    s.settings = settings;
  }
  return s;
}

}  // namespace capstep_sim
