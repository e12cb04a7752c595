// A slot store (interfaces.hpp) over plain memory with the semantics of NOR
// flash, and power cuts in the middle of any operation. One model for the
// host (sim/include/adp/sim/nor_flash.hpp owns the memory and plays the
// power supply) and the MPS2 boards (the RETAINED region of memory.ld, cut
// by a system reset): the same layout, byte for byte.
//
//   erase    one sector of a slot to 0xFF
//   program  new = old & data, word by word (a program only clears bits),
//            then read back: false if a bit that `data` wants 1 was 0
// Every erase and program is one operation, counted. arm_cut(at, tear)
// tears operation `at` (0-based, counted from the arming): it does part of
// its work, as a real part losing power would, then calls the power
// supply's cut(), which on a target resets the part and on the host turns
// every later operation into a refused no-op until the model powers up.
// `tear` says how far the torn operation got:
//   kTearNone      nothing changed
//   kTearComplete  all of it (power lost just after)
//   any other t    words [0, t % W) done (W words in the operation), word
//                  t % W partly: some of the bits it would change, chosen
//                  by a hash of t, changed; the rest untouched
//
// PowerSupply: `bool powered() const noexcept` and `void cut() noexcept`.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "adp/hal/interfaces.hpp"

namespace adp::hal {

struct NorGeometry {
  std::size_t slots;
  std::size_t slot_bytes;    // a whole number of sectors
  std::size_t sector_bytes;  // a multiple of 4
  std::size_t page_bytes;    // largest program, a multiple of 4
};

template <class PowerSupply>
class EmulatedNor {
 public:
  static constexpr std::uint32_t kTearNone = 0u;
  static constexpr std::uint32_t kTearComplete = 0xFFFFFFFFu;
  static constexpr std::uint32_t kNoCut = 0xFFFFFFFFu;

  EmulatedNor(std::uint8_t* memory, const NorGeometry& geometry, PowerSupply& power) noexcept
      : memory_(memory), geometry_(geometry), power_(power) {}

  // The slot store shape (interfaces.hpp).
  std::size_t slot_count() const noexcept { return geometry_.slots; }
  std::size_t slot_bytes() const noexcept { return geometry_.slot_bytes; }
  std::size_t sector_bytes() const noexcept { return geometry_.sector_bytes; }
  std::size_t page_bytes() const noexcept { return geometry_.page_bytes; }
  ParamView read(std::size_t slot) const noexcept {
    if (slot >= geometry_.slots) return ParamView{nullptr, 0};
    return ParamView{memory_ + slot * geometry_.slot_bytes, geometry_.slot_bytes};
  }

  bool erase(std::size_t slot, std::size_t sector) noexcept {
    if (!power_.powered() || slot >= geometry_.slots || sector >= geometry_.slot_bytes / geometry_.sector_bytes)
      return false;
    std::uint8_t* at = memory_ + slot * geometry_.slot_bytes + sector * geometry_.sector_bytes;
    const std::size_t words = geometry_.sector_bytes / 4u;
    std::uint32_t tear = 0;
    const bool torn = next_operation(tear);
    const std::size_t done = torn ? words_done(tear, words) : words;
    for (std::size_t i = 0; i < done; ++i) store(at, i, 0xFFFFFFFFu);
    if (torn) {
      if (tear != kTearNone && tear != kTearComplete) store(at, done, load(at, done) | partial_mask(tear));
      power_.cut();
      return false;
    }
    return true;
  }

  bool program(std::size_t slot, std::size_t offset, const std::uint8_t* data, std::size_t n) noexcept {
    if (!power_.powered() || slot >= geometry_.slots || data == nullptr || n == 0u || n > geometry_.page_bytes ||
        offset % 4u != 0u || n % 4u != 0u || offset > geometry_.slot_bytes || n > geometry_.slot_bytes - offset)
      return false;
    std::uint8_t* at = memory_ + slot * geometry_.slot_bytes + offset;
    const std::size_t words = n / 4u;
    std::uint32_t tear = 0;
    const bool torn = next_operation(tear);
    const std::size_t done = torn ? words_done(tear, words) : words;
    for (std::size_t i = 0; i < done; ++i) store(at, i, load(at, i) & load(data, i));
    if (torn) {
      if (tear != kTearNone && tear != kTearComplete) {
        // Some of the bits this word would clear are cleared.
        const std::uint32_t old = load(at, done);
        const std::uint32_t clears = old & ~load(data, done);
        store(at, done, old & ~(clears & partial_mask(tear)));
      }
      power_.cut();
      return false;
    }
    return std::memcmp(at, data, n) == 0;
  }

  // Power-cut injection.
  void arm_cut(std::uint32_t at, std::uint32_t tear) noexcept {
    cut_at_ = at;
    tear_ = tear;
    operations_ = 0;
  }
  void disarm_cut() noexcept { cut_at_ = kNoCut; }
  // Operations since construction or the last arm_cut().
  std::uint32_t operations() const noexcept { return operations_; }

 private:
  static std::uint32_t load(const std::uint8_t* p, std::size_t word) noexcept {
    std::uint32_t v;
    std::memcpy(&v, p + 4u * word, 4);
    return v;
  }
  static void store(std::uint8_t* p, std::size_t word, std::uint32_t v) noexcept { std::memcpy(p + 4u * word, &v, 4); }

  bool next_operation(std::uint32_t& tear) noexcept {
    const bool torn = operations_ == cut_at_;
    ++operations_;
    tear = tear_;
    return torn;
  }
  static std::size_t words_done(std::uint32_t tear, std::size_t words) noexcept {
    if (tear == kTearNone) return 0;
    if (tear == kTearComplete) return words;
    return tear % words;
  }
  // A fixed mix of t's bits (xorshift32), never empty.
  static std::uint32_t partial_mask(std::uint32_t t) noexcept {
    std::uint32_t x = t * 2654435761u + 0x9E3779B9u;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return x == 0u ? 1u : x;
  }

  std::uint8_t* memory_;
  NorGeometry geometry_;
  PowerSupply& power_;
  std::uint32_t operations_ = 0;
  std::uint32_t cut_at_ = kNoCut;
  std::uint32_t tear_ = kTearNone;
};

}  // namespace adp::hal
