# Google Benchmark suite of quadform (scripts/bench.sh builds and runs it). Configure the top-level project
# with -DQUADFORM_BUILD_BENCHMARKS=ON. Optimised, without -march, so the numbers hold for any x86-64 (or other)
# machine the binary could run on.
find_package(benchmark REQUIRED)

add_executable(quadform_bench bench_main.cpp)
target_link_libraries(quadform_bench PRIVATE quadform::sim benchmark::benchmark_main)
target_compile_definitions(quadform_bench PRIVATE NDEBUG)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(quadform_bench PRIVATE -O3 -Wall -Wextra)
endif()

# The closed loops of one vehicle as a plain program for valgrind to count their floating-point work
# (scripts/flops.sh builds it by name; not in `all`, not part of CI). Scalar: no vectoriser, no Eigen
# packets, so that each double operation is one scalar instruction.
add_executable(quadform_flop_count EXCLUDE_FROM_ALL flop_count.cpp)
target_link_libraries(quadform_flop_count PRIVATE quadform::sim)
target_compile_definitions(quadform_flop_count PRIVATE NDEBUG EIGEN_DONT_VECTORIZE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(quadform_flop_count PRIVATE -O2 -fno-tree-vectorize -g -Wall -Wextra)
endif()
