// Runtime of a minimal image: no libc I/O, no heap (see runtime.hpp).
#include "adp/hal/cortex_m/runtime.hpp"
#include "adp/hal/cortex_m/semihosting.hpp"

extern "C" int adp_runtime_init() noexcept {
  adp::hal::cortex_m::runtime::run_constructors();
  return adp::hal::cortex_m::runtime::load_arguments();
}

extern "C" void adp_runtime_exit(int code) noexcept { adp::hal::cortex_m::semihosting::exit(code); }

// Static destructors are never run (main's return ends the program).
extern "C" int __aeabi_atexit(void*, void (*)(void*), void*) noexcept { return 0; }
