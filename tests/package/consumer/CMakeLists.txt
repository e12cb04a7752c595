# An outside project that uses the controller firmware, the two ways
# docs/porting.md shows (tests/package/package_test.py builds it both ways):
#
#   -DADP_CONSUME=package       find_package(adp) from an installed package
#                               (cmake --install <adp build> --prefix P, then
#                               -DCMAKE_PREFIX_PATH=P)
#   -DADP_CONSUME=subdirectory  add_subdirectory(<adp source>) with
#                               -DADP_SOURCE_DIR=<adp source>
#
# Either way it links adp::firmware and adp::image_minimal into one image,
# with the parameters baked from the params_example1.hpp that `adp export`
# wrote into ADP_PARAMS_DIR.
cmake_minimum_required(VERSION 3.25)
project(adp_consumer LANGUAGES C CXX)

set(ADP_CONSUME package CACHE STRING "How to get adp: package or subdirectory")
set(ADP_PARAMS_DIR "" CACHE PATH "Folder holding the generated params_example1.hpp")
if(NOT EXISTS "${ADP_PARAMS_DIR}/params_example1.hpp")
  message(FATAL_ERROR "ADP_PARAMS_DIR=${ADP_PARAMS_DIR} holds no params_example1.hpp (adp export writes it)")
endif()

if(ADP_CONSUME STREQUAL "package")
  find_package(adp 0.1 REQUIRED)
elseif(ADP_CONSUME STREQUAL "subdirectory")
  add_subdirectory(${ADP_SOURCE_DIR} adp)
else()
  message(FATAL_ERROR "ADP_CONSUME=${ADP_CONSUME}: package or subdirectory")
endif()

add_executable(controller main.cpp)
set_target_properties(controller PROPERTIES SUFFIX ".elf")
target_include_directories(controller PRIVATE ${ADP_PARAMS_DIR})
target_compile_options(controller PRIVATE -Wall -Wextra -Werror)
target_link_libraries(controller PRIVATE adp::firmware adp::image_minimal)
