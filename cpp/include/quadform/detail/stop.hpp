// A caller's request to stop a long run early (Ctrl-C in Python): an atomic flag the loops poll.
#pragma once

#include <atomic>

namespace quadform {
namespace detail {

/// Steps between two looks at the stop flag (a relaxed atomic load: free at this spacing).
inline constexpr long kStopPollSteps = 1024;

/// Whether `stop` (may be null: never) is set, looked at on every kStopPollSteps-th step k.
inline bool stop_requested(const std::atomic<bool>* stop, long k) noexcept {
  return stop != nullptr && k % kStopPollSteps == 0 && stop->load(std::memory_order_relaxed);
}

}  // namespace detail
}  // namespace quadform
