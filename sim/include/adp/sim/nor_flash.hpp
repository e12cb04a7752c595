// The host model of the parameter flash: the emulated NOR of
// hal/emulated_nor.hpp (the same code and layout the MPS2 boards run) over
// host memory, with a power supply that stays off after a cut until
// power_on(). A power-loss campaign (tests/test_power_loss.cpp) arms a cut
// at every operation of an update, reboots, and checks what boots.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "adp/hal/emulated_nor.hpp"

namespace adp::sim {

class NorFlashModel {
 public:
  struct Supply {
    bool on = true;
    std::uint32_t cuts = 0;
    bool powered() const noexcept { return on; }
    void cut() noexcept {
      on = false;
      ++cuts;
    }
  };
  using Device = hal::EmulatedNor<Supply>;

  // The MPS2 boards' geometry: two slots of 16 KiB in 4 KiB sectors, pages
  // of 256 bytes. Power-on contents: erased (0xFF), as a part leaves the
  // factory.
  static constexpr hal::NorGeometry kMps2{2, 16384, 4096, 256};

  explicit NorFlashModel(const hal::NorGeometry& g = kMps2, std::uint8_t fill = 0xFF)
      : memory_(g.slots * g.slot_bytes, fill), device_(memory_.data(), g, supply_) {}
  NorFlashModel(const NorFlashModel&) = delete;
  NorFlashModel& operator=(const NorFlashModel&) = delete;

  Device& device() noexcept { return device_; }
  bool powered() const noexcept { return supply_.on; }
  void power_on() noexcept { supply_.on = true; }
  std::uint32_t cuts() const noexcept { return supply_.cuts; }
  // The raw memory (to flip a bit, or to copy a state).
  std::vector<std::uint8_t>& memory() noexcept { return memory_; }

 private:
  std::vector<std::uint8_t> memory_;
  Supply supply_{};
  Device device_;
};

}  // namespace adp::sim
