#include "adp/hal/cortex_m/semihosting.hpp"

namespace adp::hal::cortex_m::semihosting {

namespace {

constexpr std::uint32_t kApplicationExit = 0x20026u;      // ADP_Stopped_ApplicationExit
constexpr std::uint32_t kRunTimeErrorUnknown = 0x20023u;  // ADP_Stopped_RunTimeErrorUnknown

std::size_t length_of(const char* s) noexcept {
  std::size_t n = 0;
  while (s[n] != '\0') ++n;
  return n;
}

// ":semihosting-features": the magic "SHFB" and then feature bytes; bit 0 of
// the first is SYS_EXIT_EXTENDED.
bool exit_extended_supported() noexcept {
  const std::int32_t h = open(":semihosting-features", Mode::ReadBinary);
  if (h < 0) return false;
  std::uint8_t bytes[5] = {};
  const bool ok = file_length(h) >= 5 && read(h, bytes, sizeof bytes) == 5;
  close(h);
  return ok && bytes[0] == 'S' && bytes[1] == 'H' && bytes[2] == 'F' && bytes[3] == 'B' && (bytes[4] & 1u) != 0;
}

}  // namespace

std::int32_t open(const char* path, Mode mode) noexcept {
  const std::uint32_t block[3] = {reinterpret_cast<std::uint32_t>(path), static_cast<std::uint32_t>(mode),
                                  static_cast<std::uint32_t>(length_of(path))};
  return static_cast<std::int32_t>(call(Op::Open, block));
}

std::int32_t read(std::int32_t handle, void* buffer, std::size_t size) noexcept {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), reinterpret_cast<std::uint32_t>(buffer),
                                  static_cast<std::uint32_t>(size)};
  // SYS_READ returns the number of bytes NOT read.
  const std::uint32_t left = call(Op::Read, block);
  if (left > size) return -1;
  return static_cast<std::int32_t>(size - left);
}

std::int32_t file_length(std::int32_t handle) noexcept {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  return static_cast<std::int32_t>(call(Op::Flen, block));
}

void close(std::int32_t handle) noexcept {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  call(Op::Close, block);
}

void write0(const char* text) noexcept { call(Op::Write0, text); }

std::int32_t command_line(char* buffer, std::size_t size) noexcept {
  if (buffer == nullptr || size == 0) return -1;
  std::uint32_t block[2] = {reinterpret_cast<std::uint32_t>(buffer), static_cast<std::uint32_t>(size)};
  if (call(Op::GetCmdline, block) != 0) return -1;
  // The host writes the length actually used back into the block.
  if (block[1] >= size) return -1;
  buffer[block[1]] = '\0';
  return static_cast<std::int32_t>(block[1]);
}

void exit(int code) noexcept {
  if (exit_extended_supported()) {
    const std::uint32_t block[2] = {kApplicationExit, static_cast<std::uint32_t>(code)};
    call(Op::ExitExtended, block);
  } else {
    // On AArch32 SYS_EXIT takes the reason itself in r1, not a block.
    const std::uint32_t reason = code == 0 ? kApplicationExit : kRunTimeErrorUnknown;
    call(Op::Exit, reinterpret_cast<const void*>(reason));
  }
  // A host that ignores the request: stop here rather than run on.
  for (;;) asm volatile("wfi");
}

}  // namespace adp::hal::cortex_m::semihosting
