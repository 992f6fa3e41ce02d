// capstep_sim's command line, the program run as a subprocess (CAPSTEP_SIM_EXE, set by
// examples/sim/CMakeLists.txt): --help, unknown options, --schedule and --leg-joints parsing, the
// reported command clamping. Runs are short (0.5-1 s simulated).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>

#include "metrics_json.hpp"

namespace {

struct Run {
  int status = -1;  ///< exit code, -1 if the program did not exit normally
  std::string out, err;
};

/// capstep_sim with `arguments` (shell words), its stdout and stderr.
Run run_sim(const std::string& arguments) {
  const std::string err_path = "test_sim_cli_" + std::to_string(::getpid()) + ".stderr";
  const std::string command = std::string("'") + CAPSTEP_SIM_EXE + "' " + arguments + " 2>" + err_path;
  Run r;
  FILE* pipe = ::popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) r.out.append(buffer, n);
  const int status = ::pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream f(err_path);
  r.err.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  std::remove(err_path.c_str());
  return r;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

const char* const kOtherJoints[] = {"LeftHipYaw",     "LeftHipRoll",   "LeftHipPitch",    "LeftKnee",
                                    "LeftAnklePitch", "LeftAnkleRoll", "RightHipYaw",     "RightHipRoll",
                                    "RightHipPitch",  "RightKnee",     "RightAnklePitch", "RightAnkleRoll"};

std::string joined(int count, char separator) {
  std::string s;
  for (int k = 0; k < count; ++k) s += (k > 0 ? std::string(1, separator) : std::string()) + kOtherJoints[k];
  return s;
}

/// The JSON line without its wall-clock fields (they differ between two identical runs).
std::string without_wall_time(const std::string& json) {
  return std::regex_replace(json, std::regex(R"re("(wall_s|realtime_factor)":[^,]*,)re"), "");
}

}  // namespace

TEST_CASE("capstep_sim: --help prints the usage on stdout and exits 0", "[sim]") {
  const Run r = run_sim("--help");
  CAPTURE(r.out, r.err);
  CHECK(r.status == 0);
  CHECK(contains(r.out, "usage: capstep_sim"));
  CHECK(contains(r.out, "--schedule T:VX:VY:VYAW"));
}

TEST_CASE("capstep_sim: an unknown option exits 2 with a message", "[sim]") {
  const Run r = run_sim("--bogus");
  CAPTURE(r.err);
  CHECK(r.status == 2);
  CHECK(contains(r.err, "capstep_sim: The following argument was not expected: --bogus"));
  CHECK(contains(r.err, "capstep_sim --help lists the options"));
}

TEST_CASE("capstep_sim: NaN, negative durations and bad counts exit 2 with a message", "[sim]") {
  struct Case {
    const char* arguments;
    const char* message;
  };
  const Case cases[] = {
      {"--duration nan", "capstep_sim: --duration: 'nan' is not a positive finite number"},
      {"--duration -1", "capstep_sim: --duration: '-1' is not a positive finite number"},
      {"--vx nan", "capstep_sim: --vx: 'nan' is not a finite number"},
      {"--rate 5", "capstep_sim: --rate: '5' is outside [10, 1000]"},
      {"--seeds 101", "capstep_sim: --seeds: Value 101 not in range 0 to 100"},
      {"--seeds -1", "capstep_sim: --seeds: Value -1 not in range 0 to 100"},
      {"--push 1:2:3", "capstep_sim: --push takes T:FX:FY:DUR"},
      {"--push 1:2:3:-0.1", "capstep_sim: --push takes T:FX:FY:DUR"},
      {"--balance maybe", "capstep_sim: --balance: maybe not in {on,off}"},
      {"--set step_height", "capstep_sim: --set takes NAME=VALUE"},
  };
  for (const Case& c : cases) {
    const Run r = run_sim(std::string(c.arguments) + " --json");
    CAPTURE(c.arguments, r.err);
    CHECK(r.status == 2);
    CHECK(contains(r.err, c.message));
    CHECK(r.out.empty());
  }
}

TEST_CASE("capstep_sim: --schedule entries are checked (numbers, fields, increasing times)", "[sim]") {
  struct Case {
    const char* schedule;
    const char* message;
  };
  const Case cases[] = {
      {"0:0:0:0,3:x:0:0", "capstep_sim: --schedule entry 2 '3:x:0:0': VX is not a number"},
      {"0:0:0:0,3:0:0:0,2:0.1:0:0",
       "capstep_sim: --schedule entry 3 '2:0.1:0:0': T is not after the previous entry's 3 s"},
      {"1:0:0:0,1:0.1:0:0",
       "capstep_sim: --schedule entry 2 '1:0.1:0:0': T is not after the previous entry's 1 s"},
      {"0:0:inf:0", "capstep_sim: --schedule entry 1 '0:0:inf:0': VY is not finite"},
      {"0:0:0", "capstep_sim: --schedule entry 1 '0:0:0': takes T:VX:VY:VYAW"},
      {"0:0:0:0,", "capstep_sim: --schedule entry 2 '': takes T:VX:VY:VYAW"},
      {"-1:0:0:0", "capstep_sim: --schedule entry 1 '-1:0:0:0': T is negative"},
  };
  for (const Case& c : cases) {
    const Run r = run_sim(std::string("--schedule '") + c.schedule + "' --json");
    CAPTURE(c.schedule, r.err);
    CHECK(r.status == 2);
    CHECK(contains(r.err, c.message));
    CHECK(r.out.empty());
  }
  const Run late = run_sim("--schedule 0:0:0:0,2:0.1:0:0 --duration 1");
  CAPTURE(late.err);
  CHECK(late.status == 2);
  CHECK(
      contains(late.err, "--schedule entry 2 starts at 2 s, not before the end of the run (--duration 1 s)"));
  const Run both = run_sim("--vx 0.1 --schedule 0:0:0:0");
  CHECK(both.status == 2);
  CHECK(contains(both.err, "--schedule replaces --vx/--vy/--vyaw"));
}

TEST_CASE("capstep_sim: --schedule reports each segment's command and mean velocity in the JSON", "[sim]") {
  const Run r = run_sim("--schedule 0.5:0.1:0:0 --duration 1 --json");
  CAPTURE(r.out, r.err);
  REQUIRE(r.status == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  // The zero command before the first entry is a segment of its own; 0.25 s settling each.
  const nlohmann::json& segments = j.at("segments");
  REQUIRE(segments.size() == 2);
  const double expected[2][5] = {{0, 0.5, 0, 0.25, 0.5}, {0.5, 1, 0.1, 0.75, 1}};
  for (int k = 0; k < 2; ++k) {
    const nlohmann::json& seg = segments[static_cast<std::size_t>(k)];
    CAPTURE(k, seg.dump());
    CHECK(seg.at("start").get<double>() == expected[k][0]);
    CHECK(seg.at("end").get<double>() == expected[k][1]);
    CHECK(seg.at("vx").get<double>() == expected[k][2]);
    CHECK(seg.at("vy").get<double>() == 0);
    CHECK(seg.at("vyaw").get<double>() == 0);
    CHECK(seg.at("command_clamped") == false);
    CHECK(seg.at("measured_from").get<double>() == expected[k][3]);
    CHECK(seg.at("measured_s").get<double>() > 0);
    for (const char* key : {"mean_vx", "mean_vy", "mean_vyaw"}) CHECK(seg.at(key).is_number());
  }
  CHECK(j.at("command_clamped") == false);
  CHECK(j.at("command_clamps") == nlohmann::json::array());
}

TEST_CASE("capstep_sim: --leg-joints takes 12 names space- or comma-separated, no other count", "[sim]") {
  const std::string model = std::string("--model '") + CAPSTEP_SIM_MODEL_DIR + "/other_humanoid.xml' ";
  const Run spaced = run_sim(model + "--leg-joints " + joined(12, ' ') + " --duration 0.5 --json");
  const Run commas = run_sim(model + "--leg-joints " + joined(12, ',') + " --duration 0.5 --json");
  CAPTURE(spaced.err, commas.err);
  REQUIRE(spaced.status == 0);
  REQUIRE(commas.status == 0);
  CHECK(contains(spaced.out, "\"fell\":false"));
  CHECK(without_wall_time(spaced.out) == without_wall_time(commas.out));
  // A wrong count, comma-separated and followed by an option (which once was taken for a name).
  for (const std::string& names : {joined(11, ','), joined(11, ' '), joined(12, ',') + ",Extra"}) {
    const Run r = run_sim(model + "--leg-joints " + names + " --json");
    CAPTURE(names, r.err);
    CHECK(r.status == 2);
    CHECK(contains(r.err, "--leg-joints takes 12 joint names (space- or comma-separated), got " +
                              std::string(names.size() > joined(12, ',').size() ? "13" : "11")));
  }
}

TEST_CASE("capstep_sim: a command beyond the walker's limits is reported, not silently changed", "[sim]") {
  // darwin_class's V_y^max is 0.0612 m/s (derive_walker_params, D22: the wide exchange location
  // at 1.4 delta), and the command filter's max_lateral is the same bound (D6).
  const Run r = run_sim("--vy 0.08 --duration 0.5 --json");
  CAPTURE(r.out, r.err);
  REQUIRE(r.status == 0);
  CHECK(contains(r.err, "capstep_sim: command vy 0.08 m/s clamped to 0.061186 m/s (max_lateral)"));
  const nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK(j.at("command_clamped") == true);
  REQUIRE(j.at("command_clamps").size() == 1);
  const nlohmann::json& clamp = j.at("command_clamps")[0];
  CHECK(clamp.at("start") == 0.0);
  CHECK(clamp.at("component") == "vy");
  CHECK(clamp.at("commanded") == 0.08);
  CHECK(clamp.at("used").get<double>() == Approx(0.061186).epsilon(1e-5));
  CHECK(clamp.at("limit") == "max_lateral");
  const Run within = run_sim("--vy 0.06 --duration 0.5 --json");
  CHECK(within.status == 0);
  CHECK(nlohmann::json::parse(within.out).at("command_clamped") == false);
  CHECK_FALSE(contains(within.err, "clamped"));
}

TEST_CASE("metrics JSON carries the issue's keys, null time_to_fall unless fallen", "[sim]") {
  using capstep_sim::metrics_json;
  capstep_sim::Metrics m;
  m.mean_vx = 0.2;
  const nlohmann::ordered_json up = metrics_json(m, "open_loop");
  CHECK(up.at("fell") == false);
  CHECK(up.at("time_to_fall").is_null());
  CHECK(up.at("mean_vx").get<double>() == 0.2);
  for (const char* key : {"distance_x", "distance_y", "mean_vy", "mean_vyaw"}) CHECK(up.at(key).is_number());
  m.fell = true;
  m.time_to_fall = 3.5;
  CHECK(metrics_json(m, "x").at("time_to_fall").get<double>() == 3.5);
  m.mean_vy = std::nan("");
  CHECK(metrics_json(m, "x").dump().find("\"mean_vy\":null") != std::string::npos);  // never a bare nan
  // A source name with quotes and a backslash stays one JSON string.
  const std::string odd = "a \"quoted\" \\ name";
  CHECK(nlohmann::json::parse(metrics_json(m, odd).dump()).at("source") == odd);
}

TEST_CASE("capstep_sim: a scenario file reproduces the walk table's darwin_class 0.1 m/s row", "[sim]") {
  const std::string file = std::string(CAPSTEP_SIM_MODEL_DIR) + "/../scenarios/darwin_class_forward_0.1.json";
  const Run from_file = run_sim("--scenario '" + file + "' --json");
  const Run from_line = run_sim("--vx 0.1 --duration 30 --seed 0 --json");
  CAPTURE(from_file.err, from_line.err);
  REQUIRE(from_file.status == 0);
  REQUIRE(from_line.status == 0);
  const nlohmann::json a = nlohmann::json::parse(from_file.out), b = nlohmann::json::parse(from_line.out);
  CHECK(a.at("simulated_s") == b.at("simulated_s"));
  CHECK(a.at("fell") == false);
  const double mean_vx = a.at("segments").back().at("mean_vx").get<double>();
  CHECK(mean_vx == b.at("segments").back().at("mean_vx").get<double>());
  CHECK(std::fabs(mean_vx - 0.1) <= 0.015);  // the walk table's pass: within 15% of the command
  // An option on the command line overrides the file's value.
  const Run shorter = run_sim("--scenario '" + file + "' --duration 1 --json");
  REQUIRE(shorter.status == 0);
  CHECK(nlohmann::json::parse(shorter.out).at("simulated_s").get<double>() == Approx(1.0).margin(0.02));
}

TEST_CASE("capstep_sim: an invalid scenario file is refused with the file and the key", "[sim]") {
  struct Case {
    const char* json;
    const char* message;
  };
  const Case cases[] = {
      {R"({"duration": "x"})", "duration: must be a number, not string"},
      {R"({"duration": -1})", "duration: must be in ["},
      {R"({"duraton": 3})", "duraton: unknown key"},
      {R"({"duration": 3,)", "not JSON"},
      {R"({"leg_joints": ["a"]})", "leg_joints: takes 12 joint names, got 1"},
      {R"({"pushes": [{"time": 1, "fx": 3}]})", "pushes[0]: needs duration [s]"},
      {R"({"schedule": [{"start": 1}, {"start": 0.5, "vx": 0.1}]})",
       "schedule[1]: T is not after the previous entry's 1 s"},
      {R"({"seed": -3})", "seed: must be a whole number >= 0"},
      {R"({"noise": "on"})", "noise: must be true or false"},
  };
  const std::string path = "test_sim_cli_" + std::to_string(::getpid()) + ".json";
  for (const Case& c : cases) {
    std::ofstream(path) << c.json;
    const Run r = run_sim("--scenario " + path + " --json");
    CAPTURE(c.json, r.err);
    CHECK(r.status == 2);
    CHECK(contains(r.err, "capstep_sim: "));
    CHECK(contains(r.err, c.message));
    CHECK(r.out.empty());
  }
  std::remove(path.c_str());
}
