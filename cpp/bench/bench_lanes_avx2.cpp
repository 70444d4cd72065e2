// quadform_bench_lanes_avx2: BM_SwarmLanes and the formation in lanes (lanes_bench.hpp) built with -mavx2
// -mfma, so that Lanes<4> and Lanes<8> step in 4-wide AVX instructions (the default build has SSE2's 2-wide
// ones). Its own executable: see lanes_bench.hpp. On a core without AVX2 and FMA it says so and runs nothing.
#include <cstdio>

#include "lanes_bench.hpp"

int main(int argc, char** argv) {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
    std::printf("quadform_bench_lanes_avx2: this core has no AVX2 and FMA; nothing run\n");
    return 0;
  }
#endif
  benchmark::RegisterBenchmark("BM_SwarmLanesAvx2", quadform_bench::swarm_lanes)
      ->ArgNames({"vehicles", "lanes"})
      ->ArgsProduct({{10000}, {1, 4, 8}})
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_SwarmInLanesAvx2", quadform_bench::formation_in_lanes)
      ->ArgNames({"vehicles", "threads", "lanes"})
      ->ArgsProduct({{10000}, {1, 2}, {4, 8}})
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
