// Issue 12, hostile input: a run that throws on a worker thread reaches the caller as a RunError naming the
// run, a record whose allocation throws is left empty (never freed twice), a record beyond the memory budget
// is refused before it is allocated, and the thread count is capped.
#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadform/sim/batch.hpp"

namespace qf = quadform;

// GIVEN jobs 3 and 7 of 10 that throw, WHEN run on 1..4 threads, THEN RunError names run 3 and its reason on
// every thread count, and every run below it ran exactly once.
TEST(Batch, AJobThatThrowsReachesTheCallerNamingTheLowestRun) {
  for (unsigned threads : {1u, 2u, 3u, 4u}) {
    std::vector<std::atomic<int>> calls(10);
    try {
      qf::parallel_for(10, threads, [&](std::size_t i) {
        ++calls[i];
        if (i == 3 || i == 7) throw std::runtime_error("job " + std::to_string(i) + " failed");
      });
      FAIL() << "no RunError on " << threads << " threads";
    } catch (const qf::RunError& e) {
      EXPECT_EQ(e.run(), 3u) << threads << " threads";
      EXPECT_EQ(e.reason(), "job 3 failed");
      EXPECT_EQ(std::string(e.what()), "run 3: job 3 failed");
    }
    for (std::size_t i = 0; i <= 3; ++i) EXPECT_EQ(calls[i].load(), 1) << "run " << i << ", " << threads << " threads";
  }
}

// GIVEN a job that cannot get its memory, THEN the reason says so (not a bare "std::bad_alloc").
TEST(Batch, OutOfMemoryIsNamed) {
  try {
    qf::parallel_for(2, 2, [](std::size_t i) {
      if (i == 1) throw std::bad_alloc();
    });
    FAIL() << "no RunError";
  } catch (const qf::RunError& e) {
    EXPECT_EQ(e.run(), 1u);
    EXPECT_EQ(e.reason(), "out of memory (std::bad_alloc)");
  }
}

// GIVEN a thread local that throws when made, THEN it is reported as the failure of the run it was made for.
TEST(Batch, ALocalThatCannotBeMadeNamesItsRun) {
  EXPECT_THROW(qf::parallel_for_with(
                   4, 1, []() -> int { throw std::bad_alloc(); }, [](int, std::size_t) {}),
               qf::RunError);
}

TEST(Batch, ThreadsAreCapped) {
  EXPECT_EQ(qf::batch_threads(10000, 10000), qf::kMaxBatchThreads);
  EXPECT_EQ(qf::batch_threads(10000, 3), 3u);
}

// GIVEN a record holding rows, WHEN it is asked for more than can be addressed (Eigen throws std::bad_alloc
// after freeing the old array), THEN it is left empty, reusable, and its destructor frees nothing twice (the
// old code aborted here with "double free", which ASan and glibc both catch).
TEST(Records, AnAllocationThatThrowsLeavesTheRecordEmptyAndReusable) {
  const long too_many = 1L << 61;  // times sizeof(double) overflows size_t: refused before malloc
  qf::TrackingRecord<double> tr;
  tr.allocate(10);
  EXPECT_THROW(tr.allocate(too_many), std::bad_alloc);
  EXPECT_EQ(tr.t.size(), 0);
  EXPECT_EQ(tr.state.rows(), 0);
  tr.allocate(5);
  EXPECT_EQ(tr.t.size(), 5);
  EXPECT_EQ(tr.rotor_speed.rows(), 5);

  qf::FormationRecord<double> fr;
  fr.resize(10, 3);
  EXPECT_THROW(fr.resize(too_many, 3), std::bad_alloc);
  EXPECT_EQ(fr.t.size(), 0);
  EXPECT_EQ(fr.vehicles, 0);  // so that fit() allocates again
  fr.resize(4, 2);
  EXPECT_EQ(fr.state.cols(), 24);
}

// GIVEN sim.duration = 1e6 s (documented as allowed), THEN the scenario is refused before anything is
// allocated, naming the field, the size of the record and the budget; a budget that holds it accepts it.
TEST(MemoryBudget, ARecordBeyondTheBudgetIsRefusedWithItsSize) {
  qf::TrackingScenario<double> sc;
  sc.sim.duration = 1e6;
  const qf::Validation v = sc.validate();
  ASSERT_TRUE(v);
  EXPECT_EQ(v->field, "sim.duration");
  EXPECT_NE(v->message.find("36800 MB"), std::string::npos) << v->message;  // 1e8 + 1 rows of 368 bytes
  EXPECT_NE(v->message.find("sim.record_budget_mb = 2048"), std::string::npos) << v->message;
  sc.sim.record_budget_mb = 40000;
  EXPECT_FALSE(sc.validate()) << sc.validate()->what();
  sc.sim.record_budget_mb = 0.5;
  ASSERT_TRUE(sc.validate());
  EXPECT_EQ(sc.validate()->field, "sim.record_budget_mb");

  qf::FormationScenario<double> fs;
  EXPECT_FALSE(fs.validate());
  fs.sim.duration = 2e4;  // 2e6 + 1 rows of 3 vehicles, 1271 bytes each: 2542 MB
  ASSERT_TRUE(fs.validate());
  EXPECT_EQ(fs.validate()->field, "sim.duration");
  EXPECT_NE(fs.validate()->message.find("3 vehicles"), std::string::npos) << fs.validate()->message;
}

TEST(MemoryBudget, TheVehicleCountIsBounded) {
  qf::FormationScenario<double> fs;
  fs.vehicles.resize(qf::kMaxVehicles + 1, fs.vehicles.back());
  const qf::Validation v = fs.validate();
  ASSERT_TRUE(v);
  EXPECT_EQ(v->field, "vehicles");
  EXPECT_NE(v->message.find("allowed 2..100"), std::string::npos) << v->message;
}
