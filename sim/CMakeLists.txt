# The simulated world: plants, true dead-zones, the host HAL backend and the
# lockstep SIL loop. Double precision. Never linked into firmware images.
file(GLOB ADP_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(adp_sim STATIC ${ADP_SIM_SOURCES})
target_include_directories(adp_sim PUBLIC include)
# adp_format (tools/lib/format): numbers in messages, defined after sim/.
target_link_libraries(adp_sim PUBLIC Eigen3::Eigen adp_firmware PRIVATE adp_format)
target_compile_options(adp_sim PRIVATE -Wall -Wextra)
