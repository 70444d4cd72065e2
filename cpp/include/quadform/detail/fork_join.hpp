// A fork-join team for the steps of one run (docs/algorithm.md section 6, "threads"): `run(n, fn)` splits
// [0, n) into one contiguous chunk per thread, the calling thread takes chunk 0, and returns when every chunk
// is done. The split depends only on n and the team's size, and every chunk writes only what belongs to its
// own indices, so a run's results do not depend on the thread count. `run_shared(n, grain, fn)` hands out
// [0, n) in pieces of `grain` to whichever thread is free first, for work whose threads may run at different
// speeds (the host's other load): which thread takes which piece then varies from run to run, so `fn` must
// write only what belongs to its indices, and what it sums per thread must not depend on the order.
//
// Workers spin briefly between jobs (a simulation step publishes two jobs a few microseconds apart) and then
// sleep on a condition variable, so an idle team costs nothing. Creating a team may throw std::system_error
// (no thread); `run` never throws and never allocates.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace quadform::detail {

class ForkJoin {
 public:
  /// A team of `threads` (>= 1; 1: no worker, run() calls fn on the calling thread).
  explicit ForkJoin(unsigned threads = 1) : size_(threads < 1 ? 1u : threads) {
    workers_.reserve(size_ - 1);
    try {
      for (unsigned w = 1; w < size_; ++w) workers_.emplace_back([this, w] { work(w); });
    } catch (...) {
      shut_down();
      throw;
    }
  }
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;
  ~ForkJoin() { shut_down(); }

  unsigned size() const noexcept { return size_; }

  /// [begin, end) of chunk `c` of [0, n) for a team of `size` threads.
  static std::size_t chunk_begin(std::size_t n, unsigned c, unsigned size) noexcept { return n * c / size; }

  /// Calls fn(c, begin, end) for every chunk c of [0, n), in parallel; returns when all are done. `fn` must not
  /// throw (it is called from worker threads).
  template <typename Fn>
  void run(std::size_t n, Fn& fn) noexcept {
    if (size_ == 1 || n < 2) {
      fn(0u, std::size_t(0), n);
      return;
    }
    start(n, 0, fn);
    fn(0u, std::size_t(0), chunk_begin(n, 1, size_));
    finish();
  }

  /// Calls fn(c, begin, end) on pieces [begin, end) of [0, n), each `grain` long (the last shorter), every
  /// piece once, on whichever thread c takes it first; returns when all are done. A thread may take many
  /// pieces, or none. `fn` must not throw.
  template <typename Fn>
  void run_shared(std::size_t n, std::size_t grain, Fn& fn) noexcept {
    if (grain < 1) grain = 1;
    if (size_ == 1 || n <= grain) {
      if (n > 0) fn(0u, std::size_t(0), n);
      return;
    }
    next_.store(0, std::memory_order_relaxed);
    start(n, grain, fn);
    take_pieces(0u);
    finish();
  }

  /// The piece length for run_shared: about `pieces` per thread, at most `most` indices each.
  std::size_t grain_for(std::size_t n, std::size_t pieces, std::size_t most) const noexcept {
    const std::size_t g = n / (std::size_t(size_) * (pieces < 1 ? 1 : pieces));
    return g < 1 ? 1 : g > most ? most : g;
  }

 private:
  static void pause(unsigned spins) noexcept {
    if (spins > 64) std::this_thread::yield();
  }

  void work(unsigned w) noexcept {
    std::uint64_t seen = 0;
    for (;;) {
      std::uint64_t g = generation_.load(std::memory_order_acquire);
      for (unsigned spins = 0; g == seen; g = generation_.load(std::memory_order_acquire)) {
        if (++spins < kSpinsBeforeSleep) {
          pause(spins);
          continue;
        }
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return generation_.load(std::memory_order_acquire) != seen; });
        spins = 0;
      }
      seen = g;
      if (stopping_.load(std::memory_order_acquire)) return;
      if (grain_ == 0) call_(ctx_, w, chunk_begin(n_, w, size_), chunk_begin(n_, w + 1, size_));
      else take_pieces(w);
      done_.fetch_add(1, std::memory_order_acq_rel);
    }
  }

  /// Publishes a job of n indices to the workers: their static chunks (grain 0) or pieces of `grain`.
  template <typename Fn>
  void start(std::size_t n, std::size_t grain, Fn& fn) noexcept {
    ctx_ = &fn;
    call_ = [](void* ctx, unsigned c, std::size_t b, std::size_t e) { (*static_cast<Fn*>(ctx))(c, b, e); };
    n_ = n;
    grain_ = grain;
    done_.store(0, std::memory_order_relaxed);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
  }

  /// Waits for every worker's part of the job.
  void finish() noexcept {
    for (unsigned spins = 0; done_.load(std::memory_order_acquire) != size_ - 1; ++spins) pause(spins);
  }

  /// Thread c takes pieces of the shared job until none is left.
  void take_pieces(unsigned c) noexcept {
    for (;;) {
      const std::size_t b = next_.fetch_add(grain_, std::memory_order_relaxed);
      if (b >= n_) return;
      call_(ctx_, c, b, b + grain_ < n_ ? b + grain_ : n_);
    }
  }

  void shut_down() noexcept {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_.store(true, std::memory_order_release);
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    for (auto& t : workers_)
      if (t.joinable()) t.join();
    workers_.clear();
  }

  static constexpr unsigned kSpinsBeforeSleep = 20000;
  unsigned size_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<unsigned> done_{0};
  std::atomic<bool> stopping_{false};
  void* ctx_{nullptr};
  void (*call_)(void*, unsigned, std::size_t, std::size_t){nullptr};
  std::size_t n_{0};
  std::size_t grain_{0};  // 0: static chunks (run); else the pieces of run_shared
  alignas(64) std::atomic<std::size_t> next_{0};  // run_shared's next piece, on a line of its own
};

}  // namespace quadform::detail
