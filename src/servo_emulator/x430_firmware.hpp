#pragma once
// The emulated firmware's rules per control-table item (the item list itself is the dynamixel
// module's): each writable item's fixed value range and the factory default on each model.

#include <cstdint>

#include "armlab/dynamixel/control_table.hpp"

namespace armlab::sim::firmware {

struct ItemRule {
  std::uint16_t address = 0;
  std::int64_t min = 0;
  std::int64_t max = 0;
  std::int64_t xm_default = 0;
  std::int64_t xl_default = 0;
};

// The rule for the item at `address`; every item of dynamixel::control_table() has one.
const ItemRule& rule(std::uint16_t address);
std::int64_t factory_default(std::uint16_t address, dynamixel::Model model);

// Indirect Data n at `data_address`: n - 1 (0..55), or -1 when the address is not Indirect Data.
int indirect_index(std::uint16_t data_address);
// Lowest address an Indirect Address may hold: the RAM area (64..661); EEPROM items are not
// reachable indirectly (*: my reading of the e-Manual's range).
inline constexpr std::int64_t kIndirectTargetMin = 64;

// The item covering `address` on `model` (which may be inside a multi-byte item), or nullptr.
const dynamixel::ControlItem* item_covering(std::uint16_t address, dynamixel::Model model);

}  // namespace armlab::sim::firmware
