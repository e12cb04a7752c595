#include <cstring>

#include "adp/blob_layout.hpp"
#include "adp/blob_reader.hpp"

namespace adp::blob {

// Bitwise CRC-32 (IEEE): a 1 KiB table is not worth its flash for a check run
// once at boot.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

bool read_floats(const std::uint8_t* p, float* dst, int count) noexcept {
  bool finite = true;
  for (int i = 0; i < count; ++i, p += 4) {
    const std::uint32_t bits = read_u32(p);
    std::memcpy(&dst[i], &bits, sizeof(float));
    finite = finite && detail::is_finite(dst[i]);
  }
  return finite;
}

}  // namespace adp::blob
