// Drives each unhandled-exception path of the Cortex-M startup once, so the
// tests can see the report and the exit code (minimal runtime). One argument:
//   hardfault  UsageFault with its handler disabled: escalates to HardFault
//   divide     integer division by zero (CCR.DIV_0_TRP is set at reset)
//   busfault   load from an address nothing decodes
//   overflow   unbounded recursion into the MPU guard below the thread stack
//   exit7      returns 7 from main
#include <cstdint>
#include <cstring>

#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/registers.hpp"

namespace {

namespace reg = adp::hal::cortex_m::reg;

volatile std::uint32_t g_sink = 0;
// Deeper than any stack: the guard stops the recursion long before.
volatile std::uint32_t g_depth_limit = 0xFFFFFFFFu;

// The frame is read after the call, so the recursion cannot become a loop.
[[gnu::noipa]] std::uint32_t recurse(std::uint32_t depth) {
  if (depth == g_depth_limit) return 0;
  volatile std::uint32_t frame[64];
  for (std::uint32_t i = 0; i < 64; ++i) frame[i] = depth + i;
  const std::uint32_t deeper = recurse(depth + 1);
  return frame[depth % 64] ^ deeper;
}

}  // namespace

int main(int argc, char** argv) {
  adp::hal::cortex_m::Console out;
  if (argc != 2) {
    out.put("usage: target_faults hardfault|divide|busfault|overflow|exit7\n");
    return 2;
  }
  const char* what = argv[1];
  out.put("target_faults: ").put(what).put('\n');
  out.flush();
  if (std::strcmp(what, "hardfault") == 0) {
    reg::word(reg::kScbShcsr) = reg::word(reg::kScbShcsr) & ~(7u << 16);
    asm volatile("dsb\n\tisb\n\tudf #0" ::: "memory");
  } else if (std::strcmp(what, "divide") == 0) {
    volatile std::uint32_t zero = 0;
    g_sink = 100u / zero;
  } else if (std::strcmp(what, "busfault") == 0) {
    g_sink = reg::word(0x30000000u);
  } else if (std::strcmp(what, "overflow") == 0) {
    g_sink = recurse(0);
  } else if (std::strcmp(what, "exit7") == 0) {
    return 7;
  } else {
    out.put("unknown fault '").put(what).put("'\n");
    return 2;
  }
  out.put("no fault was raised\n");
  return 3;
}
