# Ground truth for `adp verify`: V*(x0) by trajectory optimisation on the
# true simulated plant, policy and zero-control costs, grids and eta.
add_library(adp_verify STATIC
  src/optimal.cpp
  src/costs.cpp
  src/grid.cpp
  src/utility.cpp
  src/dead_zone_problem.cpp
)
target_include_directories(adp_verify PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(adp_verify PUBLIC adp_sim Eigen3::Eigen PRIVATE adp_format)
target_compile_options(adp_verify PRIVATE -Wall -Wextra -Werror)
target_link_libraries(adp_test_deps INTERFACE adp_verify)
