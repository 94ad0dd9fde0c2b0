#pragma once
/// @file A fixed set of threads that run submitted jobs in submission order, each job's result
/// or exception carried by its future.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace semfuse::core {

/// Threads started once, for work that would otherwise start a thread per job (a frame decoded
/// ahead of fusion): a thread per job cost its creator ~0.3 ms each, on the critical path.
class WorkerPool {
 public:
  /// Starts `threads` (at least one) threads.
  explicit WorkerPool(int threads);
  /// Drops the jobs not started (cancelQueued) and waits for the running ones.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Queues job() behind the jobs submitted before it; the future holds its result or the
  /// exception it threw.
  template <typename Job>
  std::future<std::invoke_result_t<Job>> submit(Job job) {
    auto task = std::make_shared<std::packaged_task<std::invoke_result_t<Job>()>>(std::move(job));
    std::future<std::invoke_result_t<Job>> result = task->get_future();
    enqueue([task] { (*task)(); });
    return result;
  }

  /// Runs the oldest job no thread has started, in the calling thread, and returns true; false
  /// when there is none. For a thread that would otherwise wait for a job's result.
  bool runQueuedJob();

  /// Drops the jobs no thread has started (their futures report std::future_errc::broken_promise)
  /// and returns their number.
  size_t cancelQueued();

  int numThreads() const { return static_cast<int>(threads_.size()); }

 private:
  void enqueue(std::function<void()> job);
  void run();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace semfuse::core
