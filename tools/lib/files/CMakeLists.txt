# Whole-or-nothing file output for every host program (the adp CLI, the
# benchmarks): one transactional writer, target locks, bounded reads and the
# cleanup on SIGINT/SIGTERM/SIGHUP.
find_package(Threads REQUIRED)
add_library(adp_files STATIC src/files.cpp)
target_include_directories(adp_files PUBLIC include)
target_link_libraries(adp_files PUBLIC Threads::Threads)
target_compile_options(adp_files PRIVATE -Wall -Wextra -Werror)
target_link_libraries(adp_test_deps INTERFACE adp_files)
