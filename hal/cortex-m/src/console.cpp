#include "adp/hal/cortex_m/console.hpp"

#include "adp/hal/cortex_m/semihosting.hpp"

namespace adp::hal::cortex_m {

void Console::flush() noexcept {
  if (used_ == 0) return;
  buffer_[used_] = '\0';
  semihosting::write0(buffer_);
  used_ = 0;
}

Console& Console::put(char c) noexcept {
  // SYS_WRITE0 stops at NUL: a NUL byte cannot be sent and is dropped.
  if (c == '\0') return *this;
  buffer_[used_++] = c;
  if (c == '\n' || used_ == kCapacity) flush();
  return *this;
}

Console& Console::put(const char* text) noexcept {
  if (text == nullptr) return put("(null)");
  while (*text != '\0') put(*text++);
  return *this;
}

Console& Console::put_uint(std::uint32_t value) noexcept {
  char digits[10];
  int count = 0;
  do {
    digits[count++] = static_cast<char>('0' + value % 10u);
    value /= 10u;
  } while (value != 0u);
  while (count > 0) put(digits[--count]);
  return *this;
}

Console& Console::put_int(std::int32_t value) noexcept {
  if (value < 0) {
    put('-');
    // Two's complement magnitude, also right for INT32_MIN.
    return put_uint(0u - static_cast<std::uint32_t>(value));
  }
  return put_uint(static_cast<std::uint32_t>(value));
}

Console& Console::put_hex(std::uint32_t value) noexcept {
  put("0x");
  for (int shift = 28; shift >= 0; shift -= 4) {
    const unsigned nibble = (value >> shift) & 0xFu;
    put(static_cast<char>(nibble < 10u ? '0' + nibble : 'a' + (nibble - 10u)));
  }
  return *this;
}

Console& Console::put_sci(float value, int digits) noexcept {
  digits = digits < 1 ? 1 : (digits > 7 ? 7 : digits);
  if (value != value) return put("nan");
  if (value < 0.0f) {
    put('-');
    value = -value;
  }
  if (value > 3.402823466e38f) return put("inf");
  if (value == 0.0f) return put("0");
  int exponent = 0;
  while (value >= 10.0f) {
    value *= 0.1f;
    ++exponent;
  }
  while (value < 1.0f) {
    value *= 10.0f;
    --exponent;
  }
  std::uint32_t scale = 1;
  for (int i = 1; i < digits; ++i) scale *= 10u;
  std::uint32_t mantissa = static_cast<std::uint32_t>(value * static_cast<float>(scale) + 0.5f);
  if (mantissa >= 10u * scale) {
    mantissa /= 10u;
    ++exponent;
  }
  put(static_cast<char>('0' + mantissa / scale));
  if (digits > 1) {
    put('.');
    for (std::uint32_t s = scale / 10u; s >= 1u; s /= 10u) put(static_cast<char>('0' + (mantissa / s) % 10u));
  }
  put('e');
  put(exponent < 0 ? '-' : '+');
  const int e = exponent < 0 ? -exponent : exponent;
  if (e < 10) put('0');
  return put_uint(static_cast<std::uint32_t>(e));
}

}  // namespace adp::hal::cortex_m
