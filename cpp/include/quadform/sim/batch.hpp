// Many independent runs on a pool of threads. Each run is deterministic and owns all its state, so the results
// are identical whatever the number of threads or the order in which the runs are taken.
#pragma once

#include <algorithm>
#include <atomic>
#include <limits>
#include <thread>
#include <vector>

#include "quadform/sim/formation_sim.hpp"
#include "quadform/sim/tracking_metrics.hpp"
#include "quadform/sim/tracking_sim.hpp"

namespace quadform {

/// Number of threads to use for `requested` (0: all hardware threads), never more than `jobs`, at least 1.
inline unsigned batch_threads(unsigned requested, std::size_t jobs) {
  unsigned n = requested ? requested : std::max(1u, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(n, jobs)));
}

/// Calls `job(local, i)` for i in [0, n) on `threads` threads (0: all); each index exactly once. Each thread
/// makes its own `local = make_local()` first and keeps it from one index to the next (a buffer it reuses):
/// made on the thread that uses it, no two threads' locals share a cache line.
template <typename MakeLocal, typename Job>
void parallel_for_with(std::size_t n, unsigned threads, const MakeLocal& make_local, const Job& job) {
  const unsigned t = batch_threads(threads, n);
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    auto local = make_local();
    for (std::size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) job(local, i);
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

/// Calls `job(i)` for i in [0, n) on `threads` threads (0: all); each index exactly once.
template <typename Job>
void parallel_for(std::size_t n, unsigned threads, const Job& job) {
  parallel_for_with(n, threads, [] { return 0; }, [&](int, std::size_t i) { job(i); });
}

/// What is kept of a Simulation-1 run when its time series are not: the metrics and the record's scalars.
template <typename Scalar>
struct TrackingSummary {
  TrackingMetrics<Scalar> metrics{};
  bool diverged{false};
  Scalar diverged_at{std::numeric_limits<Scalar>::quiet_NaN()};
  long saturated_steps{0};
  long rows{0};
};

/// The summary of a finished run `rec` of `sc`.
template <typename Scalar>
TrackingSummary<Scalar> summarize_tracking(const TrackingScenario<Scalar>& sc, const TrackingRecord<Scalar>& rec) {
  TrackingSummary<Scalar> out;
  out.metrics = tracking_metrics(rec, sc.plant.rotor_speed_min, sc.plant.rotor_speed_max);
  out.diverged = rec.diverged;
  out.diverged_at = rec.diverged_at;
  out.saturated_steps = rec.saturated_steps;
  out.rows = rec.rows;
  return out;
}

/// Simulation 1 for every scenario (each must validate), in parallel.
template <typename Scalar>
std::vector<TrackingRecord<Scalar>> simulate_tracking_batch(const std::vector<TrackingScenario<Scalar>>& scenarios,
                                                            unsigned threads = 0) {
  std::vector<TrackingRecord<Scalar>> out(scenarios.size());
  parallel_for(scenarios.size(), threads, [&](std::size_t i) { out[i] = simulate_tracking(scenarios[i]); });
  return out;
}

/// Simulation 1 for every scenario (each must validate), in parallel, keeping only the summaries: each thread
/// records into one buffer that it reuses from run to run, so a batch of any size allocates a record per
/// thread (not per run) and its memory stays that of one run per thread.
template <typename Scalar>
std::vector<TrackingSummary<Scalar>> summarize_tracking_batch(
    const std::vector<TrackingScenario<Scalar>>& scenarios, unsigned threads = 0) {
  std::vector<TrackingSummary<Scalar>> out(scenarios.size());
  const auto buffer = [] { return TrackingRecord<Scalar>{}; };
  parallel_for_with(scenarios.size(), threads, buffer, [&](TrackingRecord<Scalar>& rec, std::size_t i) {
    TrackingSimulation<Scalar> sim(scenarios[i]);
    if (rec.t.size() < sim.rows_needed()) rec.allocate(sim.rows_needed());
    sim.run(rec);
    out[i] = summarize_tracking(scenarios[i], rec);
  });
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
