// Arm MPS2 + AN386 (Cortex-M4F): the peripherals the real-time
// application uses, from the MPS2 images' common CMSDK map
// (adp/hal/cmsdk/mps2.hpp; QEMU's mps2-an386 maps them so, checked by
// target_qemu_facts).
#pragma once

#include "adp/hal/cmsdk/mps2.hpp"

namespace adp::hal::board {

constexpr const char* kName = "mps2-an386";
using namespace adp::hal::cmsdk::mps2;  // NOLINT(google-build-using-namespace): the board is this map

}  // namespace adp::hal::board
