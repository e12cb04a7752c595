// Fault codes and the latched, prioritised fault manager.
//
// Each tick the monitors raise a bit mask; the manager keeps the
// highest-priority fault (lowest code) latched until no fault has been raised
// for `clear_ticks` consecutive ticks. BadParams is fatal: it clears only on
// a reset (a new successful init). All updates are selects, not branches, so
// the manager costs the same every tick.
#pragma once

#include <cstdint>

namespace adp {

enum class FaultCode : std::uint8_t {
  None = 0,
  BadParams = 1,        // blob failed validation: never arms (fatal)
  NonFiniteState = 2,   // NaN or Inf in the measured state
  OutOfEnvelope = 3,    // state outside the trained envelope
  SensorSpike = 4,      // one-tick jump larger than the model allows
  StuckSensor = 5,      // bit-identical readings while commanding
  ModelResidual = 6,    // measured state far from the model's prediction
  DeadlineMiss = 7,     // previous tick took longer than its budget
  AdaptationLimit = 8,  // a dead-zone estimate kept pushing against the edge of its range
                        // (adaptive controllers only, adaptation.hpp)
};

constexpr std::uint32_t fault_bit(FaultCode c) noexcept {
  return c == FaultCode::None ? 0u : (1u << (static_cast<unsigned>(c) - 1u));
}

const char* fault_name(FaultCode c) noexcept;

struct FaultManager {
  std::uint32_t active = 0;       // FaultCode of the latched fault, 0 if none
  std::uint32_t since = 0;        // tick at which it was latched
  std::uint32_t quiet_ticks = 0;  // consecutive ticks with nothing raised

  // Lowest set bit's code (1-based), 0 for an empty mask.
  static std::uint32_t highest_priority(std::uint32_t mask) noexcept {
    return static_cast<std::uint32_t>(__builtin_ffs(static_cast<int>(mask)));
  }

  // c ? a : b on integers, as masks (no branch whatever the compiler does).
  static std::uint32_t pick(bool c, std::uint32_t a, std::uint32_t b) noexcept {
    return b ^ ((a ^ b) & (0u - static_cast<std::uint32_t>(c)));
  }

  void update(std::uint32_t raised, std::uint32_t tick, std::uint32_t clear_ticks) noexcept {
    const std::uint32_t top = highest_priority(raised);
    const bool fatal = active == static_cast<std::uint32_t>(FaultCode::BadParams);
    // A newly raised fault replaces the latched one if it ranks higher.
    const bool replace = (top != 0u) & ((active == 0u) | (top < active));
    quiet_ticks = pick(raised != 0u, 0u, quiet_ticks + 1u);
    const bool cleared = !fatal & (active != 0u) & (quiet_ticks >= clear_ticks);
    since = pick(replace, tick, since);
    active = pick(replace, top, pick(cleared, 0u, active));
  }

  // Latches a fault raised outside the tick (the real-time application's
  // deadline checks) the way update() does, without counting a tick: the
  // quiet count restarts, nothing clears.
  void raise(std::uint32_t raised, std::uint32_t tick) noexcept {
    const std::uint32_t top = highest_priority(raised);
    const bool replace = (top != 0u) & ((active == 0u) | (top < active));
    quiet_ticks = pick(raised != 0u, 0u, quiet_ticks);
    since = pick(replace, tick, since);
    active = pick(replace, top, active);
  }

  bool holding() const noexcept { return active != 0u; }
};

}  // namespace adp
