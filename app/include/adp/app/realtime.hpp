// The real-time settings a blob carries (Params::real_time: sample period,
// telemetry decimation, link baud) and whether this firmware can run them:
// the period within what the timer and the tick allow, the link's baud the
// one the UART runs at, and the telemetry (plus one status frame a second)
// within 90% of the line, the rest kept for the acknowledgements of an
// update. The host's `adp export` runs the same check on the record as the
// host tools are built, which is the record the firmware is built with.
#pragma once

#include <cstddef>
#include <cstdint>

#include "adp/app/frame.hpp"
#include "adp/app/link.hpp"
#include "adp/params.hpp"
#include "adp/telemetry.hpp"

namespace adp::app {

constexpr float kMinSamplePeriod = 1.0e-5f;  // 100 kHz
constexpr float kMaxSamplePeriod = 10.0f;
constexpr std::uint32_t kMaxDecimation = 1000000u;
constexpr std::uint32_t kLinkBitsPerByte = 10;  // 8N1: start, 8 data, stop
constexpr float kLinkShare = 0.9f;              // of the line for telemetry and status
constexpr float kStatusPerSecond = 1.0f;

// Why a blob's real-time settings were refused (the Ack's detail).
enum class RealTimeCheck : std::uint8_t {
  Ok = 0,
  BadPeriod = 1,      // not in [kMinSamplePeriod, kMaxSamplePeriod], or fewer clock counts than the tick needs
  BadDecimation = 2,  // not an integer in [1, kMaxDecimation]
  BadBaud = 3,        // not the baud this firmware's UART runs at
  OverBudget = 4,     // the telemetry does not fit the line at this decimation
};

inline const char* real_time_check_name(RealTimeCheck c) noexcept {
  switch (c) {
    case RealTimeCheck::Ok: return "ok";
    case RealTimeCheck::BadPeriod: return "sample period out of range";
    case RealTimeCheck::BadDecimation: return "telemetry decimation not an integer in range";
    case RealTimeCheck::BadBaud: return "link baud differs from the firmware's";
    case RealTimeCheck::OverBudget: return "telemetry does not fit the link";
  }
  return "unknown";
}

// Bytes on the wire of one telemetry frame of a controller with n states
// and m inputs, as built.
template <int N, int M>
constexpr std::size_t telemetry_wire_bytes() noexcept {
  return frame::wire_bytes(sizeof(Telemetry<N, M>));
}
constexpr std::size_t status_wire_bytes() noexcept { return frame::wire_bytes(link::Status::kBytes); }

struct LinkBudget {
  float frames_per_second = 0.0f;
  float bytes_per_second = 0.0f;           // telemetry and status
  float capacity_bytes_per_second = 0.0f;  // kLinkShare of the line
  std::uint32_t min_decimation = 0;        // the smallest decimation that fits
  bool fits = false;
};

inline LinkBudget link_budget(std::size_t frame_bytes, float period, std::uint32_t decimation,
                              std::uint32_t baud) noexcept {
  LinkBudget b;
  b.capacity_bytes_per_second = kLinkShare * static_cast<float>(baud) / static_cast<float>(kLinkBitsPerByte);
  const float status = kStatusPerSecond * static_cast<float>(status_wire_bytes());
  const float per_frame = static_cast<float>(frame_bytes);
  if (!(period > 0.0f) || decimation == 0u) return b;
  b.frames_per_second = 1.0f / (period * static_cast<float>(decimation));
  b.bytes_per_second = b.frames_per_second * per_frame + status;
  b.fits = b.bytes_per_second <= b.capacity_bytes_per_second;
  // frames/s * per_frame <= capacity - status
  const float room = b.capacity_bytes_per_second - status;
  if (room > 0.0f) {
    const float need = per_frame / (room * period);  // the decimation that just fits
    std::uint32_t d = need < 1.0f ? 1u : static_cast<std::uint32_t>(need);
    while (static_cast<float>(d) < need) ++d;
    b.min_decimation = d;
  }
  return b;
}

template <class S>
LinkBudget link_budget(const Params<S>& p) noexcept {
  return link_budget(telemetry_wire_bytes<S::n, S::m>(), p.real_time[kSamplePeriod],
                     static_cast<std::uint32_t>(p.real_time[kTelemetryDecimation]),
                     static_cast<std::uint32_t>(p.real_time[kLinkBaud]));
}

inline bool is_count(float v, float lo, float hi) noexcept {
  return v >= lo && v <= hi && static_cast<float>(static_cast<std::uint32_t>(v)) == v;
}

// `baud`: the UART's; `clock_hz`: the tick timer's clock; `min_period_counts`:
// the fewest clock counts a period may have.
template <class S>
RealTimeCheck check_real_time(const Params<S>& p, std::uint32_t baud, std::uint32_t clock_hz,
                              std::uint32_t min_period_counts) noexcept {
  const float period = p.real_time[kSamplePeriod];
  if (!(period >= kMinSamplePeriod && period <= kMaxSamplePeriod)) return RealTimeCheck::BadPeriod;
  if (period * static_cast<float>(clock_hz) < static_cast<float>(min_period_counts)) return RealTimeCheck::BadPeriod;
  if (!is_count(p.real_time[kTelemetryDecimation], 1.0f, static_cast<float>(kMaxDecimation)))
    return RealTimeCheck::BadDecimation;
  if (!is_count(p.real_time[kLinkBaud], 1.0f, 1.0e8f) || static_cast<std::uint32_t>(p.real_time[kLinkBaud]) != baud)
    return RealTimeCheck::BadBaud;
  if (!link_budget(p).fits) return RealTimeCheck::OverBudget;
  return RealTimeCheck::Ok;
}

// Clock counts of one period, rounded to the nearest.
inline std::uint32_t period_counts(float period, std::uint32_t clock_hz) noexcept {
  return static_cast<std::uint32_t>(period * static_cast<float>(clock_hz) + 0.5f);
}

}  // namespace adp::app
