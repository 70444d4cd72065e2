// A fork-join team for the steps of one run (docs/algorithm.md section 6, "threads"): `run(n, fn)` splits
// [0, n) into one contiguous chunk per thread, the calling thread takes chunk 0, and returns when every chunk
// is done. The split depends only on n and the team's size, and every chunk writes only what belongs to its
// own indices, so a run's results do not depend on the thread count.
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
    ctx_ = &fn;
    call_ = [](void* ctx, unsigned c, std::size_t b, std::size_t e) { (*static_cast<Fn*>(ctx))(c, b, e); };
    n_ = n;
    done_.store(0, std::memory_order_relaxed);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    fn(0u, std::size_t(0), chunk_begin(n, 1, size_));
    for (unsigned spins = 0; done_.load(std::memory_order_acquire) != size_ - 1; ++spins) pause(spins);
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
      call_(ctx_, w, chunk_begin(n_, w, size_), chunk_begin(n_, w + 1, size_));
      done_.fetch_add(1, std::memory_order_acq_rel);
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
};

}  // namespace quadform::detail
