// The serial link's messages (frame.hpp carries them). Firmware and host
// tools (adp monitor, adp update) share this header, so there is one
// definition of every payload. Fields are little-endian at fixed offsets,
// written and read by the encode/decode functions below, whatever the
// compiler's struct layout; the telemetry payload is the controller's
// record as the firmware was built (sizeof(Telemetry<n, m>) bytes, which
// the Hello message announces).
//
// From the firmware:
//   Hello      at boot and on Query: shape, record size, clock, link
//   Telemetry  one controller record every `decimation` ticks
//   Status     once a second and on Query: the application's counters
//   Ack        one per host command: what it did, or why not
// From the host:
//   Query          send Hello and Status now
//   UpdateBegin    total bytes and CRC-32 of a parameter blob to come
//   UpdateChunk    offset and up to kChunkBytes of it, in order
//   UpdateCommit   check it whole, commit it to its slot, switch to it
//   UpdateAbort    forget the update in progress
// An update is lock-step: the host sends one command and waits for its Ack
// (whose `value` says where to go on: the next offset expected), so a lost
// frame costs a timeout and a resend, never a wrong parameter set.
#pragma once

#include <cstddef>
#include <cstdint>

#include "adp/app/frame.hpp"

namespace adp::app::link {

enum class Type : std::uint8_t {
  Hello = 0x01,
  Telemetry = 0x02,
  Status = 0x03,
  Ack = 0x04,
  Query = 0x10,
  UpdateBegin = 0x11,
  UpdateChunk = 0x12,
  UpdateCommit = 0x13,
  UpdateAbort = 0x14,
};

// Payload bytes of the largest frame either side sends, and of the largest
// a firmware receives (an update chunk).
constexpr std::size_t kMaxPayload = 240;
constexpr std::size_t kChunkBytes = 128;
constexpr std::size_t kMaxHostPayload = 4 + kChunkBytes;

// What an Ack says.
enum class Result : std::uint8_t {
  Ok = 0,
  NoUpdate = 1,      // a chunk or commit with no update begun
  OutOfOrder = 2,    // a chunk not at the offset expected (Ack value: that offset)
  Oversize = 3,      // a chunk longer than kChunkBytes, or past the announced size
  TooLarge = 4,      // the blob does not fit a slot
  Incomplete = 5,    // commit before every byte arrived
  BadCrc = 6,        // the bytes received do not have the announced CRC-32
  Refused = 7,       // the blob failed the firmware's checks (detail: blob::Status)
  BadRealTime = 8,   // its real-time settings cannot run here (detail: RealTimeCheck)
  FlashError = 9,    // erase or program failed
  Timeout = 10,      // the update in progress went quiet and was abandoned
  Malformed = 11,    // a payload of the wrong size for its type
  UnknownType = 12,  // a frame type the firmware does not take
  Busy = 13,         // the previous switch has not happened yet
};

inline const char* result_name(Result r) noexcept {
  switch (r) {
    case Result::Ok: return "ok";
    case Result::NoUpdate: return "no update begun";
    case Result::OutOfOrder: return "chunk out of order";
    case Result::Oversize: return "chunk too long or past the announced size";
    case Result::TooLarge: return "blob larger than a slot";
    case Result::Incomplete: return "commit before every byte arrived";
    case Result::BadCrc: return "CRC-32 of the bytes received differs from the announced one";
    case Result::Refused: return "blob refused by the firmware's checks";
    case Result::BadRealTime: return "real-time settings cannot run on this firmware";
    case Result::FlashError: return "flash erase or program failed";
    case Result::Timeout: return "update abandoned after a silence";
    case Result::Malformed: return "payload of the wrong size";
    case Result::UnknownType: return "unknown frame type";
    case Result::Busy: return "the previous switch has not happened yet";
  }
  return "unknown result";
}

struct Ack {
  static constexpr std::size_t kBytes = 8;
  std::uint8_t acked = 0;   // the Type acknowledged
  std::uint8_t result = 0;  // Result
  std::uint8_t detail = 0;  // blob::Status or RealTimeCheck for Refused, BadRealTime
  std::uint8_t slot = 0;    // the slot written (UpdateCommit)
  std::uint32_t value = 0;  // next offset expected (Begin, Chunk), sequence committed (Commit)
  void encode(std::uint8_t* p) const noexcept {
    p[0] = acked;
    p[1] = result;
    p[2] = detail;
    p[3] = slot;
    frame::put_u32(p + 4, value);
  }
  static Ack decode(const std::uint8_t* p) noexcept { return Ack{p[0], p[1], p[2], p[3], frame::get_u32(p + 4)}; }
};

struct Hello {
  static constexpr std::size_t kBytes = 40;
  std::uint16_t dims[6] = {};  // n, m, action, critic, model hidden, table points (blob::Dims)
  std::uint16_t blob_version = 0;
  std::uint16_t record_bytes = 0;  // sizeof the telemetry record, the Telemetry payload
  std::uint32_t clock_hz = 0;      // the clock of the records' durations
  std::uint32_t baud = 0;
  std::uint16_t chunk_bytes = 0;
  std::uint16_t reserved = 0;
  std::uint32_t slot_bytes = 0;  // the largest blob a slot holds
  std::uint32_t boots = 0;
  std::uint32_t reset_cause = 0;  // hal::cortex_m::retained::ResetCause, 0 elsewhere
  void encode(std::uint8_t* p) const noexcept {
    for (int i = 0; i < 6; ++i) frame::put_u16(p + 2 * i, dims[i]);
    frame::put_u16(p + 12, blob_version);
    frame::put_u16(p + 14, record_bytes);
    frame::put_u32(p + 16, clock_hz);
    frame::put_u32(p + 20, baud);
    frame::put_u16(p + 24, chunk_bytes);
    frame::put_u16(p + 26, reserved);
    frame::put_u32(p + 28, slot_bytes);
    frame::put_u32(p + 32, boots);
    frame::put_u32(p + 36, reset_cause);
  }
  static Hello decode(const std::uint8_t* p) noexcept {
    Hello h;
    for (int i = 0; i < 6; ++i) h.dims[i] = frame::get_u16(p + 2 * i);
    h.blob_version = frame::get_u16(p + 12);
    h.record_bytes = frame::get_u16(p + 14);
    h.clock_hz = frame::get_u32(p + 16);
    h.baud = frame::get_u32(p + 20);
    h.chunk_bytes = frame::get_u16(p + 24);
    h.reserved = frame::get_u16(p + 26);
    h.slot_bytes = frame::get_u32(p + 28);
    h.boots = frame::get_u32(p + 32);
    h.reset_cause = frame::get_u32(p + 36);
    return h;
  }
};

// The application's counters since boot (application.hpp says what each
// counts). Durations in clock counts (Hello::clock_hz).
struct Status {
  static constexpr int kWords = 22;
  static constexpr std::size_t kBytes = 4 * kWords;
  std::uint32_t ticks = 0;
  std::uint32_t frames_sent = 0;
  std::uint32_t frames_dropped = 0;
  std::uint32_t deadline_misses = 0;
  std::uint32_t late_ticks = 0;  // ticks that came more than 1% off the period
  std::uint32_t overruns = 0;    // interrupts that took longer than their budget
  std::uint32_t max_isr_counts = 0;
  std::uint32_t max_period_error_counts = 0;
  std::uint32_t period_counts = 0;
  std::uint32_t decimation = 0;
  std::uint32_t updates = 0;  // parameter sets switched to since boot
  std::uint32_t updates_refused = 0;
  std::uint32_t ticks_missed_during_update = 0;
  std::uint32_t active_sequence = 0;  // slot sequence of the running parameters (0: none)
  std::uint32_t link_errors = 0;      // frames the decoder dropped (bad CRC, too long, malformed)
  std::uint32_t rx_dropped = 0;       // received bytes lost (ring full or UART overrun)
  std::uint32_t busy_counts = 0;      // clock counts the main loop was awake (not in sleep)
  std::uint32_t watchdog_feeds = 0;
  std::uint32_t fault = 0;        // the controller's latched fault (FaultCode)
  std::uint32_t flags = 0;        // kArmed | kFellBack | kUpdating | kStress
  std::uint32_t slot_states = 0;  // slot 0 state | slot 1 state << 8 | active slot << 16 (0xFF: none)
  std::uint32_t boot_status = 0;  // blob::Status of the boot's load (NotLoaded: no valid slot)
  static constexpr std::uint32_t kArmed = 1u, kFellBack = 2u, kUpdating = 4u, kStress = 8u;

  void encode(std::uint8_t* p) const noexcept {
    const std::uint32_t w[kWords] = {ticks,
                                     frames_sent,
                                     frames_dropped,
                                     deadline_misses,
                                     late_ticks,
                                     overruns,
                                     max_isr_counts,
                                     max_period_error_counts,
                                     period_counts,
                                     decimation,
                                     updates,
                                     updates_refused,
                                     ticks_missed_during_update,
                                     active_sequence,
                                     link_errors,
                                     rx_dropped,
                                     busy_counts,
                                     watchdog_feeds,
                                     fault,
                                     flags,
                                     slot_states,
                                     boot_status};
    for (int i = 0; i < kWords; ++i) frame::put_u32(p + 4 * i, w[i]);
  }
  static Status decode(const std::uint8_t* p) noexcept {
    std::uint32_t w[kWords];
    for (int i = 0; i < kWords; ++i) w[i] = frame::get_u32(p + 4 * i);
    Status s;
    s.ticks = w[0];
    s.frames_sent = w[1];
    s.frames_dropped = w[2];
    s.deadline_misses = w[3];
    s.late_ticks = w[4];
    s.overruns = w[5];
    s.max_isr_counts = w[6];
    s.max_period_error_counts = w[7];
    s.period_counts = w[8];
    s.decimation = w[9];
    s.updates = w[10];
    s.updates_refused = w[11];
    s.ticks_missed_during_update = w[12];
    s.active_sequence = w[13];
    s.link_errors = w[14];
    s.rx_dropped = w[15];
    s.busy_counts = w[16];
    s.watchdog_feeds = w[17];
    s.fault = w[18];
    s.flags = w[19];
    s.slot_states = w[20];
    s.boot_status = w[21];
    return s;
  }
};

static_assert(Status::kBytes <= kMaxPayload && Hello::kBytes <= kMaxPayload, "payloads fit a frame");

}  // namespace adp::app::link
