#include "armlab/servo_emulator/servo_bus.hpp"

#include <algorithm>
#include <string>

#include "armlab/core/errors.hpp"
#include "armlab/dynamixel/codec.hpp"
#include "armlab/dynamixel/transport.hpp"

namespace armlab::sim {
namespace {

using dynamixel::ErrorByte;
using dynamixel::Instruction;
using dynamixel::kBroadcastId;
using dynamixel::Packet;

constexpr std::size_t kOutboxSlots = 64;

// Frame size of a packet as it went over the wire (before stuffing, which is rare).
std::size_t frame_bytes(const Packet& p) {
  return dynamixel::kPrefixBytes + 1 + p.param_count + 2;
}

}  // namespace

ServoBus::ServoBus(const FaultConfig& faults, ReplyTiming timing)
    : faults_(faults), timing_(timing), outbox_(kOutboxSlots), rng_(faults.seed) {
  if (Status s = faults.validate(); !s) throw ArmlabError("servo bus faults: " + s.error().message);
  servos_.reserve(kMaxServos);
}

X430Servo& ServoBus::add(const ServoConfig& config, std::unique_ptr<ServoPlant> plant) {
  if (servos_.size() == kMaxServos) {
    throw ArmlabError("servo bus: more than " + std::to_string(kMaxServos) +
                      " servos on one emulated bus");
  }
  for (const auto& s : servos_) {
    if (s->id() == config.id) {
      throw ArmlabError("servo bus: two servos with ID " + std::to_string(config.id) +
                        "; give each servo its own ID");
    }
  }
  auto servo = std::make_unique<X430Servo>(config, std::move(plant));
  X430Servo& ref = *servo;
  servos_.push_back(std::move(servo));
  std::sort(servos_.begin(), servos_.end(),
            [](const auto& a, const auto& b) { return a->id() < b->id(); });
  return ref;
}

X430Servo* ServoBus::servo(std::uint8_t id) {
  for (const auto& s : servos_) {
    if (s->id() == id) return s.get();
  }
  return nullptr;
}

bool ServoBus::listens(const X430Servo& s) const {
  return s.baud_bps() == line_baud_ && s.protocol_type() == kProtocol2;
}

X430Servo* ServoBus::hearing(std::uint8_t id) {
  X430Servo* s = servo(id);
  return (s != nullptr && listens(*s)) ? s : nullptr;
}

std::size_t ServoBus::targets(std::uint8_t id, std::array<Target, kMaxServos>& out) {
  std::size_t n = 0;
  for (const auto& s : servos_) {
    if (!listens(*s)) continue;
    // Only the servo addressed by its primary ID answers; broadcast and secondary listeners act.
    if (id != kBroadcastId && s->id() == id) {
      out[n++] = {s.get(), true};
    } else if (id == kBroadcastId || s->secondary_id() == id) {
      out[n++] = {s.get(), false};
    }
  }
  return n;
}

double ServoBus::uniform() {
  return static_cast<double>(rng_() >> 11) * 0x1.0p-53;
}

void ServoBus::receive(std::span<const std::uint8_t> bytes, std::uint32_t line_baud,
                       TimePoint now) {
  stats_.bytes_received += bytes.size();
  const bool anyone = std::any_of(servos_.begin(), servos_.end(),
                                  [&](const auto& s) { return s->baud_bps() == line_baud; });
  if (!anyone) {
    stats_.bytes_ignored += bytes.size();
    return;
  }
  if (line_baud != line_baud_) parser_.clear();  // bytes at the old rate were noise
  line_baud_ = line_baud;
  while (!bytes.empty()) {
    const std::size_t n = std::min(bytes.size(), scratch_.size());
    std::copy_n(bytes.begin(), n, scratch_.begin());
    if (faults_.corrupt_request_byte_fraction > 0.0) {
      for (std::size_t i = 0; i < n; ++i) {
        if (uniform() < faults_.corrupt_request_byte_fraction) {
          scratch_[i] ^= static_cast<std::uint8_t>(1u << (rng_() % 8));
          ++stats_.request_bytes_corrupted;
        }
      }
    }
    bytes = bytes.subspan(n);
    std::span<const std::uint8_t> rest(scratch_.data(), n);
    while (!rest.empty()) {
      rest = rest.subspan(parser_.feed(rest));
      for (;;) {
        const dynamixel::ParseEvent event = parser_.next(packet_);
        if (event == dynamixel::ParseEvent::kNeedMore) break;
        if (event == dynamixel::ParseEvent::kPacket) {
          if (!packet_.is_status()) {
            ++stats_.instructions;
            process(packet_, now);
          }
        } else {
          ++stats_.bad_frames;
          if (event == dynamixel::ParseEvent::kBadCrc)
            answer_bad_crc(parser_.last_bad_crc_id(), now);
        }
      }
    }
  }
}

void ServoBus::answer_bad_crc(std::uint8_t id, TimePoint now) {
  X430Servo* s = hearing(id);
  if (s == nullptr) return;
  request_start_ = transaction_start_ = transaction_cursor_ = now;
  ++stats_.crc_error_replies;
  reply(*s, ReplyKind::kOther, ServoError::kCrc, {}, s->alert(), s->id(), s->status_return_level());
}

TimePoint ServoBus::reply_due(const X430Servo& servo, std::size_t frame_size) {
  if (!timing_.return_delay && !timing_.wire_time) return transaction_start_;
  const Duration delay = timing_.return_delay ? from_seconds(servo.return_delay_s()) : Duration{0};
  const TimePoint start = std::max(transaction_cursor_, transaction_start_) + delay;
  if (!timing_.wire_time) return transaction_cursor_ = start;
  // The host has a reply when its last byte has crossed the line.
  transaction_cursor_ = start + dynamixel::wire_time(line_baud_, frame_size);
  return transaction_cursor_;
}

void ServoBus::reply(X430Servo& servo, ReplyKind kind, ServoError error,
                     std::span<const std::uint8_t> data, bool alert, std::uint8_t id,
                     std::uint8_t level) {
  if ((kind == ReplyKind::kRead && level < 1) || (kind == ReplyKind::kOther && level < 2)) return;
  const dynamixel::Encoded e =
      dynamixel::encode_status(id, ErrorByte::make(error, alert), data, frame_);
  if (!e.ok()) return;
  enqueue(std::span(frame_.data(), e.size), reply_due(servo, e.size));
}

void ServoBus::enqueue(std::span<const std::uint8_t> frame, TimePoint due) {
  ++stats_.replies;
  if (faults_.drop_reply_fraction > 0.0 && uniform() < faults_.drop_reply_fraction) {
    ++stats_.replies_dropped;
    return;
  }
  auto slot =
      std::find_if(outbox_.begin(), outbox_.end(), [](const Pending& p) { return p.size == 0; });
  if (slot == outbox_.end()) {
    ++stats_.outbox_overflows;
    return;
  }
  std::copy(frame.begin(), frame.end(), slot->bytes.begin());
  slot->size = static_cast<std::uint16_t>(frame.size());
  slot->order = next_order_++;
  if (faults_.corrupt_reply_fraction > 0.0 && uniform() < faults_.corrupt_reply_fraction) {
    slot->bytes[rng_() % frame.size()] ^= static_cast<std::uint8_t>(1u << (rng_() % 8));
    ++stats_.bytes_corrupted;
    ++stats_.replies_corrupted;
  }
  if (faults_.corrupt_byte_fraction > 0.0) {
    bool corrupted = false;
    for (std::size_t i = 0; i < frame.size(); ++i) {
      if (uniform() < faults_.corrupt_byte_fraction) {
        slot->bytes[i] ^= static_cast<std::uint8_t>(1u << (rng_() % 8));
        ++stats_.bytes_corrupted;
        corrupted = true;
      }
    }
    if (corrupted) ++stats_.replies_corrupted;
  }
  if (faults_.delay_reply_fraction > 0.0 && uniform() < faults_.delay_reply_fraction) {
    due += from_seconds(faults_.delay_s);
    ++stats_.replies_delayed;
  }
  slot->due = due;
}

std::size_t ServoBus::transmit(std::span<std::uint8_t> out, TimePoint now) {
  std::size_t written = 0;
  for (;;) {
    Pending* next = nullptr;
    for (Pending& p : outbox_) {
      if (p.size == 0 || p.due > now) continue;
      if (next == nullptr || p.due < next->due || (p.due == next->due && p.order < next->order))
        next = &p;
    }
    if (next == nullptr || written + next->size > out.size()) break;
    std::copy_n(next->bytes.begin(), next->size,
                out.begin() + static_cast<std::ptrdiff_t>(written));
    written += next->size;
    next->size = 0;
  }
  stats_.bytes_sent += written;
  return written;
}

std::optional<TimePoint> ServoBus::next_due() const {
  std::optional<TimePoint> due;
  for (const Pending& p : outbox_) {
    if (p.size != 0 && (!due || p.due < *due)) due = p.due;
  }
  return due;
}

void ServoBus::disconnect() {
  for (Pending& p : outbox_) p.size = 0;
  parser_.clear();
}

void ServoBus::step(double dt_s) {
  time_s_ += dt_s;
  if (faults_.hardware_error && !hardware_error_fired_ && time_s_ >= faults_.hardware_error->at_s) {
    hardware_error_fired_ = true;
    if (X430Servo* s = servo(faults_.hardware_error->id)) {
      s->inject_hardware_error(faults_.hardware_error->bits);
      ++stats_.hardware_errors_injected;
    }
  }
  for (const auto& s : servos_) s->step(dt_s);
}

void ServoBus::process(const Packet& p, TimePoint now) {
  request_start_ = now;
  transaction_start_ =
      now + (timing_.wire_time ? dynamixel::wire_time(line_baud_, frame_bytes(p)) : Duration{0});
  transaction_cursor_ = transaction_start_;
  std::array<Target, kMaxServos> found{};
  std::array<std::uint8_t, X430Servo::kTableSize> data{};
  const auto instruction = p.instruction_code();

  switch (instruction) {
    case Instruction::kPing: {
      const std::size_t n = targets(p.id, found);
      for (std::size_t i = 0; i < n; ++i) {
        X430Servo& s = *found[i].servo;
        s.feed_watchdog();
        if (!found[i].answers && p.id != kBroadcastId) continue;  // secondary: silent
        const auto model = static_cast<std::uint16_t>(s.value(dynamixel::reg::kModelNumber));
        const std::array<std::uint8_t, 3> reply_data{
            static_cast<std::uint8_t>(model & 0xFF), static_cast<std::uint8_t>(model >> 8),
            static_cast<std::uint8_t>(s.value(dynamixel::reg::kFirmwareVersion))};
        reply(s, ReplyKind::kPing, ServoError::kNone, reply_data, s.alert(), s.id(),
              s.status_return_level());
      }
      return;
    }
    case Instruction::kSyncRead:
    case Instruction::kFastSyncRead:
    case Instruction::kBulkRead:
    case Instruction::kFastBulkRead: {
      if (p.id != kBroadcastId) return;
      const bool fast =
          instruction == Instruction::kFastSyncRead || instruction == Instruction::kFastBulkRead;
      const bool bulk =
          instruction == Instruction::kBulkRead || instruction == Instruction::kFastBulkRead;
      dynamixel::SyncReadParams sync{};
      dynamixel::BulkReadParams bulk_params{};
      if (bulk ? !dynamixel::parse_bulk_read(p, bulk_params) : !dynamixel::parse_sync_read(p, sync))
        return;
      const std::size_t count = bulk ? bulk_params.count() : sync.ids.size();
      std::array<dynamixel::FastStatusPart, kMaxServos> parts{};
      std::size_t part_count = 0;
      std::size_t used = 0;
      X430Servo* first = nullptr;
      for (std::size_t i = 0; i < count; ++i) {
        const dynamixel::BulkReadItem item =
            bulk ? bulk_params.item(i)
                 : dynamixel::BulkReadItem{sync.ids[i], sync.address, sync.length};
        X430Servo* s = hearing(item.id);
        if (s == nullptr) continue;
        s->feed_watchdog();
        if (item.length == 0 || used + item.length > data.size()) {
          if (!fast)
            reply(*s, ReplyKind::kRead, ServoError::kDataLength, {}, s->alert(), item.id,
                  s->status_return_level());
          continue;
        }
        const std::span<std::uint8_t> out(data.data() + used, item.length);
        const ServoError err = s->read(item.address, out);
        if (err != ServoError::kNone) std::fill(out.begin(), out.end(), std::uint8_t{0});
        if (!fast) {
          reply(*s, ReplyKind::kRead, err,
                err == ServoError::kNone ? std::span<const std::uint8_t>(out)
                                         : std::span<const std::uint8_t>(),
                s->alert(), item.id, s->status_return_level());
          continue;
        }
        if (s->status_return_level() < 1 || part_count == parts.size()) continue;
        if (first == nullptr) first = s;
        parts[part_count++] = {s->id(), ErrorByte::make(err, s->alert()), out};
        used += item.length;
      }
      if (fast && part_count > 0) {
        const dynamixel::Encoded e =
            dynamixel::encode_fast_sync_status(std::span(parts.data(), part_count), frame_);
        if (e.ok()) enqueue(std::span(frame_.data(), e.size), reply_due(*first, e.size));
      }
      return;
    }
    case Instruction::kSyncWrite: {
      dynamixel::SyncWriteParams params{};
      if (p.id != kBroadcastId || !dynamixel::parse_sync_write(p, params)) return;
      for (const auto& s : servos_) {
        if (!listens(*s)) continue;
        std::span<const std::uint8_t> block = params.find(s->id());
        if (block.empty() && s->secondary_id() <= dynamixel::kMaxServoId)
          block = params.find(s->secondary_id());
        if (block.empty()) continue;
        s->feed_watchdog();
        (void)s->write(params.address, block);  // sync write has no status to carry an error
      }
      return;
    }
    case Instruction::kBulkWrite: {
      if (p.id != kBroadcastId) return;
      dynamixel::BulkWriteReader reader(p.params());
      dynamixel::BulkWriteItem item{};
      while (reader.next(item)) {
        for (const auto& s : servos_) {
          if (!listens(*s) || (s->id() != item.id && s->secondary_id() != item.id)) continue;
          s->feed_watchdog();
          (void)s->write(item.address, item.data);
        }
      }
      return;
    }
    case Instruction::kStatus:
      return;  // another device's reply on the shared line
    default:
      break;
  }

  // Instructions to one ID (or broadcast), answered by the primary servo only.
  const std::size_t n = targets(p.id, found);
  for (std::size_t i = 0; i < n; ++i) {
    X430Servo& s = *found[i].servo;
    s.feed_watchdog();
    const bool answers = found[i].answers;
    const bool alert = s.alert();
    // Answered as the servo was when the packet came: a write that changes Status Return Level
    // (or the ID) still gets its status.
    const std::uint8_t level = s.status_return_level();
    auto respond = [&](ReplyKind kind, ServoError err,
                       std::span<const std::uint8_t> reply_data = {}) {
      if (answers) reply(s, kind, err, reply_data, alert, p.id, level);
    };
    switch (instruction) {
      case Instruction::kRead: {
        dynamixel::ReadParams params{};
        if (!answers) break;  // a read to a broadcast or secondary ID has nobody to answer
        if (!dynamixel::parse_read(p, params)) {
          respond(ReplyKind::kRead, ServoError::kInstruction);
        } else if (params.length > data.size()) {
          respond(ReplyKind::kRead, ServoError::kDataRange);
        } else {
          const std::span<std::uint8_t> out(data.data(), params.length);
          const ServoError err = s.read(params.address, out);
          respond(ReplyKind::kRead, err,
                  err == ServoError::kNone ? std::span<const std::uint8_t>(out)
                                           : std::span<const std::uint8_t>());
        }
        break;
      }
      case Instruction::kWrite:
      case Instruction::kRegWrite: {
        dynamixel::WriteParams params{};
        if (!dynamixel::parse_write(p, params)) {
          respond(ReplyKind::kOther, ServoError::kInstruction);
        } else {
          const ServoError err = instruction == Instruction::kWrite
                                     ? s.write(params.address, params.data)
                                     : s.reg_write(params.address, params.data);
          respond(ReplyKind::kOther, err);
        }
        break;
      }
      case Instruction::kAction:
        respond(ReplyKind::kOther, p.param_count == 0 ? s.action() : ServoError::kInstruction);
        break;
      case Instruction::kReboot:
        if (p.param_count != 0) {
          respond(ReplyKind::kOther, ServoError::kInstruction);
        } else {
          respond(ReplyKind::kOther, ServoError::kNone);
          s.reboot();
        }
        break;
      case Instruction::kFactoryReset:
        if (p.id == kBroadcastId) break;  // never on a whole bus
        if (p.param_count != 1) {
          respond(ReplyKind::kOther, ServoError::kInstruction);
        } else {
          const ServoError err = s.check_factory_reset(p.params()[0]);
          respond(ReplyKind::kOther, err);
          if (err == ServoError::kNone) (void)s.factory_reset(p.params()[0]);
        }
        break;
      case Instruction::kClear:
        respond(ReplyKind::kOther, s.clear(p.params()));
        break;
      case Instruction::kControlTableBackup:
        respond(ReplyKind::kOther, s.control_table_backup(p.params()));
        break;
      default:
        respond(ReplyKind::kOther, ServoError::kInstruction);
        break;
    }
  }
}

}  // namespace armlab::sim
