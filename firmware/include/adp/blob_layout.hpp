// The parameter blob's binary layout, shared by the firmware reader and the
// host writer (adp export, tools/lib/blob) so there is one definition of
// the format.
//
//   offset 0   header (24 bytes, little-endian):
//              u32 magic "ADPZ", u16 version, u16 header_bytes,
//              u32 total_bytes (header + payload + CRC),
//              u16 n_states, u16 m_inputs, u16 action_hidden,
//              u16 critic_hidden, u16 model_hidden, u16 lut_points
//   offset 24  payload: float32 sections in the order of enum Section,
//              each section_size() floats long
//   then       provenance, kProvenanceBytes: which config and settings the
//              host exported the blob from (u64 settings hash, little-endian,
//              then the config name, UTF-8, NUL-padded). The firmware
//              carries it under the CRC and never parses it; the host tools
//              refuse a blob whose settings differ from their config's.
//   last 4     u32 CRC-32 (IEEE 802.3, reflected, poly 0xEDB88320) of every
//              byte before it
//
// Versions: docs/blob-format.md.
#pragma once

#include <cstddef>
#include <cstdint>

namespace adp::blob {

constexpr std::uint32_t kMagic = 0x5A504441u;  // "ADPZ" read little-endian
// 2: CriticOutOffset; 3: provenance; 4: RealTime; 5: Adaptation (docs/blob-format.md)
constexpr std::uint16_t kVersion = 5;
constexpr std::uint16_t kHeaderBytes = 24;
constexpr std::size_t kProvenanceBytes = 72;      // 8 (settings hash) + kProvenanceNameBytes
constexpr std::size_t kProvenanceNameBytes = 64;  // the config name, at most 63 bytes and a NUL
constexpr std::size_t kCrcBytes = 4;

struct Dims {
  std::uint16_t n_states;
  std::uint16_t m_inputs;
  std::uint16_t action_hidden;
  std::uint16_t critic_hidden;
  std::uint16_t model_hidden;
  std::uint16_t lut_points;  // table nodes per side of the dead band, per input
};

// Payload sections, in blob order.
enum class Section : std::uint16_t {
  StateOffset,      // [n]  network input normalisation: (x - offset) * scale
  StateScale,       // [n]
  EnvelopeMin,      // [n]  state envelope: outside it the controller faults
  EnvelopeMax,      // [n]
  OutputMin,        // [m]  actuator-output range u covered by the inverse table
  OutputMax,        // [m]
  ActionOutOffset,  // [m]  u = offset + scale * action(x)
  ActionOutScale,   // [m]
  CommandMin,       // [m]  command limits v
  CommandMax,       // [m]
  CommandNeutral,   // [m]  safe command, inside the dead band
  Gamma,            // [1]  discount factor of the running cost
  Q,                // [n*n] state weight, row-major
  R,                // [m*m] input weight, row-major (W tables use its diagonal)
  ActionW1,         // [ha*n]
  ActionB1,         // [ha]
  ActionW2,         // [m*ha]
  ActionB2,         // [m]
  CriticW1,         // [hc*n]
  CriticB1,         // [hc]
  CriticW2,         // [hc]
  CriticB2,         // [1]
  CriticOutScale,   // [1]  V = scale * (logistic(z) - offset)
  CriticOutOffset,  // [1]  the logistic's value that means V = 0, in [0, 1)
  ModelInOffset,    // [n+m] model input normalisation of (x, u)
  ModelInScale,     // [n+m]
  ModelW1,          // [hm*(n+m)]
  ModelB1,          // [hm]
  ModelW2,          // [n*hm]
  ModelB2,          // [n]
  ModelOutOffset,   // [n]  x_next = x + offset + scale * model(x, u)
  ModelOutScale,    // [n]
  LutVPos,          // [m*L] command v at u = +i * OutputMax/(L-1); node 0 is b_r
  LutVNeg,          // [m*L] command v at u = -i * -OutputMin/(L-1); node 0 is b_l
  LutWPos,          // [m*L] W(u) = 2 R_jj int_0^u Phi^-1(s) ds at the same nodes
  LutWNeg,          // [m*L]
  ResidualLimit,    // [n]  model-residual fault threshold per state
  SpikeLimit,       // [n]  largest believable one-tick change per state
  BiasLimit,        // [n]  limit on the filtered residual (persistent model mismatch)
  MonitorTicks,     // [5]  residual persistence, fault clear, stuck window, tick budget, bias window
  FaultReportOnly,  // [1]  fault_bit() mask of faults reported without holding the safe state
  RealTime,         // [3]  sample period (s), telemetry decimation (ticks per frame), link baud (bit/s)
  Adaptation,       // [4+8m] the online dead-zone estimator (adaptation.hpp): enabled (0 or 1),
                    //      forgetting, covariance, edge ticks; then per input: gain min, max
                    //      (left side), gain min, max (right side), shift min, max (left),
                    //      shift min, max (right), the shifts in command units
  Count
};

constexpr std::size_t kSectionCount = static_cast<std::size_t>(Section::Count);

constexpr std::size_t section_size(Section s, const Dims& d) noexcept {
  const std::size_t n = d.n_states, m = d.m_inputs, ha = d.action_hidden, hc = d.critic_hidden, hm = d.model_hidden,
                    L = d.lut_points;
  switch (s) {
    case Section::StateOffset:
    case Section::StateScale:
    case Section::EnvelopeMin:
    case Section::EnvelopeMax:
    case Section::ModelB2:
    case Section::ModelOutOffset:
    case Section::ModelOutScale:
    case Section::ResidualLimit:
    case Section::SpikeLimit:
    case Section::BiasLimit: return n;
    case Section::OutputMin:
    case Section::OutputMax:
    case Section::ActionOutOffset:
    case Section::ActionOutScale:
    case Section::CommandMin:
    case Section::CommandMax:
    case Section::CommandNeutral:
    case Section::ActionB2: return m;
    case Section::Gamma:
    case Section::CriticB2:
    case Section::CriticOutScale:
    case Section::CriticOutOffset:
    case Section::FaultReportOnly: return 1;
    case Section::Q: return n * n;
    case Section::R: return m * m;
    case Section::ActionW1: return ha * n;
    case Section::ActionB1: return ha;
    case Section::ActionW2: return m * ha;
    case Section::CriticW1: return hc * n;
    case Section::CriticB1:
    case Section::CriticW2: return hc;
    case Section::ModelInOffset:
    case Section::ModelInScale: return n + m;
    case Section::ModelW1: return hm * (n + m);
    case Section::ModelB1: return hm;
    case Section::ModelW2: return n * hm;
    case Section::LutVPos:
    case Section::LutVNeg:
    case Section::LutWPos:
    case Section::LutWNeg: return m * L;
    case Section::MonitorTicks: return 5;
    case Section::RealTime: return 3;
    case Section::Adaptation: return 4 + 8 * m;
    case Section::Count: return 0;
  }
  return 0;
}

constexpr std::size_t payload_floats(const Dims& d) noexcept {
  std::size_t total = 0;
  for (std::size_t i = 0; i < kSectionCount; ++i) total += section_size(static_cast<Section>(i), d);
  return total;
}

// Where section s begins in a blob of dims d, in bytes from the start.
constexpr std::size_t section_offset(Section s, const Dims& d) noexcept {
  std::size_t floats = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(s); ++i) floats += section_size(static_cast<Section>(i), d);
  return kHeaderBytes + 4 * floats;
}

constexpr std::size_t total_bytes(const Dims& d) noexcept {
  return kHeaderBytes + 4 * payload_floats(d) + kProvenanceBytes + kCrcBytes;
}

// Why a blob was refused. Stable numeric values: they appear in telemetry.
enum class Status : std::uint8_t {
  Ok = 0,
  TooShort = 1,
  BadMagic = 2,
  BadVersion = 3,
  BadHeaderSize = 4,
  BadLength = 5,
  ShapeMismatch = 6,
  BadCrc = 7,
  NonFinite = 8,
  BadRange = 9,         // limits, envelope or scales inconsistent
  NotMonotone = 10,     // inverse table is not monotone / dead band malformed
  NotLoaded = 11,       // no blob given yet
  NotQuantisable = 12,  // a network does not fit the fixed-point backend's format (fixed_mlp.hpp)
};

const char* status_name(Status s) noexcept;

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept;

}  // namespace adp::blob
