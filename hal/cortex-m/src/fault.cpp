// Report of an exception nobody handles (Default_Handler in startup.S):
// which one, where it happened, the fault status registers, then exit with
// code 128 + exception number (HardFault 131, MemManage 132, BusFault 133,
// UsageFault 134, IRQ n: 144 + n, modulo 256 as hosts truncate it).
#include <cstdint>

#include "adp/hal/cortex_m/console.hpp"
#include "adp/hal/cortex_m/registers.hpp"
#include "adp/hal/cortex_m/semihosting.hpp"

extern "C" {
extern std::uint32_t __adp_handler_stack_bottom[];
extern std::uint32_t __adp_handler_stack_top[];
extern std::uint32_t __adp_stack_bottom[];
extern std::uint32_t __adp_stack_top[];
extern std::uint32_t __adp_stack_guard[];
extern std::uint32_t __adp_stack_guard_end[];
}

namespace {

using adp::hal::cortex_m::Console;
namespace reg = adp::hal::cortex_m::reg;

const char* exception_name(std::uint32_t number) noexcept {
  switch (number) {
    case 0: return "thread mode";
    case 1: return "Reset";
    case 2: return "NMI";
    case 3: return "HardFault";
    case 4: return "MemManage";
    case 5: return "BusFault";
    case 6: return "UsageFault";
    case 11: return "SVCall";
    case 12: return "DebugMonitor";
    case 14: return "PendSV";
    case 15: return "SysTick";
    default: return number >= 16 ? "IRQ" : "reserved exception";
  }
}

bool in_range(std::uint32_t a, const std::uint32_t* lo, const std::uint32_t* hi) noexcept {
  return a >= reinterpret_cast<std::uint32_t>(lo) && a < reinterpret_cast<std::uint32_t>(hi);
}

}  // namespace

extern "C" [[noreturn]] void adp_fault_report(const std::uint32_t* frame, std::uint32_t ipsr,
                                              std::uint32_t exc_return) noexcept {
  const std::uint32_t number = ipsr & 0x1FFu;
  // Armv6-M: no status registers, read as 0 here (and not printed).
  const std::uint32_t cfsr = reg::kFaultStatus ? reg::word(reg::kScbCfsr) : 0u;
  const std::uint32_t hfsr = reg::kFaultStatus ? reg::word(reg::kScbHfsr) : 0u;
  const std::uint32_t mmfar = reg::kFaultStatus ? reg::word(reg::kScbMmfar) : 0u;
  const std::uint32_t bfar = reg::kFaultStatus ? reg::word(reg::kScbBfar) : 0u;
  const std::uint32_t sp = reinterpret_cast<std::uint32_t>(frame);

  // MSTKERR / STKERR: exception entry could not stack (the guard, or past
  // RAM); or a data access faulted inside the guard.
  const bool mmarvalid = (cfsr & (1u << 7)) != 0u;
  const bool stacking_failed = (cfsr & (1u << 4)) != 0u || (cfsr & (1u << 12)) != 0u;
  const bool stack_overflow = stacking_failed ||
                              (mmarvalid && in_range(mmfar, __adp_stack_guard, __adp_stack_guard_end)) ||
                              in_range(sp, __adp_stack_guard, __adp_stack_guard_end);
  // EXC_RETURN bit 2: the frame went to the thread stack (PSP), else to the
  // handler stack (MSP).
  const bool on_thread_stack = (exc_return & 4u) != 0u;
  const std::uint32_t* lo = on_thread_stack ? __adp_stack_bottom : __adp_handler_stack_bottom;
  const std::uint32_t* hi = on_thread_stack ? __adp_stack_top : __adp_handler_stack_top;

  Console out;
  out.put("fault: ").put(exception_name(number));
  if (number >= 16) out.put(' ').put_uint(number - 16u);
  out.put(" (exception ").put_uint(number).put(")");
  if (stack_overflow) out.put(on_thread_stack ? ": thread stack overflow" : ": handler stack overflow");
  out.put('\n');
  // The stacked frame r0-r3, r12, lr, pc, xpsr, if it was stacked and lies
  // inside the stack it went to.
  const bool frame_ok = !stacking_failed && (sp & 3u) == 0u && sp >= reinterpret_cast<std::uint32_t>(lo) &&
                        sp + 32u <= reinterpret_cast<std::uint32_t>(hi);
  if (frame_ok) {
    out.put("  pc=").put_hex(frame[6]).put(" lr=").put_hex(frame[5]).put(" xpsr=").put_hex(frame[7]).put('\n');
  } else {
    out.put("  stacked frame not readable, sp=").put_hex(sp).put('\n');
  }
  if (reg::kFaultStatus) {
    out.put("  cfsr=").put_hex(cfsr).put(" hfsr=").put_hex(hfsr);
  } else {
    out.put(' ');
  }
  if (mmarvalid) out.put(" mmfar=").put_hex(mmfar);
  if ((cfsr & (1u << 15)) != 0u) out.put(" bfar=").put_hex(bfar);
  out.put(" exc_return=").put_hex(exc_return).put('\n');
  out.flush();
  adp::hal::cortex_m::semihosting::exit(static_cast<int>((128u + number) & 0xFFu));
}
