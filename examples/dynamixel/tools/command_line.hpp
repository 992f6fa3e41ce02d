// Command-line forms of Dynamixel packets, shared by capstep_dxl and the tests that check the
// e-manual vectors through it: `encode(protocol, {"sync-write","116","4","1:96",...}, bytes)`.
// Tool code (std::string, std::vector), not part of the allocation-free codec.
#pragma once

#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "dxl/packet.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"

namespace capstep {
namespace dxl {
namespace cli {

using Bytes = std::vector<std::uint8_t>;

inline bool parse_uint(const std::string& text, unsigned long max, unsigned long& out, int base = 10) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long v = std::strtoul(text.c_str(), &end, base);
  if (errno != 0 || *end != '\0' || v > max || text[0] == '-' || text[0] == '+') return false;
  out = v;
  return true;
}

inline bool parse_hex_byte(const std::string& text, std::uint8_t& out) {
  unsigned long v = 0;
  if (text.size() > 2 || !parse_uint(text, 0xFF, v, 16)) return false;
  out = static_cast<std::uint8_t>(v);
  return true;
}

inline std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : text) {
    if (c == sep) {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

/// All remaining arguments joined by spaces, split on whitespace.
inline std::vector<std::string> words(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (const std::string& a : args) {
    std::string cur;
    for (char c : a) {
      if (std::isspace(static_cast<unsigned char>(c))) {
        if (!cur.empty()) out.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (!cur.empty()) out.push_back(cur);
  }
  return out;
}

inline bool parse_hex_list(const std::vector<std::string>& tokens, std::size_t from, Bytes& out) {
  for (std::size_t i = from; i < tokens.size(); ++i) {
    std::uint8_t b = 0;
    if (!parse_hex_byte(tokens[i], b)) return false;
    out.push_back(b);
  }
  return true;
}

/// "ID:HEX HEX,ID:HEX ..." groups (the arguments after `from`, rejoined).
struct Group {
  unsigned long id = 0, address = 0;
  Bytes data;
};
inline bool parse_groups(const std::vector<std::string>& args, std::size_t from, bool with_address,
                         std::vector<Group>& groups) {
  std::string joined;
  for (std::size_t i = from; i < args.size(); ++i) joined += (i > from ? " " : "") + args[i];
  for (const std::string& part : split(joined, ',')) {
    const std::vector<std::string> tokens = words({part});
    if (tokens.empty()) return false;
    const std::vector<std::string> head = split(tokens[0], ':');
    if (head.size() != (with_address ? 3u : 2u)) return false;
    Group g;
    if (!parse_uint(head[0], 255, g.id)) return false;
    if (with_address && !parse_uint(head[1], 0xFFFF, g.address)) return false;
    std::vector<std::string> hex{head.back()};
    hex.insert(hex.end(), tokens.begin() + 1, tokens.end());
    if (!parse_hex_list(hex, 0, g.data) || g.data.empty()) return false;
    groups.push_back(g);
  }
  return true;
}

inline bool parse_ids(const std::string& text, Bytes& ids) {
  for (const std::string& p : split(text, ',')) {
    unsigned long id = 0;
    if (!parse_uint(p, 255, id)) return false;
    ids.push_back(static_cast<std::uint8_t>(id));
  }
  return !ids.empty();
}

inline bool parse_bulk_items(const std::vector<std::string>& args, std::size_t from,
                             std::vector<BulkReadItem>& items) {
  std::vector<std::string> tokens;
  for (std::size_t i = from; i < args.size(); ++i) {
    for (const std::string& t : split(args[i], ',')) {
      if (!t.empty()) tokens.push_back(t);
    }
  }
  for (const std::string& t : tokens) {
    const std::vector<std::string> f = split(t, ':');
    unsigned long id = 0, address = 0, length = 0;
    if (f.size() != 3 || !parse_uint(f[0], 255, id) || !parse_uint(f[1], 0xFFFF, address) ||
        !parse_uint(f[2], 0xFFFF, length)) {
      return false;
    }
    items.push_back({static_cast<std::uint8_t>(id), static_cast<std::uint16_t>(address),
                     static_cast<std::uint16_t>(length)});
  }
  return !items.empty();
}

/// Encodes one instruction from its command-line form. Returns a message on error.
inline const char* encode(Protocol protocol, const std::vector<std::string>& a, Bytes& out) {
  if (a.empty()) return "encode: missing instruction";
  const std::string& inst = a[0];
  const bool v2 = protocol == Protocol::v2;
  std::uint8_t buf[max_packet_bytes];
  Encoded e{0, Status::invalid_parameter};
  unsigned long id = 0, address = 0, length = 0;
  auto need = [&](std::size_t n) { return a.size() >= n; };
  auto id_at = [&](std::size_t i) { return need(i + 1) && parse_uint(a[i], 255, id); };
  const unsigned long max_address = v2 ? 0xFFFF : 0xFF;
  if (inst == "ping" && a.size() == 2 && id_at(1)) {
    e = v2 ? p2::encode_ping(static_cast<std::uint8_t>(id), buf, sizeof buf)
           : p1::encode_ping(static_cast<std::uint8_t>(id), buf, sizeof buf);
  } else if (inst == "read" && a.size() == 4 && id_at(1) && parse_uint(a[2], max_address, address) &&
             parse_uint(a[3], max_address, length)) {
    e = v2 ? p2::encode_read(static_cast<std::uint8_t>(id), static_cast<std::uint16_t>(address),
                             static_cast<std::uint16_t>(length), buf, sizeof buf)
           : p1::encode_read(static_cast<std::uint8_t>(id), static_cast<std::uint8_t>(address),
                             static_cast<std::uint8_t>(length), buf, sizeof buf);
  } else if ((inst == "write" || inst == "reg-write") && a.size() >= 4 && id_at(1) &&
             parse_uint(a[2], max_address, address)) {
    Bytes data;
    if (!parse_hex_list(a, 3, data)) return "encode: data bytes must be hex, one per argument";
    const auto i8 = static_cast<std::uint8_t>(id);
    if (inst == "write") {
      e = v2 ? p2::encode_write(i8, static_cast<std::uint16_t>(address), data.data(), data.size(), buf,
                                sizeof buf)
             : p1::encode_write(i8, static_cast<std::uint8_t>(address), data.data(), data.size(), buf,
                                sizeof buf);
    } else {
      Bytes params{static_cast<std::uint8_t>(address)};
      params.insert(params.end(), data.begin(), data.end());
      e = v2 ? p2::encode_reg_write(i8, static_cast<std::uint16_t>(address), data.data(), data.size(), buf,
                                    sizeof buf)
             : p1::encode_instruction(i8, instruction::reg_write, params.data(), params.size(), buf,
                                      sizeof buf);
    }
  } else if ((inst == "action" || inst == "reboot") && a.size() == 2 && id_at(1)) {
    const auto i8 = static_cast<std::uint8_t>(id);
    if (inst == "action") {
      e = v2 ? p2::encode_action(i8, buf, sizeof buf)
             : p1::encode_instruction(i8, instruction::action, nullptr, 0, buf, sizeof buf);
    } else if (v2) {
      e = p2::encode_reboot(i8, buf, sizeof buf);
    }
  } else if (inst == "clear" && v2 && (a.size() == 2 || a.size() == 3) && id_at(1)) {
    // Multi-turn clear unless told otherwise: it is what `clear ID` has always meant.
    p2::ClearKind kind = p2::ClearKind::multi_turn;
    if (a.size() == 3 && a[2] == "error")
      kind = p2::ClearKind::error;
    else if (a.size() == 3 && a[2] != "multi-turn")
      return "encode: clear ID [multi-turn|error]";
    e = p2::encode_clear(static_cast<std::uint8_t>(id), kind, buf, sizeof buf);
  } else if (inst == "factory-reset" && !v2 && a.size() == 2 && id_at(1)) {
    e = p1::encode_factory_reset(static_cast<std::uint8_t>(id), buf, sizeof buf);
  } else if (inst == "factory-reset" && v2 && (a.size() == 2 || a.size() == 3) && id_at(1)) {
    std::uint8_t mode = 0xFF;
    if (a.size() == 3 && !parse_hex_byte(a[2], mode)) return "encode: factory-reset MODE is hex (FF, 01, 02)";
    e = p2::encode_factory_reset(static_cast<std::uint8_t>(id), mode, buf, sizeof buf);
  } else if ((inst == "sync-read" || inst == "fast-sync-read") && v2 && a.size() == 4 &&
             parse_uint(a[1], 0xFFFF, address) && parse_uint(a[2], 0xFFFF, length)) {
    Bytes ids;
    if (!parse_ids(a[3], ids)) return "encode: IDs are decimal, comma-separated";
    e = inst == "sync-read"
            ? p2::encode_sync_read(static_cast<std::uint16_t>(address), static_cast<std::uint16_t>(length),
                                   ids.data(), ids.size(), buf, sizeof buf)
            : p2::encode_fast_sync_read(static_cast<std::uint16_t>(address),
                                        static_cast<std::uint16_t>(length), ids.data(), ids.size(), buf,
                                        sizeof buf);
  } else if (inst == "sync-write" && a.size() >= 4 && parse_uint(a[1], max_address, address) &&
             parse_uint(a[2], max_address, length)) {
    std::vector<Group> groups;
    if (!parse_groups(a, 3, false, groups)) return "encode: sync-write groups are ID:HEX...,ID:HEX...";
    Bytes ids, data;
    for (const Group& g : groups) {
      if (g.data.size() != length) return "encode: every sync-write group needs LEN data bytes";
      ids.push_back(static_cast<std::uint8_t>(g.id));
      data.insert(data.end(), g.data.begin(), g.data.end());
    }
    e = v2 ? p2::encode_sync_write(static_cast<std::uint16_t>(address), static_cast<std::uint16_t>(length),
                                   ids.data(), data.data(), ids.size(), buf, sizeof buf)
           : p1::encode_sync_write(static_cast<std::uint8_t>(address), static_cast<std::uint8_t>(length),
                                   ids.data(), data.data(), ids.size(), buf, sizeof buf);
  } else if ((inst == "bulk-read" || (inst == "fast-bulk-read" && v2)) && a.size() >= 2) {
    std::vector<BulkReadItem> items;
    if (!parse_bulk_items(a, 1, items)) return "encode: bulk-read items are ID:ADDR:LEN";
    e = !v2                   ? p1::encode_bulk_read(items.data(), items.size(), buf, sizeof buf)
        : inst == "bulk-read" ? p2::encode_bulk_read(items.data(), items.size(), buf, sizeof buf)
                              : p2::encode_fast_bulk_read(items.data(), items.size(), buf, sizeof buf);
  } else if (inst == "bulk-write" && v2 && a.size() >= 2) {
    std::vector<Group> groups;
    if (!parse_groups(a, 1, true, groups)) return "encode: bulk-write groups are ID:ADDR:HEX...,...";
    std::vector<BulkWriteItem> items;
    for (const Group& g : groups) {
      items.push_back({static_cast<std::uint8_t>(g.id), static_cast<std::uint16_t>(g.address),
                       static_cast<std::uint16_t>(g.data.size()), g.data.data()});
    }
    e = p2::encode_bulk_write(items.data(), items.size(), buf, sizeof buf);
  } else if (inst == "status" && a.size() >= 3 && id_at(1)) {
    std::uint8_t err = 0;
    Bytes data;
    if (!parse_hex_byte(a[2], err) || !parse_hex_list(a, 3, data)) return "encode: status ID ERR HEX...";
    e = v2 ? p2::encode_status(static_cast<std::uint8_t>(id), err, data.data(), data.size(), buf, sizeof buf)
           : p1::encode_status(static_cast<std::uint8_t>(id), err, data.data(), data.size(), buf, sizeof buf);
  } else {
    return "encode: unknown instruction or wrong arguments (see capstep_dxl --help)";
  }
  if (e.status != Status::ok) return "encode: invalid ID, length or data for this instruction";
  out.assign(buf, buf + e.size);
  return nullptr;
}

inline std::string hex(const std::uint8_t* bytes, std::size_t n) {
  std::string s;
  char b[4];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%s%02X", i ? " " : "", bytes[i]);
    s += b;
  }
  return s;
}

}  // namespace cli
}  // namespace dxl
}  // namespace capstep
