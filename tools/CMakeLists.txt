# Host tools: libraries of the trainer and the adp CLI.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# Everything a host test may link against.
add_library(adp_test_deps INTERFACE)
target_link_libraries(adp_test_deps INTERFACE adp_firmware adp_sim Eigen3::Eigen)

foreach(lib blob trainer verify hdp cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt)
    add_subdirectory(${lib})
  endif()
endforeach()
