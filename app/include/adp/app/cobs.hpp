// Consistent Overhead Byte Stuffing (Cheshire and Baker, 1999): rewrites a
// packet so that it holds no 0x00 byte, at a cost of one byte per 254 (and
// one), so 0x00 can end every frame on the wire and a receiver that joins
// mid-stream, or loses bytes, finds the next frame at the next 0x00.
#pragma once

#include <cstddef>
#include <cstdint>

namespace adp::app::cobs {

// Largest encoded size of `size` bytes (without the 0x00 delimiter).
constexpr std::size_t max_encoded(std::size_t size) noexcept { return size + size / 254u + 1u; }

// Encodes src[0, size) into dst (at least max_encoded(size) bytes); returns
// the encoded length. No 0x00 in the output.
inline std::size_t encode(const std::uint8_t* src, std::size_t size, std::uint8_t* dst) noexcept {
  std::size_t code_at = 0, out = 1;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < size; ++i) {
    if (src[i] == 0u) {
      dst[code_at] = code;
      code_at = out++;
      code = 1;
    } else {
      dst[out++] = src[i];
      if (++code == 0xFFu) {
        dst[code_at] = code;
        code_at = out++;
        code = 1;
      }
    }
  }
  dst[code_at] = code;
  return out;
}

// Decodes src[0, size) (no delimiter) into dst (at least `size` bytes; may
// be src itself); returns the decoded length, or -1 if src holds a 0x00 or
// a code that runs past its end.
inline long decode(const std::uint8_t* src, std::size_t size, std::uint8_t* dst) noexcept {
  std::size_t in = 0, out = 0;
  while (in < size) {
    const std::uint8_t code = src[in++];
    if (code == 0u || in + code - 1u > size) return -1;
    for (std::uint8_t k = 1; k < code; ++k) {
      const std::uint8_t b = src[in++];
      if (b == 0u) return -1;
      dst[out++] = b;
    }
    if (code != 0xFFu && in < size) dst[out++] = 0u;
  }
  return static_cast<long>(out);
}

}  // namespace adp::app::cobs
