# The controller firmware: header-only templates (networks, activations, the
# dead-zone inverse table, the blob reader, the controller tick) plus a small
# compiled core. Built unchanged for the host and for arm-none-eabi.
#
# adp_firmware_strict carries the flags every firmware translation unit is
# built with: no exceptions, no RTTI, no double promotion, warnings as errors.
add_library(adp_firmware_strict INTERFACE)
target_compile_options(adp_firmware_strict INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wdouble-promotion -Wshadow -Werror -fno-exceptions -fno-rtti>)

add_library(adp_firmware STATIC
  src/blob.cpp
  src/names.cpp
  src/instantiate.cpp
)
target_include_directories(adp_firmware PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(adp_firmware PUBLIC adp_hal_interface PRIVATE $<BUILD_INTERFACE:adp_firmware_strict>)
target_compile_features(adp_firmware PUBLIC cxx_std_17)
# The name a consumer links, the same through find_package(adp) and add_subdirectory.
set_target_properties(adp_firmware PROPERTIES EXPORT_NAME firmware)
add_library(adp::firmware ALIAS adp_firmware)
