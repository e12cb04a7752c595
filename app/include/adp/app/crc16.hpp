// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final
// xor; check value 0x29B1 for "123456789"), the frame check of the serial
// link. Four bits at a time from a 16-entry table: 32 bytes of flash.
#pragma once

#include <cstddef>
#include <cstdint>

namespace adp::app {

constexpr std::uint16_t kCrc16Init = 0xFFFFu;

constexpr std::uint16_t crc16_step(std::uint16_t crc, std::uint8_t byte) noexcept {
  constexpr std::uint16_t table[16] = {0x0000, 0x1021, 0x2042, 0x3063, 0x4084, 0x50A5, 0x60C6, 0x70E7,
                                       0x8108, 0x9129, 0xA14A, 0xB16B, 0xC18C, 0xD1AD, 0xE1CE, 0xF1EF};
  crc = static_cast<std::uint16_t>((crc << 4) ^ table[((crc >> 12) ^ (byte >> 4)) & 0xFu]);
  crc = static_cast<std::uint16_t>((crc << 4) ^ table[((crc >> 12) ^ (byte & 0xFu)) & 0xFu]);
  return crc;
}

constexpr std::uint16_t crc16(const std::uint8_t* data, std::size_t size, std::uint16_t crc = kCrc16Init) noexcept {
  for (std::size_t i = 0; i < size; ++i) crc = crc16_step(crc, data[i]);
  return crc;
}

}  // namespace adp::app
