#include "armlab/dynamixel/control_table.hpp"

#include <algorithm>
#include <cctype>
#include <utility>

#include "armlab/dynamixel/protocol.hpp"

namespace armlab::dynamixel {
namespace {

// One-letter column tags keep each row of the table below on one line, as in the e-Manual.
// NOLINTBEGIN(readability-identifier-naming)
constexpr Area E = Area::kEeprom;
constexpr Area R = Area::kRam;
constexpr Access RW = Access::kReadWrite;
constexpr Access RO = Access::kReadOnly;
constexpr bool S = true;   // signed
constexpr bool U = false;  // unsigned
// NOLINTEND(readability-identifier-naming)

// From the X430 control tables (facts/dynamixel.md and the e-Manual's XM430-W350 / XL430-W250
// pages), up to Backup Ready; the indirect items follow (kIndirect* below).
constexpr ControlItem kDirectItems[] = {
    {0, 2, E, RO, U, kAllX430, "Model Number", ""},
    {2, 4, E, RO, U, kAllX430, "Model Information", ""},
    {6, 1, E, RO, U, kAllX430, "Firmware Version", ""},
    {7, 1, E, RW, U, kAllX430, "ID", ""},
    {8, 1, E, RW, U, kAllX430, "Baud Rate", "register code"},
    {9, 1, E, RW, U, kAllX430, "Return Delay Time", "2 us"},
    {10, 1, E, RW, U, kAllX430, "Drive Mode", "bits"},
    {11, 1, E, RW, U, kAllX430, "Operating Mode", "mode"},
    {12, 1, E, RW, U, kAllX430, "Secondary ID", ""},
    {13, 1, E, RW, U, kAllX430, "Protocol Type", ""},
    {20, 4, E, RW, S, kAllX430, "Homing Offset", "counts"},
    {24, 4, E, RW, U, kAllX430, "Moving Threshold", "0.229 rpm"},
    {31, 1, E, RW, U, kAllX430, "Temperature Limit", "deg C"},
    {32, 2, E, RW, U, kAllX430, "Max Voltage Limit", "0.1 V"},
    {34, 2, E, RW, U, kAllX430, "Min Voltage Limit", "0.1 V"},
    {36, 2, E, RW, U, kAllX430, "PWM Limit", "1/885"},
    {38, 2, E, RW, U, kXm430, "Current Limit", "2.69 mA"},
    {44, 4, E, RW, U, kAllX430, "Velocity Limit", "0.229 rpm"},
    {48, 4, E, RW, U, kAllX430, "Max Position Limit", "counts"},
    {52, 4, E, RW, U, kAllX430, "Min Position Limit", "counts"},
    {63, 1, E, RW, U, kAllX430, "Shutdown", "bits"},
    {64, 1, R, RW, U, kAllX430, "Torque Enable", ""},
    {65, 1, R, RW, U, kAllX430, "LED", ""},
    {68, 1, R, RW, U, kAllX430, "Status Return Level", ""},
    {69, 1, R, RO, U, kAllX430, "Registered Instruction", ""},
    {70, 1, R, RO, U, kAllX430, "Hardware Error Status", "bits"},
    {76, 2, R, RW, U, kAllX430, "Velocity I Gain", ""},
    {78, 2, R, RW, U, kAllX430, "Velocity P Gain", ""},
    {80, 2, R, RW, U, kAllX430, "Position D Gain", ""},
    {82, 2, R, RW, U, kAllX430, "Position I Gain", ""},
    {84, 2, R, RW, U, kAllX430, "Position P Gain", ""},
    {88, 2, R, RW, U, kAllX430, "Feedforward 2nd Gain", ""},
    {90, 2, R, RW, U, kAllX430, "Feedforward 1st Gain", ""},
    {98, 1, R, RW, S, kAllX430, "Bus Watchdog", "20 ms"},
    {100, 2, R, RW, S, kAllX430, "Goal PWM", "1/885"},
    {102, 2, R, RW, S, kXm430, "Goal Current", "2.69 mA"},
    {104, 4, R, RW, S, kAllX430, "Goal Velocity", "0.229 rpm"},
    {108, 4, R, RW, U, kAllX430, "Profile Acceleration", "214.577 rev/min^2 or ms"},
    {112, 4, R, RW, U, kAllX430, "Profile Velocity", "0.229 rpm or ms"},
    {116, 4, R, RW, S, kAllX430, "Goal Position", "counts"},
    {120, 2, R, RO, U, kAllX430, "Realtime Tick", "ms"},
    {122, 1, R, RO, U, kAllX430, "Moving", ""},
    {123, 1, R, RO, U, kAllX430, "Moving Status", "bits"},
    {124, 2, R, RO, S, kAllX430, "Present PWM", "1/885"},
    {126, 2, R, RO, S, kXm430, "Present Current", "2.69 mA"},
    {126, 2, R, RO, S, kXl430, "Present Load", "0.1 %"},
    {128, 4, R, RO, S, kAllX430, "Present Velocity", "0.229 rpm"},
    {132, 4, R, RO, S, kAllX430, "Present Position", "counts"},
    {136, 4, R, RO, S, kAllX430, "Velocity Trajectory", "0.229 rpm"},
    {140, 4, R, RO, S, kAllX430, "Position Trajectory", "counts"},
    {144, 2, R, RO, U, kAllX430, "Present Input Voltage", "0.1 V"},
    {146, 1, R, RO, U, kAllX430, "Present Temperature", "deg C"},
    {147, 1, R, RO, U, kAllX430, "Backup Ready", ""},
};

// "Indirect Address 1" .. "Indirect Address 56", "Indirect Data 1" .. "Indirect Data 56".
struct ItemName {
  std::array<char, 24> text{};
  std::size_t size = 0;
};
constexpr ItemName indexed_name(std::string_view stem, std::size_t n) {
  ItemName out;
  for (char c : stem) out.text[out.size++] = c;
  if (n >= 10) out.text[out.size++] = static_cast<char>('0' + n / 10);
  out.text[out.size++] = static_cast<char>('0' + n % 10);
  return out;
}
template <std::size_t... I>
constexpr std::array<ItemName, sizeof...(I)> indexed_names(std::string_view stem,
                                                           std::index_sequence<I...>) {
  return {indexed_name(stem, I + 1)...};
}
constexpr auto kIndirectAddressNames =
    indexed_names("Indirect Address ", std::make_index_sequence<reg::kIndirectCount>{});
constexpr auto kIndirectDataNames =
    indexed_names("Indirect Data ", std::make_index_sequence<reg::kIndirectCount>{});

constexpr std::size_t kItemCount = std::size(kDirectItems) + 2 * reg::kIndirectCount;

// Address order: the direct items, Indirect Address 1-28, Indirect Data 1-28, Address 29-56, Data
// 29-56.
constexpr std::array<ControlItem, kItemCount> all_items() {
  std::array<ControlItem, kItemCount> out{};
  std::size_t k = 0;
  for (const ControlItem& item : kDirectItems) out[k++] = item;
  const auto add_block = [&](std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i) {
      const ItemName& name = kIndirectAddressNames[i];
      out[k++] = {reg::indirect_address(i),
                  2,
                  R,
                  RW,
                  U,
                  kAllX430,
                  std::string_view(name.text.data(), name.size),
                  "address"};
    }
    for (std::size_t i = first; i < last; ++i) {
      const ItemName& name = kIndirectDataNames[i];
      out[k++] = {reg::indirect_data(i),
                  1,
                  R,
                  RW,
                  U,
                  kAllX430,
                  std::string_view(name.text.data(), name.size),
                  ""};
    }
  };
  add_block(0, reg::kIndirectCount / 2);
  add_block(reg::kIndirectCount / 2, reg::kIndirectCount);
  return out;
}
constexpr std::array<ControlItem, kItemCount> kItems = all_items();

constexpr bool table_is_consistent() {
  for (const auto& item : kItems) {
    if (item.size != 1 && item.size != 2 && item.size != 4) return false;
    if ((item.address < reg::kEepromEnd) != (item.area == Area::kEeprom)) return false;
  }
  for (std::size_t i = 1; i < std::size(kItems); ++i) {
    if (kItems[i].address < kItems[i - 1].address) return false;
  }
  return true;
}
static_assert(table_is_consistent());

char fold(char c) {
  if (c == '_' || c == '-') return ' ';
  return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
}

bool same_name(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (fold(a[i]) != fold(b[i])) return false;
  }
  return true;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Two rows on the stack: names are short.
  constexpr std::size_t kMax = 64;
  a = a.substr(0, kMax - 1);
  b = b.substr(0, kMax - 1);
  std::array<std::size_t, kMax> prev{};
  std::array<std::size_t, kMax> cur{};
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (fold(a[i - 1]) == fold(b[j - 1]) ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    prev = cur;
  }
  return prev[b.size()];
}

}  // namespace

std::optional<Model> model_from_number(std::uint16_t model_number) {
  switch (model_number) {
    case 1020:
      return Model::kXm430W350;
    case 1060:
      return Model::kXl430W250;
    default:
      return std::nullopt;
  }
}

std::string_view model_name(Model model) {
  switch (model) {
    case Model::kXm430W350:
      return "XM430-W350";
    case Model::kXl430W250:
      return "XL430-W250";
  }
  return "unknown model";
}

std::string_view model_name(std::uint16_t model_number) {
  const auto model = model_from_number(model_number);
  return model ? model_name(*model) : "unknown model";
}

std::optional<Model> model_from_name(std::string_view name) {
  for (Model m : {Model::kXm430W350, Model::kXl430W250}) {
    if (same_name(name, model_name(m))) return m;
  }
  return std::nullopt;
}

bool mode_available(OperatingMode mode, Model model) {
  switch (mode) {
    case OperatingMode::kCurrent:
    case OperatingMode::kCurrentBasedPosition:
      return model == Model::kXm430W350;
    case OperatingMode::kVelocity:
    case OperatingMode::kPosition:
    case OperatingMode::kExtendedPosition:
    case OperatingMode::kPwm:
      return true;
  }
  return false;
}

std::uint32_t baud_from_register(std::uint8_t value) {
  return value < kBaudRates.size() ? kBaudRates[value] : 0;
}

std::optional<std::uint8_t> baud_register(std::uint32_t bits_per_second) {
  for (std::size_t i = 0; i < kBaudRates.size(); ++i) {
    if (kBaudRates[i] == bits_per_second) return static_cast<std::uint8_t>(i);
  }
  return std::nullopt;
}

std::span<const ControlItem> control_table() {
  return kItems;
}

const ControlItem* find_item(std::string_view name, Model model) {
  for (const auto& item : kItems) {
    if (item.available_on(model) && same_name(item.name, name)) return &item;
  }
  return nullptr;
}

const ControlItem* find_item(std::uint16_t address, Model model) {
  for (const auto& item : kItems) {
    if (item.address == address && item.available_on(model)) return &item;
  }
  return nullptr;
}

std::string_view nearest_item_name(std::string_view name) {
  std::string_view best;
  std::size_t best_distance = ~std::size_t{0};
  for (const auto& item : kItems) {
    const std::size_t d = edit_distance(name, item.name);
    if (d < best_distance) {
      best_distance = d;
      best = item.name;
    }
  }
  return best;
}

std::int64_t decode_item(const ControlItem& item, std::span<const std::uint8_t> data) {
  return get_le(data.data(), std::min<std::size_t>(item.size, data.size()), item.is_signed);
}

}  // namespace armlab::dynamixel
