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

# Vehicles in SIMD lanes with AVX2 and FMA (bench_lanes_avx2.cpp): its own executable, so that the library's
# inline functions are never compiled for two instruction sets in one program. x86-64 with GCC or Clang only.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mavx2 -mfma" QUADFORM_HAS_AVX2_FLAGS)
if(QUADFORM_HAS_AVX2_FLAGS AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  add_executable(quadform_bench_lanes_avx2 bench_lanes_avx2.cpp)
  target_link_libraries(quadform_bench_lanes_avx2 PRIVATE quadform::sim benchmark::benchmark)
  target_compile_definitions(quadform_bench_lanes_avx2 PRIVATE NDEBUG)
  target_compile_options(quadform_bench_lanes_avx2 PRIVATE -O3 -mavx2 -mfma -Wall -Wextra)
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
