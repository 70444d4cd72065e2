cmake_minimum_required(VERSION 3.18)
project(quadform VERSION 0.1.0 LANGUAGES CXX)

# The library is header-only: an INTERFACE target, exported for find_package(quadform).
# Warnings and sanitizers go on the tests and the bindings only, never on the exported target.

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR AND NOT SKBUILD)
  set(_quadform_top_level ON)
else()
  set(_quadform_top_level OFF)
endif()

option(QUADFORM_BUILD_TESTS "Build the GoogleTest suite" ${_quadform_top_level})
option(QUADFORM_BUILD_EXAMPLES "Build the C++ example programs in cpp/src" ${_quadform_top_level})
option(QUADFORM_BUILD_PYTHON "Build the pybind11 extension quadform._core" ${SKBUILD})
option(QUADFORM_SANITIZE "Build the tests with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QUADFORM_BUILD_BENCHMARKS "Build the Google Benchmark suite in cpp/bench" OFF)
# Each test file (and each binding file) includes the simulation and instantiates its templates again: the
# shared instantiation, not the file's own code, is most of its compile time. Compiled as a few unity groups
# (CMake's UNITY_BUILD), the test suite builds in about half the time, the extension in a quarter.
option(QUADFORM_UNITY_BUILD "Compile the tests and the bindings as unity groups" ON)

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)  # for quadform::sim only

# quadform::quadform, what every consumer needs: the headers, C++17 and Eigen (the blocks of adrc/, control/,
# plant/, comm/, formation/ use nothing else, so embedded code links only this).
add_library(quadform INTERFACE)
add_library(quadform::quadform ALIAS quadform)
target_include_directories(quadform INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(quadform INTERFACE cxx_std_17)
target_link_libraries(quadform INTERFACE Eigen3::Eigen)

# quadform::sim adds the threads of the closed-loop simulations (sim/: batches and a formation's vehicles
# step on std::thread); the umbrella header quadform/quadform.hpp includes them.
add_library(quadform_sim INTERFACE)
add_library(quadform::sim ALIAS quadform_sim)
set_target_properties(quadform_sim PROPERTIES EXPORT_NAME sim)
target_link_libraries(quadform_sim INTERFACE quadform Threads::Threads)

# Flags for the project's own compiled code (tests, examples, bindings).
add_library(quadform_warnings INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(quadform_warnings INTERFACE -Wall -Wextra -Wconversion -Wshadow -Werror)
  if(QUADFORM_SANITIZE)
    target_compile_options(quadform_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all
                                                       -fno-omit-frame-pointer)
    target_link_options(quadform_warnings INTERFACE -fsanitize=address,undefined)
  endif()
endif()

if(NOT SKBUILD)
  include(CMakePackageConfigHelpers)
  install(TARGETS quadform quadform_sim EXPORT quadformTargets)
  install(DIRECTORY cpp/include/quadform DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT quadformTargets NAMESPACE quadform:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/quadform)
  configure_package_config_file(cmake/quadformConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/quadformConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/quadform)
  # Header-only and templated: any compiler and bitness can use it.
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quadformConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quadformConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/quadformConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/quadform)
endif()

if(QUADFORM_BUILD_EXAMPLES)
  add_subdirectory(cpp/src)
endif()

if(QUADFORM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(cpp/tests)
endif()

if(QUADFORM_BUILD_BENCHMARKS)
  add_subdirectory(cpp/bench)
endif()

if(QUADFORM_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()
