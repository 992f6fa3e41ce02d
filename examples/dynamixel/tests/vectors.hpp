// Reads tests/vectors.txt (the e-manual example packets) for the codec and tool tests.
#pragma once

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "dxl/packet.hpp"

namespace capstep_dxl_test {

struct Vector {
  capstep::dxl::Protocol protocol;
  std::vector<std::string> args;  ///< capstep_dxl encode arguments
  std::vector<std::uint8_t> bytes;
  std::string line;
};

inline std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

inline std::vector<Vector> load_vectors(const char* path) {
  std::vector<Vector> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, '|')) fields.push_back(trim(f));
    if (fields.size() != 3) continue;
    Vector v;
    v.line = line;
    v.protocol = fields[0] == "1" ? capstep::dxl::Protocol::v1 : capstep::dxl::Protocol::v2;
    std::stringstream a(fields[1]);
    for (std::string w; a >> w;) v.args.push_back(w);
    std::stringstream b(fields[2]);
    for (std::string w; b >> w;) v.bytes.push_back(static_cast<std::uint8_t>(std::stoul(w, nullptr, 16)));
    out.push_back(v);
  }
  return out;
}

}  // namespace capstep_dxl_test
