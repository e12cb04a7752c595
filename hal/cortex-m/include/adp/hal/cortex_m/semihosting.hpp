// Arm semihosting ("Semihosting for AArch32 and AArch64", version 2): the
// core executes BKPT 0xAB with an operation number in r0 and a parameter
// block address in r1; the debugger, or QEMU with -semihosting-config
// enable=on, performs the operation on the host and returns in r0.
//
// This is the whole host interface of a minimal image: console output,
// the command line, reading host files, and the exit code. No libc.
#pragma once

#include <cstddef>
#include <cstdint>

namespace adp::hal::cortex_m::semihosting {

enum class Op : std::uint32_t {
  Open = 0x01,
  Close = 0x02,
  WriteC = 0x03,
  Write0 = 0x04,
  Write = 0x05,
  Read = 0x06,
  Flen = 0x0C,
  GetCmdline = 0x15,
  Exit = 0x18,
  ExitExtended = 0x20,
};

// One semihosting call; r0 is returned.
inline std::uint32_t call(Op op, const void* block) noexcept {
  std::uint32_t result;
  asm volatile(
      "mov r0, %1\n\t"
      "mov r1, %2\n\t"
      "bkpt 0xAB\n\t"
      "mov %0, r0"
      : "=r"(result)
      : "r"(static_cast<std::uint32_t>(op)), "r"(block)
      : "r0", "r1", "memory");
  return result;
}

// SYS_OPEN modes (ISO C fopen modes by index).
enum class Mode : std::uint32_t { Read = 0, ReadBinary = 1, Write = 4, WriteBinary = 5, Append = 8 };

// Returns a host handle, or -1.
std::int32_t open(const char* path, Mode mode) noexcept;
// Returns the number of bytes read (a short count at end of file), or -1.
std::int32_t read(std::int32_t handle, void* buffer, std::size_t size) noexcept;
// Returns the file length in bytes, or -1.
std::int32_t file_length(std::int32_t handle) noexcept;
void close(std::int32_t handle) noexcept;

// Writes a NUL-terminated string to the host console (SYS_WRITE0).
void write0(const char* text) noexcept;

// The command line the image was started with (QEMU: the `arg=` values of
// -semihosting-config joined by spaces, or the -kernel file and -append).
// Writes a NUL-terminated string into buffer and returns its length, or -1
// if there is none or it does not fit.
std::int32_t command_line(char* buffer, std::size_t size) noexcept;

// Ends the program with an exit code: SYS_EXIT_EXTENDED where the host
// reports it in ":semihosting-features", else SYS_EXIT with
// ApplicationExit (code 0) or RunTimeErrorUnknown (any other code).
[[noreturn]] void exit(int code) noexcept;

}  // namespace adp::hal::cortex_m::semihosting
