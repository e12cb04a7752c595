# The trainer's numerics (double precision): runtime-shaped networks, their
# least-squares optimisers, and identification of the dead-zone and the plant
# model from an input/output log. Learns from data alone: nothing here may
# depend on sim/.
add_library(adp_trainer STATIC
  src/network.cpp
  src/optimise.cpp
  src/breakpoints.cpp
  src/dead_zone.cpp
  src/identify.cpp)
target_include_directories(adp_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(adp_trainer PUBLIC Eigen3::Eigen PRIVATE adp_format)
target_compile_options(adp_trainer PRIVATE -Wall -Wextra -Werror)
target_link_libraries(adp_test_deps INTERFACE adp_trainer)
