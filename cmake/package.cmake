# The firmware as a package for other projects (docs/porting.md):
#
#   cmake --install build/<preset> --prefix <dir>
#
# installs the firmware and HAL headers (include/adp/...), their static
# libraries and, for a Cortex-M part, the startup and runtime objects and
# the linker scripts of the board it was built for, with an exported target
# set and a package config, so that another CMake project built with the
# same part's flags writes
#
#   find_package(adp 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE adp::firmware adp::image_minimal)
#
# A package is built for one part (ADP_TARGET, its ADP_CPU_FLAGS) and, on a
# Cortex-M part, one board (ADP_BOARD); the config refuses a consumer whose
# compiler flags lack the part's.
include(CMakePackageConfigHelpers)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/firmware/include/ ${PROJECT_SOURCE_DIR}/hal/include/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS adp_firmware adp_hal_interface EXPORT adpTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The Cortex-M backend installs its own part (hal/cortex-m/CMakeLists.txt).

install(EXPORT adpTargets NAMESPACE adp:: DESTINATION ${ADP_INSTALL_CMAKEDIR})

if(NOT DEFINED ADP_CPU_FLAGS)
  set(ADP_CPU_FLAGS "")
endif()
if(NOT DEFINED ADP_BOARD)
  set(ADP_BOARD "")
endif()
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/adpConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/adpConfig.cmake
  INSTALL_DESTINATION ${ADP_INSTALL_CMAKEDIR})
# 0.x: a consumer asking for 0.1 takes 0.1.y only. The part is checked by
# its flags in adpConfig.cmake (which names it), not by the pointer size.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/adpConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/adpConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/adpConfigVersion.cmake
  DESTINATION ${ADP_INSTALL_CMAKEDIR})
