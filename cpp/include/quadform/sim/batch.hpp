// Many independent runs on a pool of threads. Each run is deterministic and owns all its state, so the results
// are identical whatever the number of threads or the order in which the runs are taken.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <limits>
#include <mutex>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "quadform/sim/formation_metrics.hpp"
#include "quadform/sim/formation_sim.hpp"
#include "quadform/sim/tracking_metrics.hpp"
#include "quadform/sim/tracking_sim.hpp"

namespace quadform {

/// The most threads a batch starts, whatever is asked (each holds a record; more than the cores gain nothing).
inline constexpr unsigned kMaxBatchThreads = 64;

/// Number of threads to use for `requested` (0: all hardware threads), never more than `jobs` nor
/// kMaxBatchThreads, at least 1.
inline unsigned batch_threads(unsigned requested, std::size_t jobs) {
  unsigned n = requested ? requested : std::max(1u, std::thread::hardware_concurrency());
  n = std::min(n, kMaxBatchThreads);
  return static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(n, jobs)));
}

/// A run of a batch that failed (its memory or anything else that threw): which run and what failed.
class RunError : public std::runtime_error {
 public:
  RunError(std::size_t run, const std::string& reason)
      : std::runtime_error("run " + std::to_string(run) + ": " + reason), run_(run), reason_(reason) {}
  std::size_t run() const noexcept { return run_; }       ///< 0-based index of the run in its batch
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::size_t run_;
  std::string reason_;
};

namespace detail {
/// What the exception `e` says, for a RunError.
inline std::string reason_of(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::bad_alloc&) {
    return "out of memory (std::bad_alloc)";
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "unknown exception";
  }
}
}  // namespace detail

/// Calls `job(local, i)` for i in [0, n) on `threads` threads (0: all); each index at most once. Each thread
/// makes its own `local = make_local()` first and keeps it from one index to the next (a
/// buffer it reuses): made on the thread that uses it, no two threads' locals share a cache line.
/// Nothing escapes a thread: when a job (or a local) throws, no index above it is started, every index below
/// it still runs, and once every thread has joined RunError names the lowest index that failed and why (the
/// same run whatever the number of threads). A thread that cannot be started leaves its share to the others.
/// Once `stop` (may be null) is set no index is started any more (the caller asked to stop: Ctrl-C).
template <typename MakeLocal, typename Job>
void parallel_for_with(std::size_t n, unsigned threads, const MakeLocal& make_local, const Job& job,
                       const std::atomic<bool>* stop = nullptr) {
  const unsigned t = batch_threads(threads, n);
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> first{n};  // the lowest index that failed (n: none), and its exception, kept as is
  std::mutex mutex;
  std::exception_ptr error;
  const auto fail = [&](std::size_t i) noexcept {  // in a catch block: keeps the failure of the lowest index
    const std::lock_guard<std::mutex> lock(mutex);
    if (i < first.load()) {
      first = i;
      error = std::current_exception();
    }
  };
  const auto worker = [&]() noexcept {
    std::optional<decltype(make_local())> local;
    try {
      local.emplace(make_local());
    } catch (...) {  // charged to the run this thread would have taken first
      const std::size_t i = next.fetch_add(1);
      if (i < n) fail(i);
      return;
    }
    const auto stopped = [stop] { return stop != nullptr && stop->load(std::memory_order_relaxed); };
    for (std::size_t i = next.fetch_add(1); i < n && i < first.load() && !stopped(); i = next.fetch_add(1)) {
      try {
        job(*local, i);
      } catch (...) {
        fail(i);
      }
    }
  };
  std::vector<std::thread> pool;
  try {
    pool.reserve(t - 1);
    for (unsigned i = 0; i + 1 < t; ++i) pool.emplace_back(worker);
  } catch (const std::exception&) {  // no memory or no thread for another worker: the ones running do it all
  }
  worker();
  for (auto& th : pool) th.join();
  if (error) throw RunError(first.load(), detail::reason_of(error));
}

/// Calls `job(i)` for i in [0, n) on `threads` threads (0: all); each index exactly once.
template <typename Job>
void parallel_for(std::size_t n, unsigned threads, const Job& job, const std::atomic<bool>* stop = nullptr) {
  parallel_for_with(n, threads, [] { return 0; }, [&](int, std::size_t i) { job(i); }, stop);
}

/// What is kept of a Simulation-1 run when its time series are not: the metrics and the record's scalars.
template <typename Scalar>
struct TrackingSummary {
  TrackingMetrics<Scalar> metrics{};
  bool diverged{false};
  Scalar diverged_at{std::numeric_limits<Scalar>::quiet_NaN()};
  long saturated_steps{0};
  long gate_rejections{0}, gate_reinits{0};
  long rows{0};
  bool cancelled{false};
};

/// What is kept of a Simulation-2 run when its time series are not: the metrics and the record's scalars.
template <typename Scalar>
struct FormationSummary {
  FormationMetrics<Scalar> metrics{};
  bool diverged{false};
  Scalar diverged_at{std::numeric_limits<Scalar>::quiet_NaN()};
  int failed_leader{-1}, new_leader{-1};
  Scalar failed_at{std::numeric_limits<Scalar>::quiet_NaN()};
  long gate_rejections{0}, gate_reinits{0};
  long rows{0}, vehicles{0};
  bool cancelled{false};
};

/// The summary of a finished Simulation-1 run `rec` of `sc`.
template <typename Scalar>
TrackingSummary<Scalar> summarize(const TrackingScenario<Scalar>& sc, const TrackingRecord<Scalar>& rec) {
  TrackingSummary<Scalar> out;
  out.metrics = tracking_metrics(rec, sc.plant.rotor_speed_min, sc.plant.rotor_speed_max);
  out.diverged = rec.diverged;
  if (rec.diverged) out.diverged_at = rec.diverged_at;  // a reused record keeps an older run's value otherwise
  out.saturated_steps = rec.saturated_steps;
  out.gate_rejections = rec.gate_rejections;
  out.gate_reinits = rec.gate_reinits;
  out.rows = rec.rows;
  out.cancelled = rec.cancelled;
  return out;
}

/// The summary of a finished Simulation-2 run `rec` of `sc`.
template <typename Scalar>
FormationSummary<Scalar> summarize(const FormationScenario<Scalar>& sc, const FormationRecord<Scalar>& rec) {
  FormationSummary<Scalar> out;
  out.metrics = formation_metrics(rec, sc);
  out.diverged = rec.diverged;
  if (rec.diverged) out.diverged_at = rec.diverged_at;  // a reused record keeps an older run's values otherwise
  out.failed_leader = rec.failed_leader;
  out.new_leader = rec.new_leader;
  if (rec.failed_leader >= 0) out.failed_at = rec.failed_at;
  out.gate_rejections = rec.gate_rejections;
  out.gate_reinits = rec.gate_reinits;
  out.rows = rec.rows;
  out.vehicles = rec.vehicles;
  out.cancelled = rec.cancelled;
  return out;
}

/// One run of either simulation with its whole record (simulate_tracking, simulate_formation).
/// `threads`: the threads that share one run's vehicles (a formation's; one vehicle has nothing to share), as
/// batch_threads (0: all hardware threads; at most one per vehicle).
template <typename Scalar>
TrackingRecord<Scalar> simulate(const TrackingScenario<Scalar>& sc, const std::atomic<bool>* stop = nullptr,
                                unsigned /*threads*/ = 1) {
  return simulate_tracking(sc, stop);
}
template <typename Scalar>
FormationRecord<Scalar> simulate(const FormationScenario<Scalar>& sc, const std::atomic<bool>* stop = nullptr,
                                 unsigned threads = 1) {
  return simulate_formation(sc, stop, batch_threads(threads, sc.vehicles.size()));
}

namespace detail {
template <typename Scalar>
TrackingSimulation<Scalar> simulation_for(const TrackingScenario<Scalar>&);  // declared for its type only
template <typename Scalar>
FormationSimulation<Scalar> simulation_for(const FormationScenario<Scalar>&);
}  // namespace detail

/// The closed loop that runs a scenario: TrackingSimulation or FormationSimulation.
template <typename Scenario>
using SimulationOf = decltype(detail::simulation_for(std::declval<const Scenario&>()));

/// Simulation 1 or 2 for every scenario (each must validate), in parallel, with their records. `stop` (may
/// be null): once set, the runs under way end early (`cancelled`) and no other starts (their records empty).
template <typename Scenario>
auto simulate_batch(const std::vector<Scenario>& scenarios, unsigned threads = 0,
                    const std::atomic<bool>* stop = nullptr) {
  std::vector<typename SimulationOf<Scenario>::Record> out(scenarios.size());
  parallel_for(scenarios.size(), threads, [&](std::size_t i) { out[i] = simulate(scenarios[i], stop); }, stop);
  return out;
}

namespace detail {
struct KeepNothing {
  template <typename Record>
  void operator()(std::size_t, const Record&) const noexcept {}
};
}  // namespace detail

/// Simulation 1 or 2 for every scenario (each must validate), in parallel, keeping only the summaries: each
/// thread records into one buffer that it reuses from run to run, so a batch of any size allocates a record
/// per thread (not per run) and its memory stays that of one run per thread. `keep(i, rec)` is called on the
/// worker with run i's finished record (the thread's buffer, which its next run overwrites): what a caller
/// copies of the arrays (the Python bindings' keep_arrays=True).
template <typename Scenario, typename Keep = detail::KeepNothing>
auto summarize_batch(const std::vector<Scenario>& scenarios, unsigned threads = 0,
                     const std::atomic<bool>* stop = nullptr, const Keep& keep = Keep{}) {
  using Simulation = SimulationOf<Scenario>;
  using Record = typename Simulation::Record;
  std::vector<decltype(summarize(std::declval<const Scenario&>(), std::declval<const Record&>()))> out(
      scenarios.size());
  const auto buffer = [] { return Record{}; };
  parallel_for_with(
      scenarios.size(), threads, buffer,
      [&](Record& rec, std::size_t i) {
        Simulation sim(scenarios[i]);
        sim.fit(rec);
        sim.run(rec, stop);
        out[i] = summarize(scenarios[i], rec);
        keep(i, rec);
      },
      stop);
  return out;
}

}  // namespace quadform
