#include "core/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace semfuse::core {
namespace {

TEST(WorkerPool, RunsEveryJobAndReturnsItsResult) {
  WorkerPool pool(3);
  EXPECT_EQ(pool.numThreads(), 3);
  std::vector<std::future<int>> results;
  for (int i = 0; i < 200; ++i) results.push_back(pool.submit([i] { return i * i; }));
  for (int i = 0; i < 200; ++i) EXPECT_EQ(results[size_t(i)].get(), i * i);
}

TEST(WorkerPool, OneThreadRunsTheJobsInSubmissionOrder) {
  WorkerPool pool(0);  // at least one thread
  EXPECT_EQ(pool.numThreads(), 1);
  std::vector<int> order;  // one thread: no data race
  std::vector<std::future<void>> done;
  for (int i = 0; i < 50; ++i) done.push_back(pool.submit([&order, i] { order.push_back(i); }));
  for (auto& d : done) d.get();
  ASSERT_EQ(order.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(order[size_t(i)], i);
}

TEST(WorkerPool, AJobsExceptionReachesItsFutureAndTheOthersStillRun) {
  WorkerPool pool(2);
  auto bad = pool.submit([]() -> int { throw std::runtime_error("frame 7: cannot read"); });
  auto good = pool.submit([] { return std::string("frame 8"); });
  try {
    bad.get();
    FAIL() << "the job's exception was not rethrown";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "frame 7: cannot read");
  }
  EXPECT_EQ(good.get(), "frame 8");
}

TEST(WorkerPool, AWaitingThreadRunsTheQueuedJobsItselfOldestFirst) {
  std::promise<void> started, release;
  WorkerPool pool(1);
  auto blocker = pool.submit([&, released = release.get_future()] {
    started.set_value();
    released.wait();
  });
  started.get_future().wait();  // the only thread is inside the first job
  std::vector<std::future<std::thread::id>> queued;
  std::vector<int> order;  // written only by this thread, as it runs them
  for (int i = 0; i < 3; ++i)
    queued.push_back(pool.submit([&order, i] {
      order.push_back(i);
      return std::this_thread::get_id();
    }));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(pool.runQueuedJob());
  EXPECT_FALSE(pool.runQueuedJob());
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2}));
  for (auto& q : queued) {
    ASSERT_EQ(q.wait_for(std::chrono::seconds(0)), std::future_status::ready);
    EXPECT_EQ(q.get(), std::this_thread::get_id());
  }
  release.set_value();
  blocker.get();
}

TEST(WorkerPool, CancellingDropsTheJobsNotStartedAndBreaksTheirPromises) {
  std::atomic<int> ran{0};
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> started;
  std::vector<std::future<void>> queued;
  std::future<void> blocker;
  {
    WorkerPool pool(1);
    blocker = pool.submit([&] {
      started.set_value();
      released.wait();
    });
    started.get_future().wait();  // the only thread is inside the first job
    for (int i = 0; i < 10; ++i) queued.push_back(pool.submit([&ran] { ++ran; }));
    EXPECT_EQ(pool.cancelQueued(), 10u);
    EXPECT_EQ(pool.cancelQueued(), 0u);
    release.set_value();
    blocker.get();  // the running job finishes
  }
  EXPECT_EQ(ran.load(), 0);
  for (auto& q : queued) {
    try {
      q.get();
      FAIL() << "a dropped job's future became ready";
    } catch (const std::future_error& e) {
      EXPECT_EQ(e.code(), std::make_error_code(std::future_errc::broken_promise));
    }
  }
}

TEST(WorkerPool, DestructionDropsTheQueuedJobsThenWaitsForTheRunningOne) {
  std::atomic<int> ran{0};
  std::atomic<bool> finished{false};
  std::promise<void> started, go;
  std::shared_future<void> last_queued;  // assigned before `go`
  std::future<void> running;
  {
    WorkerPool pool(1);
    running = pool.submit([&, go_signal = go.get_future()] {
      started.set_value();
      go_signal.wait();
      last_queued.wait();  // ready once the destructor has dropped it
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      finished = true;
    });
    started.get_future().wait();  // the only thread is inside the first job
    for (int i = 0; i < 5; ++i) last_queued = pool.submit([&ran] { ++ran; }).share();
    go.set_value();
  }  // returns only after the running job
  EXPECT_TRUE(finished.load());
  EXPECT_EQ(ran.load(), 0);
  running.get();
}

}  // namespace
}  // namespace semfuse::core
