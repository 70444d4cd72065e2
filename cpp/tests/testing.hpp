// Helpers shared by the C++ test files.
#pragma once

#include <cmath>
#include <initializer_list>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "quadform/sim/batch.hpp"

namespace quadform_testing {

/// Each pair equal, or both NaN (a metric with no value, e.g. a window the run is too short for).
inline ::testing::AssertionResult SameOrBothNan(std::initializer_list<std::pair<double, double>> pairs) {
  int i = 0;
  for (const auto& [a, b] : pairs) {
    if (!((std::isnan(a) && std::isnan(b)) || a == b))
      return ::testing::AssertionFailure() << "pair " << i << ": " << a << " != " << b;
    ++i;
  }
  return ::testing::AssertionSuccess();
}

/// Runs `scenarios` through summarize_batch on 1 and 2 threads and calls `compare(got, want)` for each run,
/// `want` being the summary of that run made on its own (quadform::simulate). Returns the 2-thread summaries.
template <typename Scenario, typename Compare>
auto BatchSummariesAgainstSeparateRuns(const std::vector<Scenario>& scenarios, const Compare& compare) {
  decltype(quadform::summarize_batch(scenarios, 2)) summaries;
  for (unsigned threads : {1u, 2u}) {
    summaries = quadform::summarize_batch(scenarios, threads);
    EXPECT_EQ(summaries.size(), scenarios.size());
    for (std::size_t i = 0; i < scenarios.size() && i < summaries.size(); ++i) {
      SCOPED_TRACE(::testing::Message() << "run " << i << ", " << threads << " threads");
      compare(summaries[i], quadform::summarize(scenarios[i], quadform::simulate(scenarios[i])));
    }
  }
  return summaries;
}

}  // namespace quadform_testing
