// Memory a reset leaves as it was (the board's RETAINED region of
// memory.ld): no ELF segment loads it, the startup does not zero it, so it
// keeps its contents across a watchdog or software reset, as a real part's
// flash and its no-init RAM do. At power-on QEMU starts it zeroed.
//
//   param_flash()   the emulated NOR flash of the parameter slots
//   reset_record()  what the firmware wants to know after a reset: why it
//                   happened, how many there were (a checked magic word
//                   tells a record from power-on memory)
#pragma once

#include <cstddef>
#include <cstdint>

extern "C" {
extern std::uint8_t __adp_param_flash_start[];
extern std::uint8_t __adp_param_flash_size[];
extern std::uint8_t __adp_param_flash_sector[];
extern std::uint8_t __adp_reset_record_start[];
extern std::uint8_t __adp_reset_record_size[];
}

namespace adp::hal::cortex_m::retained {

inline std::uint8_t* param_flash() noexcept { return __adp_param_flash_start; }
// Linker symbols' addresses carry the sizes.
inline std::size_t param_flash_size() noexcept { return reinterpret_cast<std::uintptr_t>(__adp_param_flash_size); }
inline std::size_t param_flash_sector() noexcept { return reinterpret_cast<std::uintptr_t>(__adp_param_flash_sector); }

// Why the part last reset, as recorded by the firmware before it happened.
enum class ResetCause : std::uint32_t {
  PowerOn = 0,   // no record: the memory was never written
  Watchdog = 1,  // the watchdog's NMI ran before the reset
  Software = 2,  // the firmware asked for it (AIRCR.SYSRESETREQ)
  PowerCut = 3,  // a simulated power cut in the flash driver
  Unknown = 4,   // a record, but no cause written since the last boot
};

struct ResetRecord {
  static constexpr std::uint32_t kMagic = 0x52535452u;  // "RTSR"
  std::uint32_t magic;
  std::uint32_t boots;            // boots since power-on, this one included
  std::uint32_t cause;            // ResetCause of the reset that started this boot
  std::uint32_t pending_cause;    // written before a reset, moved to `cause` at boot
  std::uint32_t watchdog_resets;  // since power-on
  std::uint32_t nmi_count;        // watchdog NMIs since power-on
  std::uint32_t user[58];         // the image's own words (test phases, counters)
};
static_assert(sizeof(ResetRecord) == 256, "one fixed-size record");

inline ResetRecord& reset_record() noexcept { return *reinterpret_cast<ResetRecord*>(__adp_reset_record_start); }

// Call once at boot: starts a record at power-on, else counts the boot and
// takes the cause written before the reset. Returns the record.
inline ResetRecord& boot_record() noexcept {
  ResetRecord& r = reset_record();
  if (r.magic != ResetRecord::kMagic) {
    auto* words = reinterpret_cast<volatile std::uint32_t*>(&r);
    for (std::size_t i = 0; i < sizeof(ResetRecord) / 4; ++i) words[i] = 0u;
    r.magic = ResetRecord::kMagic;
    r.cause = static_cast<std::uint32_t>(ResetCause::PowerOn);
  } else {
    r.cause = r.pending_cause;
    if (r.cause == static_cast<std::uint32_t>(ResetCause::Watchdog)) ++r.watchdog_resets;
  }
  r.pending_cause = static_cast<std::uint32_t>(ResetCause::Unknown);
  ++r.boots;
  return r;
}

}  // namespace adp::hal::cortex_m::retained
