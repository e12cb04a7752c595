// Frames of the serial link. One frame before stuffing:
//
//   type u8 | sequence u16 | payload (0 .. max bytes) | CRC-16 u16
//
// little-endian, the CRC (crc16.hpp) over type, sequence and payload; on
// the wire the frame is COBS-encoded (cobs.hpp) and ends with one 0x00.
// The sequence counts the frames a sender sent (wrapping): a gap at the
// receiver is a frame lost on the way.
//
// The decoder takes one byte at a time, keeps at most one frame, never
// waits and never fails: a frame too long, malformed or with a bad CRC is
// counted and dropped, and decoding restarts at the next 0x00.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "adp/app/cobs.hpp"
#include "adp/app/crc16.hpp"

namespace adp::app::frame {

constexpr std::size_t kHeaderBytes = 3;  // type, sequence
constexpr std::size_t kCrcBytes = 2;

// Bytes on the wire of a frame with `payload` bytes: stuffed, delimited.
constexpr std::size_t wire_bytes(std::size_t payload) noexcept {
  return cobs::max_encoded(kHeaderBytes + payload + kCrcBytes) + 1u;
}

inline void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint16_t get_u16(const std::uint8_t* p) noexcept { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
inline std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

// Encodes one frame into out (at least wire_bytes(size) bytes, and
// `scratch` at least kHeaderBytes + size + kCrcBytes); returns the bytes to
// send, delimiter included.
inline std::size_t encode(std::uint8_t type, std::uint16_t sequence, const void* payload, std::size_t size,
                          std::uint8_t* scratch, std::uint8_t* out) noexcept {
  scratch[0] = type;
  put_u16(scratch + 1, sequence);
  if (size != 0u) std::memcpy(scratch + kHeaderBytes, payload, size);
  put_u16(scratch + kHeaderBytes + size, crc16(scratch, kHeaderBytes + size));
  const std::size_t n = cobs::encode(scratch, kHeaderBytes + size + kCrcBytes, out);
  out[n] = 0u;
  return n + 1u;
}

// Why a frame was dropped.
struct DecodeErrors {
  std::uint32_t too_long = 0;   // more bytes before the delimiter than the largest frame
  std::uint32_t malformed = 0;  // not COBS, or shorter than a header and a CRC
  std::uint32_t bad_crc = 0;
};

template <std::size_t MaxPayload>
class Decoder {
 public:
  static constexpr std::size_t kMaxPayload = MaxPayload;
  static constexpr std::size_t kMaxRaw = kHeaderBytes + MaxPayload + kCrcBytes;
  static constexpr std::size_t kMaxEncoded = cobs::max_encoded(kMaxRaw);

  // Takes one byte; true when it completed a valid frame (then type(),
  // sequence(), payload() and size() describe it until the next feed()).
  bool feed(std::uint8_t byte) noexcept {
    if (byte != 0u) {
      if (used_ < kMaxEncoded) buffer_[used_] = byte;
      if (used_ <= kMaxEncoded) ++used_;
      return false;
    }
    const std::size_t used = used_;
    used_ = 0;
    if (used == 0u) return false;  // back-to-back delimiters: nothing between
    if (used > kMaxEncoded) {
      ++errors_.too_long;
      return false;
    }
    const long n = cobs::decode(buffer_, used, buffer_);
    if (n < static_cast<long>(kHeaderBytes + kCrcBytes)) {
      ++errors_.malformed;
      return false;
    }
    const std::size_t body = static_cast<std::size_t>(n) - kCrcBytes;
    if (body - kHeaderBytes > MaxPayload) {
      ++errors_.too_long;
      return false;
    }
    if (crc16(buffer_, body) != get_u16(buffer_ + body)) {
      ++errors_.bad_crc;
      return false;
    }
    size_ = body - kHeaderBytes;
    ++frames_;
    return true;
  }

  std::uint8_t type() const noexcept { return buffer_[0]; }
  std::uint16_t sequence() const noexcept { return get_u16(buffer_ + 1); }
  const std::uint8_t* payload() const noexcept { return buffer_ + kHeaderBytes; }
  std::size_t size() const noexcept { return size_; }
  std::uint32_t frames() const noexcept { return frames_; }
  const DecodeErrors& errors() const noexcept { return errors_; }
  // Bytes of a frame begun and not yet ended by its delimiter (a stream
  // that stops there cut its last frame short).
  std::size_t pending() const noexcept { return used_; }

 private:
  std::uint8_t buffer_[kMaxEncoded] = {};
  std::size_t used_ = 0;  // kMaxEncoded + 1: this frame is too long, wait for the delimiter
  std::size_t size_ = 0;
  std::uint32_t frames_ = 0;
  DecodeErrors errors_{};
};

}  // namespace adp::app::frame
