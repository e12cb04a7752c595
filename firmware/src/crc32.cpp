#include "adp/blob_layout.hpp"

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

}  // namespace adp::blob
