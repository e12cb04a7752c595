// Runtime of an image with newlib and its semihosting syscalls (librdimon):
// stdio on the host console, fopen on host files, a bounded heap.
//
// newlib's own crt0 (_start) is not used: it asks the host for the heap and
// stack with SYS_HEAPINFO and moves the stack pointer there (under QEMU, to
// the top of the board's 16 MiB "system memory"), away from the stack the
// linker script reserves and the MPU guards. This entry does the rest of
// what crt0 does: semihosting file handles, constructors, argc/argv, and
// exit() (which flushes stdio and reports the code).
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "adp/hal/cortex_m/runtime.hpp"

extern "C" {
void initialise_monitor_handles();
extern char __adp_heap_start[];
extern char __adp_heap_end[];
}

extern "C" int adp_runtime_init() noexcept {
  initialise_monitor_handles();
  adp::hal::cortex_m::runtime::run_constructors();
  return adp::hal::cortex_m::runtime::load_arguments();
}

extern "C" void adp_runtime_exit(int code) noexcept { std::exit(code); }

// exit() runs .fini_array through newlib's __libc_fini_array, which then
// calls _fini; crtn.o, which would define it, is not linked.
extern "C" void _fini() noexcept {}

// The heap is exactly the linker script's .heap region; librdimon's weak
// _sbrk would instead grow up to the stack pointer, which lies below it.
extern "C" void* _sbrk(std::ptrdiff_t increment) noexcept {
  // Addresses as integers: the region's ends are two linker symbols.
  static std::uintptr_t top = reinterpret_cast<std::uintptr_t>(__adp_heap_start);
  const auto start = static_cast<std::ptrdiff_t>(reinterpret_cast<std::uintptr_t>(__adp_heap_start));
  const auto end = static_cast<std::ptrdiff_t>(reinterpret_cast<std::uintptr_t>(__adp_heap_end));
  const auto now = static_cast<std::ptrdiff_t>(top);
  if (increment > end - now || increment < start - now) {
    errno = ENOMEM;
    return reinterpret_cast<void*>(-1);
  }
  const std::uintptr_t previous = top;
  top = static_cast<std::uintptr_t>(now + increment);
  return reinterpret_cast<void*>(previous);
}
