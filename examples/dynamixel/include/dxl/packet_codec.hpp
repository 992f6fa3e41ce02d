// Encodes a decoded Packet back to wire bytes (either protocol): decode and encode are inverse,
// so encode_packet(decode(bytes)) == bytes for every packet the decoders accept.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dxl/packet.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"

namespace capstep {
namespace dxl {

inline Encoded encode_packet(const Packet& p, std::uint8_t* out, std::size_t capacity) noexcept {
  if (p.param_count > max_packet_bytes) return {0, Status::invalid_parameter};
  if (p.protocol == Protocol::v2) {
    if (p.is_status) {
      const bool fast_reply = p.id == broadcast_id_p2;  // fast sync/bulk read replies are not stuffed
      return p2::encode_status(p.id, p.error, p.params, p.param_count, out, capacity, !fast_reply);
    }
    return p2::encode_instruction(p.id, p.instruction, p.params, p.param_count, out, capacity);
  }
  if (p.is_status) return p1::encode_status(p.id, p.error, p.params, p.param_count, out, capacity);
  return p1::encode_instruction(p.id, p.instruction, p.params, p.param_count, out, capacity);
}

}  // namespace dxl
}  // namespace capstep
