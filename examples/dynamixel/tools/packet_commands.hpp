// `capstep_dxl encode`'s instructions as CLI11 subcommands (one per instruction, typed and
// range-checked positionals), shared by capstep_dxl and the tests that check the e-manual vectors
// through it: `encode(protocol, {"sync-write","116","4","1:96",...}, bytes)`. Tool code
// (std::string, std::vector, exceptions), not part of the allocation-free codec.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "dxl/packet.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"

namespace capstep {
namespace dxl {
namespace cli {

using Bytes = std::vector<std::uint8_t>;

/// One hex byte ("0".."FF"), no sign, no 0x.
inline bool parse_hex_byte(const std::string& text, std::uint8_t& out) {
  if (text.empty() || text.size() > 2) return false;
  unsigned v = 0;
  for (char c : text) {
    const int d = c >= '0' && c <= '9'   ? c - '0'
                  : c >= 'a' && c <= 'f' ? c - 'a' + 10
                  : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                         : -1;
    if (d < 0) return false;
    v = v * 16 + static_cast<unsigned>(d);
  }
  out = static_cast<std::uint8_t>(v);
  return true;
}

/// A decimal number in [0, max], digits only.
inline bool parse_decimal(const std::string& text, unsigned long max, unsigned long& out) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || text.size() > 9)
    return false;
  out = std::stoul(text);
  return out <= max;
}

/// Hex bytes, one per token, each token possibly holding several separated by spaces.
inline bool parse_hex_list(const std::vector<std::string>& tokens, Bytes& out) {
  for (const std::string& t : tokens) {
    for (const std::string& word : CLI::detail::split_up(t)) {
      std::uint8_t b = 0;
      if (!parse_hex_byte(word, b)) return false;
      out.push_back(b);
    }
  }
  return true;
}

/// "ID:HEX HEX,ID:HEX ..." groups (with_address: "ID:ADDR:HEX ...").
struct Group {
  unsigned long id = 0, address = 0;
  Bytes data;
};
inline bool parse_groups(const std::vector<std::string>& args, bool with_address,
                         std::vector<Group>& groups) {
  const std::string joined = CLI::detail::join(args, " ");
  for (const std::string& part : CLI::detail::split(joined, ',')) {
    std::vector<std::string> tokens = CLI::detail::split_up(part);
    if (tokens.empty()) return false;
    const std::vector<std::string> head = CLI::detail::split(tokens[0], ':');
    if (head.size() != (with_address ? 3u : 2u)) return false;
    Group g;
    if (!parse_decimal(head[0], 255, g.id)) return false;
    if (with_address && !parse_decimal(head[1], 0xFFFF, g.address)) return false;
    tokens[0] = head.back();
    if (!parse_hex_list(tokens, g.data) || g.data.empty()) return false;
    groups.push_back(g);
  }
  return !groups.empty();
}

/// The packet encoded by the subcommand that parsed, through `set`.
class EncodeCommands {
 public:
  /// Adds every instruction as a subcommand of `encode`; `protocol` is read when the packet is
  /// made (a 2.0-only instruction under 1.0 is an error then).
  EncodeCommands(CLI::App& encode, const Protocol& protocol) : protocol_(&protocol) {
    encode.require_subcommand(1);
    auto id = [this](CLI::App* c) {
      c->add_option("ID", id_, "servo ID")->required()->check(CLI::Range(0, 255));
    };
    auto address = [this](CLI::App* c) {
      c->add_option("ADDR", address_, "control-table address (1.0: at most 255)")
          ->required()
          ->check(CLI::Range(0UL, 0xFFFFUL));
    };
    auto length = [this](CLI::App* c) {
      c->add_option("LEN", length_, "bytes (1.0: at most 255)")->required()->check(CLI::Range(0UL, 0xFFFFUL));
    };
    auto rest = [this](CLI::App* c, const char* name, const char* help) {
      c->add_option(name, rest_, help)->required();
    };
    CLI::App* c = add(encode, "ping", "ping ID");
    id(c);
    c = add(encode, "read", "read ID ADDR LEN");
    id(c), address(c), length(c);
    for (const char* name : {"write", "reg-write"}) {
      c = add(encode, name, std::string(name) + " ID ADDR HEX... (data bytes hex, one per argument)");
      id(c), address(c), rest(c, "HEX", "data bytes");
    }
    c = add(encode, "action", "action ID");
    id(c);
    c = add(encode, "reboot", "reboot ID (2.0)");
    id(c);
    c = add(encode, "clear", "clear ID [multi-turn|error] (2.0; multi-turn unless told otherwise)");
    id(c);
    c->add_option("KIND", text_, "what to clear")->check(CLI::IsMember({"multi-turn", "error"}));
    c = add(encode, "factory-reset", "factory-reset ID [MODE] (MODE hex: FF, 01, 02; 1.0 has no MODE)");
    id(c);
    c->add_option("MODE", text_, "what to reset (hex)");
    for (const char* name : {"sync-read", "fast-sync-read"}) {
      c = add(encode, name, std::string(name) + " ADDR LEN ID,ID,... (2.0)");
      address(c), length(c);
      c->add_option("IDS", ids_, "servo IDs, comma-separated")
          ->required()
          ->delimiter(',')
          ->check(CLI::Range(0, 255));
    }
    c = add(encode, "sync-write", "sync-write ADDR LEN ID:HEX...,ID:HEX...");
    address(c), length(c), rest(c, "GROUPS", "ID:HEX... groups, comma-separated");
    for (const char* name : {"bulk-read", "fast-bulk-read"}) {
      c = add(encode, name, std::string(name) + " ID:ADDR:LEN..." + (name[0] == 'f' ? " (2.0)" : ""));
      rest(c, "ITEMS", "ID:ADDR:LEN items, space- or comma-separated");
    }
    c = add(encode, "bulk-write", "bulk-write ID:ADDR:HEX...,... (2.0)");
    rest(c, "GROUPS", "ID:ADDR:HEX... groups, comma-separated");
    c = add(encode, "status", "status ID ERR HEX... (a servo's reply)");
    id(c);
    c->add_option("ERR", text_, "the error byte (hex)")->required();
    c->add_option("HEX", rest_, "data bytes");
  }

  /// The packet of the instruction that parsed; throws CLI::ValidationError on bad data.
  Bytes packet() const {
    std::uint8_t buf[max_packet_bytes];
    const Encoded e = encode_into(buf);
    if (e.status != Status::ok)
      throw CLI::ValidationError("encode: invalid ID, length or data for this instruction");
    return Bytes(buf, buf + e.size);
  }

 private:
  CLI::App* add(CLI::App& encode, const std::string& name, const std::string& help) {
    CLI::App* c = encode.add_subcommand(name, help);
    c->callback([this, name] { selected_ = name; });
    return c;
  }

  [[noreturn]] static void reject(const std::string& message) {
    throw CLI::ValidationError("encode: " + message);
  }

  Encoded encode_into(std::uint8_t* buf) const {
    const std::size_t cap = max_packet_bytes;
    const std::string& inst = selected_;
    const bool v2 = *protocol_ == Protocol::v2;
    if (!v2) {
      for (const char* only_v2 :
           {"reboot", "clear", "sync-read", "fast-sync-read", "fast-bulk-read", "bulk-write"})
        if (inst == only_v2) reject(inst + " is a Protocol 2.0 instruction");
      if (inst == "factory-reset" && !text_.empty()) reject("Protocol 1.0's factory-reset has no MODE");
      if (address_ > 0xFF || length_ > 0xFF) reject("Protocol 1.0 addresses and lengths are at most 255");
    }
    const auto i8 = static_cast<std::uint8_t>(id_);
    const auto a16 = static_cast<std::uint16_t>(address_), l16 = static_cast<std::uint16_t>(length_);
    const auto a8 = static_cast<std::uint8_t>(address_), l8 = static_cast<std::uint8_t>(length_);
    Bytes data;
    if (inst == "ping") return v2 ? p2::encode_ping(i8, buf, cap) : p1::encode_ping(i8, buf, cap);
    if (inst == "read")
      return v2 ? p2::encode_read(i8, a16, l16, buf, cap) : p1::encode_read(i8, a8, l8, buf, cap);
    if (inst == "write" || inst == "reg-write") {
      if (!parse_hex_list(rest_, data)) reject("data bytes must be hex, one per argument");
      if (inst == "write")
        return v2 ? p2::encode_write(i8, a16, data.data(), data.size(), buf, cap)
                  : p1::encode_write(i8, a8, data.data(), data.size(), buf, cap);
      if (v2) return p2::encode_reg_write(i8, a16, data.data(), data.size(), buf, cap);
      data.insert(data.begin(), a8);
      return p1::encode_instruction(i8, instruction::reg_write, data.data(), data.size(), buf, cap);
    }
    if (inst == "action")
      return v2 ? p2::encode_action(i8, buf, cap)
                : p1::encode_instruction(i8, instruction::action, nullptr, 0, buf, cap);
    if (inst == "reboot") return p2::encode_reboot(i8, buf, cap);
    if (inst == "clear")
      return p2::encode_clear(i8, text_ == "error" ? p2::ClearKind::error : p2::ClearKind::multi_turn, buf,
                              cap);
    if (inst == "factory-reset") {
      if (!v2) return p1::encode_factory_reset(i8, buf, cap);
      std::uint8_t mode = 0xFF;
      if (!text_.empty() && !parse_hex_byte(text_, mode)) reject("factory-reset MODE is hex (FF, 01, 02)");
      return p2::encode_factory_reset(i8, mode, buf, cap);
    }
    if (inst == "sync-read" || inst == "fast-sync-read") {
      const Bytes ids(ids_.begin(), ids_.end());
      return inst == "sync-read" ? p2::encode_sync_read(a16, l16, ids.data(), ids.size(), buf, cap)
                                 : p2::encode_fast_sync_read(a16, l16, ids.data(), ids.size(), buf, cap);
    }
    if (inst == "sync-write") {
      std::vector<Group> groups;
      if (!parse_groups(rest_, false, groups)) reject("sync-write groups are ID:HEX...,ID:HEX...");
      Bytes ids;
      for (const Group& g : groups) {
        if (g.data.size() != length_) reject("every sync-write group needs LEN data bytes");
        ids.push_back(static_cast<std::uint8_t>(g.id));
        data.insert(data.end(), g.data.begin(), g.data.end());
      }
      return v2 ? p2::encode_sync_write(a16, l16, ids.data(), data.data(), ids.size(), buf, cap)
                : p1::encode_sync_write(a8, l8, ids.data(), data.data(), ids.size(), buf, cap);
    }
    if (inst == "bulk-read" || inst == "fast-bulk-read") {
      std::vector<BulkReadItem> items;
      for (const std::string& arg : rest_) {
        for (const std::string& t : CLI::detail::split(arg, ',')) {
          if (t.empty()) continue;
          const std::vector<std::string> f = CLI::detail::split(t, ':');
          unsigned long id = 0, address = 0, length = 0;
          if (f.size() != 3 || !parse_decimal(f[0], 255, id) || !parse_decimal(f[1], 0xFFFF, address) ||
              !parse_decimal(f[2], 0xFFFF, length))
            reject("bulk-read items are ID:ADDR:LEN");
          items.push_back({static_cast<std::uint8_t>(id), static_cast<std::uint16_t>(address),
                           static_cast<std::uint16_t>(length)});
        }
      }
      if (items.empty()) reject("bulk-read items are ID:ADDR:LEN");
      return !v2                   ? p1::encode_bulk_read(items.data(), items.size(), buf, cap)
             : inst == "bulk-read" ? p2::encode_bulk_read(items.data(), items.size(), buf, cap)
                                   : p2::encode_fast_bulk_read(items.data(), items.size(), buf, cap);
    }
    if (inst == "bulk-write") {
      std::vector<Group> groups;
      if (!parse_groups(rest_, true, groups)) reject("bulk-write groups are ID:ADDR:HEX...,...");
      std::vector<BulkWriteItem> items;
      for (const Group& g : groups)
        items.push_back({static_cast<std::uint8_t>(g.id), static_cast<std::uint16_t>(g.address),
                         static_cast<std::uint16_t>(g.data.size()), g.data.data()});
      return p2::encode_bulk_write(items.data(), items.size(), buf, cap);
    }
    // status
    std::uint8_t err = 0;
    if (!parse_hex_byte(text_, err) || !parse_hex_list(rest_, data)) reject("status ID ERR HEX...");
    return v2 ? p2::encode_status(i8, err, data.data(), data.size(), buf, cap)
              : p1::encode_status(i8, err, data.data(), data.size(), buf, cap);
  }

  const Protocol* protocol_;
  std::string selected_;
  unsigned id_ = 0;
  unsigned long address_ = 0, length_ = 0;
  std::string text_;
  std::vector<unsigned> ids_;
  std::vector<std::string> rest_;
};

/// Encodes one instruction from its command-line form (`capstep_dxl encode`'s arguments).
/// Returns nullptr, or the error message (valid until the next call).
inline const char* encode(Protocol protocol, const std::vector<std::string>& args, Bytes& out) {
  static std::string message;
  CLI::App encode_app("encode", "encode");
  EncodeCommands commands(encode_app, protocol);
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());
    encode_app.parse(reversed);
    out = commands.packet();
    return nullptr;
  } catch (const CLI::Error& e) {
    message = e.what();
    return message.c_str();
  }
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
