// Control tables of the servos the reference robots use, and their unit conversions.
//
// XM430-W350 (ROBOTIS OP3) and MX-28 with Protocol 2.0 firmware share the addresses below;
// MX-28 with Protocol 1.0 firmware (DARwIn-OP) has its own, with 1- and 2-byte items.
// Positions: 4096 ticks per revolution, 2048 is the centre (joint angle 0).
// Velocity: 0.229 rpm per unit (2.0 firmware, signed 32-bit); 1.0 firmware: 0.114 rpm per unit,
// 0..1023 one way, 1024..2047 the other (bit 10 is the direction, CW negative).
// Current: XM430 2.69 mA per unit (signed 16-bit). MX-28 reports load instead: 0.1 % of the
// maximum torque per unit (2.0: signed 16-bit; 1.0: bit 10 is the direction, like velocity).
#pragma once

#include <cstdint>

#include "dxl/packet.hpp"

namespace capstep {
namespace dxl {

/// One control-table item: address and size in bytes (size 0: the model lacks it).
struct Item {
  std::uint16_t address;
  std::uint8_t size;
};

enum class Model : std::uint8_t { xm430_w350, mx28_p2, mx28_p1 };

/// What the driver and the simulator need of a control table.
struct ControlTable {
  Model model;
  Protocol protocol;
  std::uint16_t model_number;
  Item model_number_item;
  Item return_delay_time;  ///< 2 us per unit
  Item operating_mode;
  Item torque_enable;
  Item status_return_level;
  Item hardware_error_status;
  Item bus_watchdog;  ///< 20 ms per unit
  Item position_d_gain;
  Item position_i_gain;
  Item position_p_gain;
  Item goal_velocity;  ///< MX-28 1.0: moving speed
  Item profile_acceleration;
  Item profile_velocity;
  Item goal_position;
  Item present_current;  ///< MX-28: present load
  Item present_velocity;
  Item present_position;
  Item present_voltage;
  Item present_temperature;
  bool reports_load;  ///< present_current holds a load (0.1 %), not a current
};

inline constexpr ControlTable xm430_w350_table{
    Model::xm430_w350, Protocol::v2, 1020,     {0, 2},   {9, 1},   {11, 1},  {64, 1},  {68, 1},
    {70, 1},           {98, 1},      {80, 2},  {82, 2},  {84, 2},  {104, 4}, {108, 4}, {112, 4},
    {116, 4},          {126, 2},     {128, 4}, {132, 4}, {144, 2}, {146, 1}, false};

inline constexpr ControlTable mx28_p2_table{
    Model::mx28_p2, Protocol::v2, 30,       {0, 2},   {9, 1},   {11, 1},  {64, 1},  {68, 1},
    {70, 1},        {98, 1},      {80, 2},  {82, 2},  {84, 2},  {104, 4}, {108, 4}, {112, 4},
    {116, 4},       {126, 2},     {128, 4}, {132, 4}, {144, 2}, {146, 1}, true};

inline constexpr ControlTable mx28_p1_table{Model::mx28_p1, Protocol::v1, 29,      {0, 2},  {5, 1},  {0, 0},
                                            {24, 1},        {16, 1},      {0, 0},  {0, 0},  {26, 1}, {27, 1},
                                            {28, 1},        {32, 2},      {0, 0},  {0, 0},  {30, 2}, {40, 2},
                                            {38, 2},        {36, 2},      {42, 1}, {43, 1}, true};

constexpr const ControlTable& control_table(Model model) noexcept {
  return model == Model::xm430_w350 ? xm430_w350_table
         : model == Model::mx28_p2  ? mx28_p2_table
                                    : mx28_p1_table;
}

/// Unit conversions; `Scalar` is float or double.
template <typename Scalar>
struct Units {
  static constexpr Scalar pi = Scalar(3.14159265358979323846);
  static constexpr Scalar ticks_per_revolution = Scalar(4096);
  static constexpr std::int32_t centre_ticks = 2048;
  static constexpr Scalar rad_per_tick = Scalar(2) * pi / ticks_per_revolution;

  /// Joint angle [rad] (0 at the centre tick) from a position register.
  static constexpr Scalar ticks_to_rad(std::int32_t ticks) noexcept {
    return static_cast<Scalar>(ticks - centre_ticks) * rad_per_tick;
  }
  /// Position register for a joint angle [rad], rounded to the nearest tick.
  static std::int32_t rad_to_ticks(Scalar angle_rad) noexcept {
    const Scalar t = angle_rad / rad_per_tick;
    if (!(t == t)) return centre_ticks;  // NaN: the centre, never garbage
    const Scalar limit = Scalar(1 << 30);
    const Scalar clamped = t > limit ? limit : (t < -limit ? -limit : t);
    const auto rounded = static_cast<std::int32_t>(clamped + (clamped >= 0 ? Scalar(0.5) : Scalar(-0.5)));
    return rounded + centre_ticks;
  }

  /// rpm per velocity unit: 0.229 (2.0 firmware), 0.114 (MX-28 1.0).
  static constexpr Scalar rpm_per_unit(Model model) noexcept {
    return model == Model::mx28_p1 ? Scalar(0.114) : Scalar(0.229);
  }
  static constexpr Scalar rad_s_per_unit(Model model) noexcept {
    return rpm_per_unit(model) * Scalar(2) * pi / Scalar(60);
  }

  /// Signed velocity units from a raw present-velocity register of the given model.
  static constexpr std::int32_t velocity_units(Model model, std::uint32_t raw) noexcept {
    if (model == Model::mx28_p1) return sign_magnitude_1023(raw);
    return static_cast<std::int32_t>(raw);
  }
  /// Present velocity [rad/s] from the raw register.
  static constexpr Scalar velocity_to_rad_s(Model model, std::uint32_t raw) noexcept {
    return static_cast<Scalar>(velocity_units(model, raw)) * rad_s_per_unit(model);
  }
  /// Velocity register for a velocity [rad/s] (2.0: signed units; 1.0: speed 0..1023, no sign).
  static std::uint32_t rad_s_to_velocity(Model model, Scalar rad_s) noexcept {
    const Scalar u = rad_s / rad_s_per_unit(model);
    if (!(u == u)) return 0;
    if (model == Model::mx28_p1) {
      const Scalar m = u < 0 ? -u : u;
      return m > Scalar(1023) ? 1023u : static_cast<std::uint32_t>(m + Scalar(0.5));
    }
    const Scalar limit = Scalar(1 << 30);
    const Scalar c = u > limit ? limit : (u < -limit ? -limit : u);
    return static_cast<std::uint32_t>(static_cast<std::int32_t>(c + (c >= 0 ? Scalar(0.5) : Scalar(-0.5))));
  }

  /// XM430 present current [A] from the raw 16-bit register (2.69 mA per unit).
  static constexpr Scalar current_to_ampere(std::uint32_t raw16) noexcept {
    return static_cast<Scalar>(static_cast<std::int16_t>(raw16 & 0xFFFFu)) * Scalar(0.00269);
  }
  /// MX-28 load as a fraction of the maximum torque (-1..1) from the raw register.
  static constexpr Scalar load_to_fraction(Model model, std::uint32_t raw) noexcept {
    const std::int32_t units =
        model == Model::mx28_p1 ? sign_magnitude_1023(raw) : static_cast<std::int16_t>(raw & 0xFFFFu);
    return static_cast<Scalar>(units) * Scalar(0.001);
  }

 private:
  /// 1.0 firmware: bits 0-9 magnitude, bit 10 set = CW = negative.
  static constexpr std::int32_t sign_magnitude_1023(std::uint32_t raw) noexcept {
    const auto magnitude = static_cast<std::int32_t>(raw & 0x3FFu);
    return (raw & 0x400u) ? -magnitude : magnitude;
  }
};

using Unitsf = Units<float>;
using Unitsd = Units<double>;

}  // namespace dxl
}  // namespace capstep
