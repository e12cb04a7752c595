// Two parameter slots (A/B) in NOR flash that survive a power cut at any
// flash operation, over the HAL's slot store (interfaces.hpp).
//
// A slot: a 32-byte header, then the payload (a parameter blob).
//
//   offset  0  commit word     kCommit; programmed last, erased first
//           4  magic "ADPS"
//           8  sequence        larger (modulo 2^32) is newer
//          12  length          payload bytes
//          16  payload CRC-32  (IEEE, the blob's own CRC function)
//          20  header CRC-32   of bytes 4..19
//          24  reserved        0xFFFFFFFF
//   offset 32  payload
//
// Writing a slot: erase every sector (the header's first, which undoes the
// commit word at once), program the payload, program header bytes 4..23,
// then the commit word. A cut before the commit word is whole leaves the
// slot uncommitted: a torn program has cleared only some of the bits it
// would clear, a torn erase set some of them, and either way the word is a
// bit-superset of kCommit but not kCommit. Only the slot not running is
// ever written, so the running parameters stay valid whatever happens to
// the other one. Boot takes the committed slot with intact CRCs and the
// newest sequence; a slot that was committed but no longer checks (a
// flipped bit) and is newer, or of unknown age, is reported as a fallback.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "adp/blob_layout.hpp"
#include "adp/hal/interfaces.hpp"

namespace adp::app {

enum class SlotState : std::uint8_t {
  Empty = 0,       // erased: every header byte 0xFF
  Incomplete = 1,  // no commit word: never finished (or never erased)
  Corrupt = 2,     // committed, but a CRC fails (a bit changed since)
  Valid = 3,       // committed and both CRCs hold
};

const char* slot_state_name(SlotState s) noexcept;

struct SlotInfo {
  SlotState state = SlotState::Empty;
  bool sequence_known = false;  // the header CRC holds (Valid, or Corrupt in the payload only)
  std::uint32_t sequence = 0;
  std::uint32_t length = 0;
};

// a newer than b, modulo 2^32.
constexpr bool newer(std::uint32_t a, std::uint32_t b) noexcept { return static_cast<std::int32_t>(a - b) > 0; }

template <class Flash>
class SlotStore {
  static_assert(hal::is_slot_store<Flash>::value, "Flash must have the slot store shape of hal/interfaces.hpp");

 public:
  static constexpr std::uint32_t kMagic = 0x53504441u;   // "ADPS" read little-endian
  static constexpr std::uint32_t kCommit = 0x434F4D4Du;  // "MMOC"
  static constexpr std::size_t kHeaderBytes = 32;
  static constexpr std::size_t kSlots = 2;

  explicit SlotStore(Flash& flash) noexcept : flash_(flash) {}

  Flash& flash() noexcept { return flash_; }
  std::size_t capacity() const noexcept { return flash_.slot_bytes() - kHeaderBytes; }

  SlotInfo inspect(std::size_t slot) const noexcept {
    SlotInfo info;
    const hal::ParamView v = flash_.read(slot);
    if (v.data == nullptr || v.size < kHeaderBytes) return info;
    const std::uint8_t* h = v.data;
    bool erased = true;
    for (std::size_t i = 0; i < kHeaderBytes; ++i) erased = erased && h[i] == 0xFFu;
    if (erased) return info;
    const bool header = word(h, 4) == kMagic && blob::crc32(h + 4, 16) == word(h, 20);
    const std::uint32_t commit = word(h, 0);
    // Not kCommit but every bit of it still there: a commit that never
    // finished (or an erase that did not). A word missing a bit of kCommit
    // was committed and changed since.
    const bool unfinished = commit != kCommit && (commit & kCommit) == kCommit;
    if (unfinished || (commit != kCommit && !header)) {
      info.state = SlotState::Incomplete;
      return info;
    }
    info.state = SlotState::Corrupt;
    if (!header) return info;
    info.sequence_known = true;
    info.sequence = word(h, 8);
    info.length = word(h, 12);
    if (commit != kCommit || info.length > capacity() || blob::crc32(h + kHeaderBytes, info.length) != word(h, 16))
      return info;
    info.state = SlotState::Valid;
    return info;
  }

  // The slots to boot from, newest first.
  struct Selection {
    SlotInfo slots[kSlots];
    int order[kSlots] = {-1, -1};  // valid slots by descending sequence; -1 past the last
    int candidates = 0;
    // A slot committed later than the newest valid one (or of unknown age)
    // no longer checks: the boot falls back.
    bool fell_back = false;
  };

  Selection select() const noexcept {
    Selection s;
    for (std::size_t i = 0; i < kSlots; ++i) s.slots[i] = inspect(i);
    for (std::size_t i = 0; i < kSlots; ++i) {
      if (s.slots[i].state != SlotState::Valid) continue;
      s.order[s.candidates++] = static_cast<int>(i);
    }
    if (s.candidates == 2 && newer(s.slots[1].sequence, s.slots[0].sequence)) {
      s.order[0] = 1;
      s.order[1] = 0;
    }
    for (std::size_t i = 0; i < kSlots; ++i) {
      const SlotInfo& c = s.slots[i];
      if (c.state != SlotState::Corrupt) continue;
      s.fell_back =
          s.fell_back || s.candidates == 0 || !c.sequence_known || newer(c.sequence, s.slots[s.order[0]].sequence);
    }
    return s;
  }

  // The sequence a new slot takes: one past every sequence in use.
  std::uint32_t next_sequence() const noexcept {
    std::uint32_t next = 1;
    for (std::size_t i = 0; i < kSlots; ++i) {
      const SlotInfo c = inspect(i);
      if (c.sequence_known && !newer(next, c.sequence)) next = c.sequence + 1u;
    }
    return next == 0u ? 1u : next;
  }

  hal::ParamView payload(std::size_t slot) const noexcept {
    const hal::ParamView v = flash_.read(slot);
    const SlotInfo c = inspect(slot);
    if (v.data == nullptr || c.state != SlotState::Valid) return hal::ParamView{nullptr, 0};
    return hal::ParamView{v.data + kHeaderBytes, c.length};
  }
  // The payload bytes as written so far, checked or not (an update in progress).
  const std::uint8_t* raw_payload(std::size_t slot) const noexcept {
    const hal::ParamView v = flash_.read(slot);
    return v.data == nullptr ? nullptr : v.data + kHeaderBytes;
  }

  // Writing: erase, write the payload in order, commit.
  bool erase(std::size_t slot) noexcept {
    const std::size_t sectors = flash_.slot_bytes() / flash_.sector_bytes();
    // The header's sector first: from the first operation on, the slot is
    // no longer committed.
    for (std::size_t k = 0; k < sectors; ++k)
      if (!flash_.erase(slot, k)) return false;
    return true;
  }
  // Payload bytes [offset, offset + n), n at most page_bytes(); a length not
  // a multiple of 4 is padded with 0xFF (which programs nothing).
  bool write(std::size_t slot, std::size_t offset, const std::uint8_t* data, std::size_t n) noexcept {
    if (offset % 4u != 0u || n == 0u || n > flash_.page_bytes() || offset > capacity() || n > capacity() - offset)
      return false;
    std::uint8_t page[kMaxPage];
    if (n > sizeof page) return false;
    const std::size_t padded = (n + 3u) & ~std::size_t{3};
    std::memcpy(page, data, n);
    std::memset(page + n, 0xFF, padded - n);
    return flash_.program(slot, kHeaderBytes + offset, page, padded);
  }
  // Header then commit word: two operations.
  bool commit(std::size_t slot, std::uint32_t sequence, std::uint32_t length) noexcept {
    if (length > capacity()) return false;
    std::uint8_t h[20];
    put(h, 0, kMagic);
    put(h, 4, sequence);
    put(h, 8, length);
    put(h, 12, blob::crc32(raw_payload(slot), length));
    put(h, 16, blob::crc32(h, 16));
    if (!flash_.program(slot, 4, h, sizeof h)) return false;
    std::uint8_t c[4];
    put(c, 0, kCommit);
    return flash_.program(slot, 0, c, sizeof c);
  }

  static constexpr std::size_t kMaxPage = 256;

 private:
  static std::uint32_t word(const std::uint8_t* p, std::size_t at) noexcept {
    return static_cast<std::uint32_t>(p[at]) | (static_cast<std::uint32_t>(p[at + 1]) << 8) |
           (static_cast<std::uint32_t>(p[at + 2]) << 16) | (static_cast<std::uint32_t>(p[at + 3]) << 24);
  }
  static void put(std::uint8_t* p, std::size_t at, std::uint32_t v) noexcept {
    for (int i = 0; i < 4; ++i) p[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  }

  Flash& flash_;
};

inline const char* slot_state_name(SlotState s) noexcept {
  switch (s) {
    case SlotState::Empty: return "empty";
    case SlotState::Incomplete: return "incomplete";
    case SlotState::Corrupt: return "corrupt";
    case SlotState::Valid: return "valid";
  }
  return "unknown";
}

}  // namespace adp::app
