#include "armlab/servo_emulator/faults.hpp"

#include <charconv>
#include <cstdio>
#include <string>
#include <vector>

#include "armlab/core/units.hpp"
#include "armlab/dynamixel/protocol.hpp"

namespace armlab::sim {
namespace {

struct NamedError {
  std::string_view name;
  std::uint8_t bits;
};
constexpr NamedError kHardwareErrors[] = {
    {"overload", dynamixel::kHwOverload},     {"overheating", dynamixel::kHwOverheating},
    {"voltage", dynamixel::kHwInputVoltage},  {"encoder", dynamixel::kHwEncoder},
    {"shock", dynamixel::kHwElectricalShock},
};

constexpr std::string_view kKeys =
    "drop, corrupt, corrupt_byte, corrupt_requests, delay, hwerror, unplug, seed";

// The fraction a key sets, or nullptr for a key that is not a plain fraction.
double* fraction_field(FaultConfig& c, std::string_view key) {
  if (key == "drop") return &c.drop_reply_fraction;
  if (key == "corrupt") return &c.corrupt_reply_fraction;
  if (key == "corrupt_byte") return &c.corrupt_byte_fraction;
  if (key == "corrupt_requests") return &c.corrupt_request_byte_fraction;
  return nullptr;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

Result<double> fraction(std::string_view key, std::string_view text) {
  text = trim(text);
  bool percent = false;
  if (!text.empty() && text.back() == '%') {
    percent = true;
    text.remove_suffix(1);
  }
  Result<double> number = parse_quantity(text, Quantity::kDimensionless);
  if (!number)
    return make_error("--faults " + std::string(key) + ": '" + std::string(text) +
                      "' is not a fraction; write 0.01 or 1%");
  const double v = percent ? *number / 100.0 : *number;
  if (v < 0.0 || v > 1.0) {
    return make_error("--faults " + std::string(key) + ": " + std::to_string(v) +
                      " is outside 0..1 (0%..100%)");
  }
  return v;
}

Result<double> seconds(std::string_view key, std::string_view text) {
  Result<double> t = parse_quantity(trim(text), Quantity::kTime);
  if (!t) return make_error("--faults " + std::string(key) + ": " + t.error().message);
  if (*t < 0.0) return make_error("--faults " + std::string(key) + ": a time cannot be negative");
  return *t;
}

std::string percent(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g%%", f * 100.0);
  return buf;
}

std::string millis(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%gms", s * 1000.0);
  return buf;
}

}  // namespace

bool FaultConfig::any() const {
  return drop_reply_fraction > 0.0 || corrupt_reply_fraction > 0.0 || corrupt_byte_fraction > 0.0 ||
         corrupt_request_byte_fraction > 0.0 || (delay_reply_fraction > 0.0 && delay_s > 0.0) ||
         hardware_error.has_value() || unplug.has_value();
}

Status FaultConfig::validate() const {
  const std::pair<const char*, double> fractions[] = {
      {"drop", drop_reply_fraction},           {"corrupt", corrupt_reply_fraction},
      {"corrupt_byte", corrupt_byte_fraction}, {"corrupt_requests", corrupt_request_byte_fraction},
      {"delay", delay_reply_fraction},
  };
  for (const auto& [name, value] : fractions) {
    if (!(value >= 0.0 && value <= 1.0)) {
      return make_error(std::string("faults.") + name + " = " + std::to_string(value) +
                        " is outside 0..1");
    }
  }
  if (delay_s < 0.0) return make_error("faults.delay time is negative");
  if (hardware_error && (hardware_error->id > 252 || hardware_error->bits == 0)) {
    return make_error("faults.hwerror needs a servo ID 0..252 and at least one error bit");
  }
  if (unplug && (unplug->at_s < 0.0 || unplug->duration_s < 0.0)) {
    return make_error("faults.unplug times must not be negative");
  }
  return Status::success();
}

std::string FaultConfig::describe() const {
  std::vector<std::string> parts;
  if (drop_reply_fraction > 0.0) parts.push_back("drop=" + percent(drop_reply_fraction));
  if (corrupt_reply_fraction > 0.0) parts.push_back("corrupt=" + percent(corrupt_reply_fraction));
  if (corrupt_byte_fraction > 0.0)
    parts.push_back("corrupt_byte=" + percent(corrupt_byte_fraction));
  if (corrupt_request_byte_fraction > 0.0) {
    parts.push_back("corrupt_requests=" + percent(corrupt_request_byte_fraction));
  }
  if (delay_reply_fraction > 0.0)
    parts.push_back("delay=" + percent(delay_reply_fraction) + ":" + millis(delay_s));
  if (hardware_error) {
    std::string name = "0x" + std::to_string(hardware_error->bits);
    for (const auto& e : kHardwareErrors) {
      if (e.bits == hardware_error->bits) name = std::string(e.name);
    }
    parts.push_back("hwerror=" + std::to_string(hardware_error->id) + ":" + name + "@" +
                    millis(hardware_error->at_s));
  }
  if (unplug) parts.push_back("unplug=" + millis(unplug->at_s) + ":" + millis(unplug->duration_s));
  if (parts.empty()) return "none";
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : ",") + p;
  return out + ",seed=" + std::to_string(seed);
}

Result<FaultConfig> parse_faults(std::string_view text) {
  FaultConfig c;
  while (!trim(text).empty()) {
    const std::size_t comma = text.find(',');
    const std::string_view item = trim(text.substr(0, comma));
    text = comma == std::string_view::npos ? std::string_view{} : text.substr(comma + 1);
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      return make_error("--faults: '" + std::string(item) +
                        "' needs the form key=value (keys: " + std::string(kKeys) + ")");
    }
    const std::string_view key = trim(item.substr(0, eq));
    const std::string_view value = trim(item.substr(eq + 1));
    if (double* target = fraction_field(c, key)) {
      Result<double> f = fraction(key, value);
      if (!f) return f.error();
      *target = *f;
    } else if (key == "delay") {
      const std::size_t colon = value.find(':');
      if (colon == std::string_view::npos)
        return make_error("--faults delay: write delay=FRACTION:TIME, e.g. 2%:5ms");
      Result<double> f = fraction(key, value.substr(0, colon));
      if (!f) return f.error();
      Result<double> t = seconds(key, value.substr(colon + 1));
      if (!t) return t.error();
      c.delay_reply_fraction = *f;
      c.delay_s = *t;
    } else if (key == "hwerror") {
      const std::size_t colon = value.find(':');
      const std::size_t at = value.find('@');
      if (colon == std::string_view::npos) {
        return make_error("--faults hwerror: write hwerror=ID:ERROR[@TIME], e.g. 7:overload@3s");
      }
      HardwareErrorFault h;
      const std::string_view id_text = trim(value.substr(0, colon));
      unsigned id = 0;
      const auto [ptr, ec] = std::from_chars(id_text.data(), id_text.data() + id_text.size(), id);
      if (ec != std::errc() || ptr != id_text.data() + id_text.size() || id > 252) {
        return make_error("--faults hwerror: '" + std::string(id_text) +
                          "' is not a servo ID 0..252");
      }
      h.id = static_cast<std::uint8_t>(id);
      const std::string_view name =
          trim(value.substr(colon + 1, at == std::string_view::npos ? at : at - colon - 1));
      for (const auto& e : kHardwareErrors) {
        if (e.name == name) h.bits = e.bits;
      }
      if (h.bits == 0) {
        return make_error(
            "--faults hwerror: '" + std::string(name) +
            "' is not a hardware error; use overload, overheating, voltage, encoder or shock");
      }
      if (at != std::string_view::npos) {
        Result<double> t = seconds(key, value.substr(at + 1));
        if (!t) return t.error();
        h.at_s = *t;
      }
      c.hardware_error = h;
    } else if (key == "unplug") {
      const std::size_t colon = value.find(':');
      if (colon == std::string_view::npos)
        return make_error("--faults unplug: write unplug=AT:FOR, e.g. 10s:2s");
      Result<double> at = seconds(key, value.substr(0, colon));
      if (!at) return at.error();
      Result<double> duration = seconds(key, value.substr(colon + 1));
      if (!duration) return duration.error();
      c.unplug = UnplugFault{*at, *duration};
    } else if (key == "seed") {
      std::uint64_t seed = 0;
      const auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), seed);
      if (ec != std::errc() || ptr != value.data() + value.size()) {
        return make_error("--faults seed: '" + std::string(value) + "' is not a whole number");
      }
      c.seed = seed;
    } else {
      return make_error("--faults: unknown key '" + std::string(key) + "'; keys are " +
                        std::string(kKeys));
    }
  }
  if (Status s = c.validate(); !s) return s.error();
  return c;
}

}  // namespace armlab::sim
