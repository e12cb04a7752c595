# Host tools: the host libraries (tools/lib), the adp CLI (tools/cli) and
# the Python scripts it runs (tools/python).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# Everything a host test may link against.
add_library(adp_test_deps INTERFACE)
target_link_libraries(adp_test_deps INTERFACE adp_firmware adp_sim Eigen3::Eigen)

# Host libraries (tools/lib), then the CLI that links them.
foreach(lib format files blob trainer verify hdp)
  add_subdirectory(lib/${lib})
endforeach()
add_subdirectory(cli)

# The Python scripts the CLI runs (figures), copied into the build tree
# beside the adp executable (build/<preset>/tools/python), where it finds
# them; an install puts them in share/adp/python.
foreach(script plot.py)
  configure_file(python/${script} ${PROJECT_BINARY_DIR}/tools/python/${script} COPYONLY)
endforeach()

install(TARGETS adp RUNTIME DESTINATION bin)
install(FILES python/plot.py DESTINATION share/adp/python)
