# The HAL: interfaces every backend implements (header-only), and the
# Cortex-M board backends when cross-compiling.
add_library(adp_hal_interface INTERFACE)
target_include_directories(adp_hal_interface INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
set_target_properties(adp_hal_interface PROPERTIES EXPORT_NAME hal_interface)
add_library(adp::hal_interface ALIAS adp_hal_interface)

if(NOT ADP_TARGET STREQUAL "host")
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cortex-m/CMakeLists.txt)
    add_subdirectory(cortex-m)
  endif()
endif()
