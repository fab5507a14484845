#include "armlab/dynamixel/bus.hpp"

#include <algorithm>
#include <bitset>

namespace armlab::dynamixel {
namespace {

// Status frame size for `params` bytes, with room for a little stuffing.
constexpr std::size_t status_bytes(std::size_t params) {
  return 11 + params + params / 4;
}

BusError from_encode(EncodeError e) {
  return e == EncodeError::kRefused ? BusError::kRefused : BusError::kInvalidArgument;
}

// Where each servo's block goes in a multi-servo read: length() bytes of the wire_length() the
// reply carries.
struct SyncLayout {
  std::span<const std::uint8_t> ids;
  std::uint16_t block;
  std::uint16_t wire_block;
  std::size_t size() const { return ids.size(); }
  std::uint8_t id(std::size_t i) const { return ids[i]; }
  std::uint16_t length(std::size_t) const { return block; }
  std::uint16_t wire_length(std::size_t) const { return wire_block; }
  std::size_t offset(std::size_t i) const { return i * block; }
  std::size_t total() const { return ids.size() * block; }
};

struct BulkLayout {
  std::span<const BulkReadItem> items;
  std::span<const BulkReadItem> wire;  // the items as sent, same order
  std::size_t size() const { return items.size(); }
  std::uint8_t id(std::size_t i) const { return items[i].id; }
  std::uint16_t length(std::size_t i) const { return items[i].length; }
  std::uint16_t wire_length(std::size_t i) const { return wire[i].length; }
  std::size_t offset(std::size_t i) const {
    std::size_t o = 0;
    for (std::size_t k = 0; k < i; ++k) o += items[k].length;
    return o;
  }
  std::size_t total() const { return offset(items.size()); }
};

}  // namespace

std::string_view to_string(BusError error) {
  switch (error) {
    case BusError::kNone:
      return "ok";
    case BusError::kTimeout:
      return "no reply (timeout)";
    case BusError::kCrc:
      return "reply with a bad CRC";
    case BusError::kWrongId:
      return "reply from the wrong ID";
    case BusError::kBadReply:
      return "malformed reply";
    case BusError::kServoError:
      return "servo reported an error";
    case BusError::kTransport:
      return "port closed or failed";
    case BusError::kInvalidArgument:
      return "invalid request";
    case BusError::kRefused:
      return "refused (factory reset not allowed)";
  }
  return "unknown bus error";
}

Bus::Bus(Transport& transport, BusOptions options) : transport_(transport), options_(options) {}

void Bus::reset_stats() {
  stats_ = {};
  parser_.reset_stats();
}

void Bus::begin() {
  ++stats_.transactions;
  if (in_doubt_) {
    ++stats_.drains;
    drop_input(options_.drain_quiet);
    in_doubt_ = false;
  } else {
    drop_input(Duration{0});
  }
}

void Bus::end(bool doubt) {
  in_doubt_ = doubt || parser_.buffered() > 0;
}

void Bus::drop_parsed() {
  Packet p;
  for (;;) {
    const ParseEvent e = parser_.next(p);
    if (e == ParseEvent::kNeedMore) return;
    if (e != ParseEvent::kPacket || !p.is_status()) continue;
    if (!settle(p.id, p.param_count)) ++stats_.stale_replies;
  }
}

void Bus::drop_input(Duration quiet) {
  stats_.stale_bytes += parser_.buffered();
  drop_parsed();
  const Clock& clock = transport_.clock();
  const TimePoint limit = clock.now() + options_.drain_limit;
  for (;;) {
    const TimePoint now = clock.now();
    const ReadResult r = transport_.read(rx_, std::min(now + quiet, limit));
    if (r.status != TransportStatus::kOk || r.size == 0) break;
    stats_.bytes_received += r.size;
    stats_.stale_bytes += r.size;
    parser_.feed(std::span(rx_).first(r.size));
    drop_parsed();
    if (now >= limit) break;
  }
  parser_.clear();
}

bool Bus::unexpected_reply() {
  if (settle(packet_.id, packet_.param_count)) return false;
  ++stats_.wrong_id;
  return true;
}

void Bus::owe(std::uint8_t id, std::uint16_t params) {
  const TimePoint until = transport_.clock().now() + options_.late_reply_horizon;
  for (Debt& d : debts_) {
    if (d.live && d.id == id && d.params == params) {
      d.until = until;
      return;
    }
  }
  Debt& slot = debts_[next_debt_];
  next_debt_ = (next_debt_ + 1) % kMaxDebts;
  if (!slot.live) ++live_debts_;
  slot = Debt{until, params, id, true};
}

TimePoint Bus::owed_until(std::uint8_t id, std::uint16_t params) const {
  TimePoint latest = kNotOwed;
  if (live_debts_ == 0) return latest;
  for (const Debt& d : debts_) {
    if (d.live && d.id == id && d.params == params) latest = std::max(latest, d.until);
  }
  return latest;
}

bool Bus::settle(std::uint8_t id, std::uint16_t params) {
  if (live_debts_ == 0) return false;
  for (Debt& d : debts_) {
    if (d.live && d.id == id && d.params == params) {
      d.live = false;
      --live_debts_;
      ++stats_.stale_replies;
      return true;
    }
  }
  return false;
}

void Bus::expire_debts() {
  if (live_debts_ == 0) return;
  const TimePoint now = transport_.clock().now();
  for (Debt& d : debts_) {
    if (d.live && d.until <= now) {
      d.live = false;
      --live_debts_;
    }
  }
}

std::uint16_t Bus::widen(std::span<const std::uint8_t> ids, std::uint16_t length,
                         std::size_t parts) {
  expire_debts();
  if (live_debts_ == 0) return 0;
  // When every length is owed, the one whose late reply was given up on soonest.
  std::uint16_t best = 0;
  TimePoint best_until = TimePoint::max();
  for (std::uint16_t extra = 0; extra <= kMaxWiden; ++extra) {
    const auto wire = static_cast<std::uint16_t>(length + extra);
    const std::size_t params = parts == 0 ? wire : parts * (wire + 4u) - 3u;
    if (params > kMaxParamBytes - 2) break;
    TimePoint latest = kNotOwed;
    for (std::uint8_t id : ids) {
      latest = std::max(latest, owed_until(id, static_cast<std::uint16_t>(params)));
    }
    if (latest < best_until) {
      best = extra;
      best_until = latest;
    }
    if (latest == kNotOwed) break;
  }
  if (best > 0) ++stats_.widened_reads;
  return best;
}

bool Bus::send_frame(Encoded frame) {
  const TransportStatus s = transport_.write(std::span(tx_).first(frame.size));
  if (s != TransportStatus::kOk) return false;
  stats_.bytes_sent += frame.size;
  return true;
}

Duration Bus::deadline_for(std::size_t bytes_out, std::size_t bytes_in, std::size_t replies) const {
  return transport_.reply_timeout(bytes_out, bytes_in,
                                  options_.return_delay * static_cast<std::int64_t>(replies));
}

void Bus::count(const BusResult& r) {
  if (r.alert()) ++stats_.alerts;
  switch (r.error) {
    case BusError::kNone:
      break;
    case BusError::kTimeout:
      ++stats_.timeouts;
      break;
    case BusError::kCrc:
      ++stats_.crc_errors;
      break;
    case BusError::kWrongId:
      break;  // counted per stray reply in unexpected_reply()
    case BusError::kBadReply:
      ++stats_.bad_replies;
      break;
    case BusError::kServoError:
      ++stats_.servo_errors;
      break;
    case BusError::kTransport:
      ++stats_.transport_errors;
      break;
    case BusError::kInvalidArgument:
    case BusError::kRefused:
      break;
  }
}

BusError Bus::next_status(TimePoint deadline, bool& saw_crc, std::uint8_t& crc_id) {
  for (;;) {
    switch (parser_.next(packet_)) {
      case ParseEvent::kPacket:
        if (packet_.is_status()) {
          ++stats_.replies;
          return BusError::kNone;
        }
        continue;  // an instruction echoed by a half-duplex adapter
      case ParseEvent::kBadCrc:
        saw_crc = true;
        crc_id = parser_.last_bad_crc_id();
        continue;
      case ParseEvent::kBadLength:
      case ParseEvent::kBadId:
        continue;
      case ParseEvent::kNeedMore:
        break;
    }
    const ReadResult r = transport_.read(rx_, deadline);
    if (r.status == TransportStatus::kOk) {
      stats_.bytes_received += r.size;
      parser_.feed(std::span(rx_).first(r.size));
      continue;
    }
    if (r.status == TransportStatus::kTimeout) {
      // A frame still waiting for bytes may be a false header hiding a real reply behind it.
      if (parser_.drop_partial()) continue;
      return saw_crc ? BusError::kCrc : BusError::kTimeout;
    }
    return BusError::kTransport;
  }
}

BusResult Bus::transact(std::uint8_t id, Encoded frame, std::uint16_t expected_params,
                        bool reply_expected) {
  begin();
  return exchange(id, frame, expected_params, reply_expected);
}

BusResult Bus::exchange(std::uint8_t id, Encoded frame, std::uint16_t expected_params,
                        bool reply_expected) {
  BusResult result{BusError::kNone, id, ErrorByte{}};
  if (!frame.ok()) {
    result.error = from_encode(frame.error);
    return result;
  }
  if (!send_frame(frame)) {
    result.error = BusError::kTransport;
    count(result);
    end(true);
    return result;
  }
  if (!reply_expected) return result;
  const TimePoint deadline =
      transport_.clock().now() + deadline_for(frame.size, status_bytes(expected_params), 1);
  bool saw_crc = false;
  bool saw_stray = false;  // a reply from another ID
  bool doubt = false;      // anything but the one reply expected
  std::uint8_t crc_id = 0;
  for (;;) {
    const BusError e = next_status(deadline, saw_crc, crc_id);
    if (e != BusError::kNone) {
      result.error = (e == BusError::kTimeout && saw_stray) ? BusError::kWrongId : e;
      break;
    }
    if (packet_.id != id) {
      saw_stray = unexpected_reply() || saw_stray;
      doubt = true;
      continue;
    }
    if (packet_.param_count != expected_params && settle(id, packet_.param_count)) {
      doubt = true;
      continue;
    }
    result.status = packet_.error;
    if (!packet_.error.ok()) {
      result.error = BusError::kServoError;
    } else if (packet_.param_count != expected_params) {
      result.error = BusError::kBadReply;
    }
    break;
  }
  if (result.error == BusError::kTimeout || result.error == BusError::kWrongId) {
    owe(id, expected_params);
  }
  count(result);
  end(doubt || saw_crc || (!result.ok() && result.error != BusError::kServoError));
  return result;
}

BusResult Bus::ping(std::uint8_t id, PingReply* reply) {
  const BusResult r = transact(id, encode_ping(id, tx_), 3, true);
  if (r.ok() && reply != nullptr && !parse_ping_reply(packet_, *reply)) {
    return BusResult{BusError::kBadReply, id, r.status};
  }
  return r;
}

std::size_t Bus::ping_all(std::span<std::uint8_t> ids, std::span<PingReply> replies) {
  begin();
  const Encoded frame = encode_ping(kBroadcastId, tx_);
  if (!frame.ok() || !send_frame(frame)) return 0;
  constexpr std::size_t kAllIds = kMaxServoId + 1;
  const TimePoint deadline =
      transport_.clock().now() + deadline_for(frame.size, kAllIds * status_bytes(3), kAllIds);
  const std::size_t capacity = std::min(ids.size(), replies.size());
  std::size_t found = 0;
  bool saw_crc = false;
  std::uint8_t crc_id = 0;
  while (found < capacity && next_status(deadline, saw_crc, crc_id) == BusError::kNone) {
    PingReply reply;
    if (!parse_ping_reply(packet_, reply)) continue;
    ids[found] = packet_.id;
    replies[found] = reply;
    ++found;
  }
  end(saw_crc);
  return found;
}

BusResult Bus::read(std::uint8_t id, std::uint16_t address, std::span<std::uint8_t> out) {
  constexpr std::size_t kMaxRead = kMaxParamBytes - 2;
  if (out.empty() || out.size() > kMaxRead) {
    return BusResult{BusError::kInvalidArgument, id, ErrorByte{}};
  }
  const auto length = static_cast<std::uint16_t>(out.size());
  begin();
  const std::uint8_t ids[] = {id};
  const auto wire = static_cast<std::uint16_t>(length + widen(ids, length));
  const BusResult r = exchange(id, encode_read(id, address, wire, tx_), wire, true);
  if (r.ok()) std::copy_n(packet_.params().begin(), out.size(), out.begin());
  return r;
}

BusResult Bus::write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data) {
  const bool reply = id != kBroadcastId && options_.status_return_level >= 2;
  return transact(id, encode_write(id, address, data, tx_), 0, reply);
}

BusResult Bus::reg_write(std::uint8_t id, std::uint16_t address,
                         std::span<const std::uint8_t> data) {
  const bool reply = id != kBroadcastId && options_.status_return_level >= 2;
  return transact(id, encode_reg_write(id, address, data, tx_), 0, reply);
}

BusResult Bus::action(std::uint8_t id) {
  const bool reply = id != kBroadcastId && options_.status_return_level >= 2;
  return transact(id, encode_action(id, tx_), 0, reply);
}

BusResult Bus::reboot(std::uint8_t id) {
  const bool reply = id != kBroadcastId && options_.status_return_level >= 2;
  return transact(id, encode_reboot(id, tx_), 0, reply);
}

BusResult Bus::clear(std::uint8_t id) {
  const bool reply = id != kBroadcastId && options_.status_return_level >= 2;
  return transact(id, encode_clear(id, tx_), 0, reply);
}

BusResult Bus::factory_reset(std::uint8_t id, ResetScope scope, FactoryReset permission) {
  return transact(id, encode_factory_reset(id, scope, permission, tx_), 0,
                  options_.status_return_level >= 2);
}

BusResult Bus::read_value(std::uint8_t id, std::uint16_t address, std::uint8_t size,
                          std::int64_t& value, bool is_signed) {
  if (size != 1 && size != 2 && size != 4) {
    return BusResult{BusError::kInvalidArgument, id, ErrorByte{}};
  }
  std::array<std::uint8_t, 4> buf{};
  const BusResult r = read(id, address, std::span(buf).first(size));
  if (r.ok()) value = get_le(buf.data(), size, is_signed);
  return r;
}

BusResult Bus::write_value(std::uint8_t id, std::uint16_t address, std::uint8_t size,
                           std::uint32_t value) {
  if (size != 1 && size != 2 && size != 4) {
    return BusResult{BusError::kInvalidArgument, id, ErrorByte{}};
  }
  std::array<std::uint8_t, 4> buf{};
  put_le(buf.data(), value, size);
  return write(id, address, std::span(buf).first(size));
}

SyncResult Bus::summarize(std::span<BusResult> results) {
  SyncResult s;
  for (const BusResult& r : results) {
    count(r);
    s.any_alert = s.any_alert || r.alert();
    if (r.ok()) continue;
    if (s.failed == 0) {
      s.error = r.error;
      s.first_failed_id = r.id;
    }
    ++s.failed;
  }
  return s;
}

template <class Layout>
SyncResult Bus::collect(Encoded frame, const Layout& layout, std::span<std::uint8_t> data,
                        std::span<BusResult> results) {
  const std::size_t n = layout.size();
  if (results.size() < n || data.size() < layout.total()) {
    for (BusResult& r : results) r = BusResult{BusError::kInvalidArgument, 0, ErrorByte{}};
    return SyncResult{BusError::kInvalidArgument, static_cast<std::uint8_t>(n), 0, false};
  }
  const BusError initial = frame.ok() ? BusError::kTimeout : from_encode(frame.error);
  for (std::size_t i = 0; i < n; ++i) results[i] = BusResult{initial, layout.id(i), ErrorByte{}};
  if (!frame.ok()) return summarize(results.first(n));
  if (!send_frame(frame)) {
    for (std::size_t i = 0; i < n; ++i) results[i].error = BusError::kTransport;
    end(true);
    return summarize(results.first(n));
  }
  std::size_t expected_bytes = 0;
  for (std::size_t i = 0; i < n; ++i) expected_bytes += status_bytes(layout.wire_length(i));
  const TimePoint deadline = transport_.clock().now() + deadline_for(frame.size, expected_bytes, n);

  std::bitset<256> pending;
  for (std::size_t i = 0; i < n; ++i) pending.set(layout.id(i));
  std::size_t remaining = n;
  bool saw_crc = false;
  bool doubt = false;  // a reply not asked for, or of the wrong size
  std::uint8_t crc_id = 0;
  BusError end_error = BusError::kTimeout;
  while (remaining > 0) {
    end_error = next_status(deadline, saw_crc, crc_id);
    if (end_error != BusError::kNone) break;
    if (!pending.test(packet_.id)) {
      (void)unexpected_reply();
      doubt = true;
      continue;
    }
    std::size_t k = 0;
    while (layout.id(k) != packet_.id) ++k;
    if (packet_.param_count != layout.wire_length(k) && settle(packet_.id, packet_.param_count)) {
      doubt = true;
      continue;
    }
    pending.reset(packet_.id);
    --remaining;
    BusResult& r = results[k];
    r.status = packet_.error;
    if (!packet_.error.ok()) {
      r.error = BusError::kServoError;
    } else if (packet_.param_count != layout.wire_length(k)) {
      r.error = BusError::kBadReply;
      doubt = true;
    } else {
      std::copy_n(packet_.params().begin(), layout.length(k),
                  data.begin() + static_cast<std::ptrdiff_t>(layout.offset(k)));
      r.error = BusError::kNone;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!pending.test(layout.id(i))) continue;
    if (end_error == BusError::kTransport) {
      results[i].error = BusError::kTransport;
    } else if (saw_crc && crc_id == layout.id(i)) {
      results[i].error = BusError::kCrc;
    } else {
      owe(layout.id(i), layout.wire_length(i));
    }
  }
  end(doubt || saw_crc || remaining > 0);
  return summarize(results.first(n));
}

SyncResult Bus::sync_read(std::uint16_t address, std::uint16_t length,
                          std::span<const std::uint8_t> ids, std::span<std::uint8_t> data,
                          std::span<BusResult> results) {
  begin();
  const auto wire = static_cast<std::uint16_t>(length + widen(ids, length));
  return collect(encode_sync_read(address, wire, ids, tx_), SyncLayout{ids, length, wire}, data,
                 results);
}

SyncResult Bus::bulk_read(std::span<const BulkReadItem> items, std::span<std::uint8_t> data,
                          std::span<BusResult> results) {
  begin();
  std::span<const BulkReadItem> wire = items;
  if (items.size() <= bulk_wire_.size()) {
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::uint8_t ids[] = {items[i].id};
      bulk_wire_[i] = items[i];
      bulk_wire_[i].length =
          static_cast<std::uint16_t>(items[i].length + widen(ids, items[i].length));
    }
    wire = std::span(bulk_wire_).first(items.size());
  }
  return collect(encode_bulk_read(wire, tx_), BulkLayout{items, wire}, data, results);
}

SyncResult Bus::fast_sync_read(std::uint16_t address, std::uint16_t length,
                               std::span<const std::uint8_t> ids, std::span<std::uint8_t> data,
                               std::span<BusResult> results) {
  begin();
  const std::size_t n = ids.size();
  // The chained reply's parameter bytes: per servo ID, data, CRC and the next ERR, less the
  // last servo's three (its CRC is the packet's, its ERR byte in the header).
  const auto chained = [n](std::uint16_t block) {
    return static_cast<std::uint16_t>(n * (block + 4u) - 3u);
  };
  const std::uint8_t chained_id[] = {kBroadcastId};
  const std::uint16_t extra = n == 0 ? 0 : widen(chained_id, length, n);
  const auto wire = static_cast<std::uint16_t>(length + extra);
  if (results.size() < n || data.size() < n * length) {
    return SyncResult{BusError::kInvalidArgument, static_cast<std::uint8_t>(n), 0, false};
  }
  const Encoded frame = encode_fast_sync_read(address, wire, ids, tx_);
  BusError all = BusError::kTimeout;
  if (!frame.ok()) {
    all = from_encode(frame.error);
  } else if (!send_frame(frame)) {
    all = BusError::kTransport;
    end(true);
  }
  for (std::size_t i = 0; i < n; ++i) results[i] = BusResult{all, ids[i], ErrorByte{}};
  if (all != BusError::kTimeout) return summarize(results.first(n));

  const std::size_t reply_bytes = 10 + n * (wire + 4u);
  const TimePoint deadline = transport_.clock().now() + deadline_for(frame.size, reply_bytes, n);
  bool saw_crc = false;
  bool doubt = false;  // no reply, a reply not asked for, or one that does not fit
  std::uint8_t crc_id = 0;
  for (;;) {
    const BusError e = next_status(deadline, saw_crc, crc_id);
    if (e != BusError::kNone) {
      for (std::size_t i = 0; i < n; ++i) results[i].error = e;
      if (e == BusError::kTimeout) owe(kBroadcastId, chained(wire));
      doubt = true;
      break;
    }
    if (packet_.id != kBroadcastId) {
      (void)unexpected_reply();
      doubt = true;
      continue;
    }
    if (packet_.param_count != chained(wire) && settle(kBroadcastId, packet_.param_count)) {
      doubt = true;
      continue;
    }
    const FastStatusReader reader(packet_, wire);
    const bool whole = reader.count() == n;
    for (std::size_t i = 0; i < n; ++i) {
      const FastStatusPart part = whole ? reader.part(i) : FastStatusPart{};
      BusResult& r = results[i];
      if (!whole || part.id != ids[i]) {
        r.error = BusError::kBadReply;
        doubt = true;
        continue;
      }
      r.status = part.error;
      if (!part.error.ok()) {
        r.error = BusError::kServoError;
        continue;
      }
      std::copy_n(part.data.begin(), length,
                  data.begin() + static_cast<std::ptrdiff_t>(i * length));
      r.error = BusError::kNone;
    }
    break;
  }
  end(doubt || saw_crc);
  return summarize(results.first(n));
}

BusResult Bus::sync_write(std::uint16_t address, std::uint16_t length,
                          std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data) {
  return transact(kBroadcastId, encode_sync_write(address, length, ids, data, tx_), 0, false);
}

BusResult Bus::bulk_write(std::span<const BulkWriteItem> items) {
  return transact(kBroadcastId, encode_bulk_write(items, tx_), 0, false);
}

}  // namespace armlab::dynamixel
