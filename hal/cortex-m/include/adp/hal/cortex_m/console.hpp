// Line-buffered text output over semihosting (SYS_WRITE0), with the few
// number formats a test or fault report needs. No printf, no libc, no heap;
// floats are formatted in float arithmetic (about 6 significant digits).
#pragma once

#include <cstddef>
#include <cstdint>

namespace adp::hal::cortex_m {

class Console {
 public:
  Console() noexcept = default;
  Console(const Console&) = delete;
  Console& operator=(const Console&) = delete;
  ~Console() { flush(); }

  Console& put(char c) noexcept;
  Console& put(const char* text) noexcept;
  Console& put_uint(std::uint32_t value) noexcept;
  Console& put_int(std::int32_t value) noexcept;
  Console& put_hex(std::uint32_t value) noexcept;  // 0x%08x
  // Scientific notation with `digits` significant digits (1..7): 9.61e-05.
  Console& put_sci(float value, int digits = 3) noexcept;
  // Sends what is buffered; a '\n' or a full buffer also flushes.
  void flush() noexcept;

 private:
  static constexpr std::size_t kCapacity = 128;
  char buffer_[kCapacity + 1] = {};
  std::size_t used_ = 0;
};

}  // namespace adp::hal::cortex_m
