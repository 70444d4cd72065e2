// Many independent runs on a pool of threads. Each run is deterministic and owns all its state, so the results
// are identical whatever the number of threads or the order in which the runs are taken.
#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include "quadform/sim/formation_sim.hpp"
#include "quadform/sim/tracking_sim.hpp"

namespace quadform {

/// Number of threads to use for `requested` (0: all hardware threads), never more than `jobs`, at least 1.
inline unsigned batch_threads(unsigned requested, std::size_t jobs) {
  unsigned n = requested ? requested : std::max(1u, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(n, jobs)));
}

/// Calls `job(i)` for i in [0, n) on `threads` threads (0: all); each index exactly once.
template <typename Job>
void parallel_for(std::size_t n, unsigned threads, const Job& job) {
  const unsigned t = batch_threads(threads, n);
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) job(i);
  };
  if (t == 1) {
    worker();
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(t - 1);
  for (unsigned i = 0; i + 1 < t; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

/// Simulation 1 for every scenario (each must validate), in parallel.
template <typename Scalar>
std::vector<TrackingRecord<Scalar>> simulate_tracking_batch(const std::vector<TrackingScenario<Scalar>>& scenarios,
                                                            unsigned threads = 0) {
  std::vector<TrackingRecord<Scalar>> out(scenarios.size());
  parallel_for(scenarios.size(), threads, [&](std::size_t i) { out[i] = simulate_tracking(scenarios[i]); });
  return out;
}

/// Simulation 2 for every scenario (each must validate), in parallel.
template <typename Scalar>
std::vector<FormationRecord<Scalar>> simulate_formation_batch(
    const std::vector<FormationScenario<Scalar>>& scenarios, unsigned threads = 0) {
  std::vector<FormationRecord<Scalar>> out(scenarios.size());
  parallel_for(scenarios.size(), threads, [&](std::size_t i) { out[i] = simulate_formation(scenarios[i]); });
  return out;
}

}  // namespace quadform
