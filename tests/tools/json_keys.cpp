// capstep_json_keys: checks an example tool's JSON output (ctest, label `json`): reads stdin, parses
// its last non-empty line with nlohmann/json and checks every POINTER:TYPE argument, a JSON pointer
// (RFC 6901, e.g. /segments/0/mean_vx) and the types it may have, joined by '|' (boolean, number,
// integer, string, array, object, null). Exit 0 when all hold; else each failure on stderr, exit 1.
#include <nlohmann/json.hpp>

#include <iostream>
#include <sstream>
#include <string>

namespace {

bool has_type(const nlohmann::json& v, const std::string& type) {
  if (type == "boolean") return v.is_boolean();
  if (type == "number") return v.is_number();
  if (type == "integer") return v.is_number_integer();
  if (type == "string") return v.is_string();
  if (type == "array") return v.is_array();
  if (type == "object") return v.is_object();
  if (type == "null") return v.is_null();
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  std::string line, last;
  while (std::getline(std::cin, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(last);
  } catch (const nlohmann::json::parse_error& e) {
    std::cerr << "capstep_json_keys: not JSON (" << e.what() << "): " << last << '\n';
    return 1;
  }
  int failures = 0;
  for (int k = 1; k < argc; ++k) {
    const std::string spec = argv[k];
    const std::size_t colon = spec.rfind(':');
    const std::string pointer = spec.substr(0, colon),
                      types = colon == std::string::npos ? "" : spec.substr(colon + 1);
    bool ok = false;
    try {
      const nlohmann::json& v = j.at(nlohmann::json::json_pointer(pointer));
      std::istringstream alternatives(types);
      for (std::string t; std::getline(alternatives, t, '|');) ok = ok || has_type(v, t);
      if (!ok)
        std::cerr << "capstep_json_keys: " << pointer << " is " << v.type_name() << ", not " << types << '\n';
    } catch (const nlohmann::json::exception& e) {
      std::cerr << "capstep_json_keys: " << pointer << ": " << e.what() << '\n';
    }
    failures += ok ? 0 : 1;
  }
  std::cout << "capstep_json_keys: " << argc - 1 - failures << " of " << argc - 1
            << " keys present with their types\n";
  return failures == 0 && argc > 1 ? 0 : 1;
}
