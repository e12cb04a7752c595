# Iterative HDP (value iteration) on the identified model: the seed paper's
# equations (12)-(16) and (28)-(29). Learns from identified networks only.
add_library(adp_hdp STATIC src/hdp.cpp)
target_include_directories(adp_hdp PUBLIC include)
target_link_libraries(adp_hdp PUBLIC adp_trainer Eigen3::Eigen)
target_compile_options(adp_hdp PRIVATE -Wall -Wextra -Werror)
target_link_libraries(adp_test_deps INTERFACE adp_hdp)
