find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(quadform_tests
  test_adrc.cpp
  test_plant.cpp
  test_control.cpp
  test_sim.cpp
  test_formation.cpp
  test_robustness.cpp
  test_truth.cpp
  test_hostile.cpp
  test_swarm.cpp
  test_lanes.cpp
  test_configure.cpp)
# Every template for float and double: a compile check (and a float hover), the most expensive file to build.
# The sanitizer build leaves it out: it would instrument a second copy of everything the double tests already run.
if(NOT QUADFORM_SANITIZE)
  target_sources(quadform_tests PRIVATE test_instantiation.cpp)
endif()
target_link_libraries(quadform_tests PRIVATE quadform::sim quadform_warnings GTest::gtest_main)
# Two unity groups of about equal compile time (one per core of a small CI machine), by each file's measured
# cost when compiled alone. A file left out of both groups still builds, on its own.
if(QUADFORM_UNITY_BUILD)
  set_target_properties(quadform_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(test_adrc.cpp test_plant.cpp test_control.cpp test_sim.cpp test_formation.cpp
    test_robustness.cpp test_configure.cpp PROPERTIES UNITY_GROUP blocks_and_formation)
  set_source_files_properties(test_truth.cpp test_hostile.cpp test_swarm.cpp test_lanes.cpp test_instantiation.cpp
    PROPERTIES UNITY_GROUP truth_hostile_swarm)
endif()
gtest_discover_tests(quadform_tests DISCOVERY_TIMEOUT 60)

# Its own executable: it replaces the global operator new and builds Eigen with EIGEN_RUNTIME_NO_MALLOC.
add_executable(quadform_no_allocation_tests test_no_allocation.cpp)
target_link_libraries(quadform_no_allocation_tests PRIVATE quadform::sim quadform_warnings GTest::gtest_main)
gtest_discover_tests(quadform_no_allocation_tests DISCOVERY_TIMEOUT 60)

# The lanes' tests again, built with -mavx2 -mfma (Lanes<4> and Lanes<8> then step in AVX instructions, the
# default build's in SSE2); on a core without AVX2 and FMA every test skips. Not in the sanitizer build.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mavx2 -mfma" QUADFORM_TESTS_HAVE_AVX2)
if(QUADFORM_TESTS_HAVE_AVX2 AND NOT QUADFORM_SANITIZE AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  add_executable(quadform_lanes_avx2_tests test_lanes.cpp)
  target_link_libraries(quadform_lanes_avx2_tests PRIVATE quadform::sim quadform_warnings GTest::gtest_main)
  target_compile_options(quadform_lanes_avx2_tests PRIVATE -mavx2 -mfma)
  gtest_discover_tests(quadform_lanes_avx2_tests TEST_PREFIX "avx2." DISCOVERY_TIMEOUT 60)
endif()

# An outside project must be able to find_package(quadform) from an installed copy and build against it.
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_check
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check_install.cmake)
