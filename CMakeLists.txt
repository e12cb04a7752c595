cmake_minimum_required(VERSION 3.25)
project(adp_deadzone VERSION 0.1.0 LANGUAGES C CXX ASM)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ADP_TARGET is "host" for the host build (sim, tools, tests) or the
# Cortex-M part name set by the toolchain file (cortex-m4, cortex-m7, ...).
if(NOT DEFINED ADP_TARGET)
  set(ADP_TARGET host)
endif()

# Through add_subdirectory from another project, only the firmware and the
# HAL are added (targets adp::firmware, adp::hal_interface and, for a
# Cortex-M part, adp::hal_cortexm and adp::image_minimal / image_rdimon).
if(PROJECT_IS_TOP_LEVEL)
  set(adp_firmware_only_default OFF)
else()
  set(adp_firmware_only_default ON)
endif()
option(ADP_FIRMWARE_ONLY "Build only the firmware and HAL libraries (no simulator, tools or tests)"
  ${adp_firmware_only_default})

option(ADP_SANITIZE "Build the host with ASan and UBSan" OFF)
if(ADP_SANITIZE)
  # -O1: the training tests are numerical and take minutes at -O0 under ASan.
  # -g1: line tables for the sanitizers' stack traces without the full debug
  # information, which doubled the compile time of the Eigen-heavy files.
  add_compile_options(-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
set(ADP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/adp)

# The firmware and HAL interfaces build for every target.
add_subdirectory(firmware)
add_subdirectory(hal)
# cmake --install: headers, libraries and the package (find_package(adp)).
include(cmake/package.cmake)

if(ADP_FIRMWARE_ONLY)
  return()
endif()

# The real-time application over the HAL (app/CMakeLists.txt).
add_subdirectory(app)

include(CTest)
if(ADP_TARGET STREQUAL "host")
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  add_subdirectory(sim)
  add_subdirectory(tools)
  if(BUILD_TESTING)
    add_subdirectory(tests)
  endif()
else()
  # Target images (PIL loop, timing, footprint) and their QEMU tests.
  add_subdirectory(tests/target)
endif()
