// The lockstep executor's thread pool (lockstep_executor.cpp): the components due at a tick,
// shared among clock.threads threads.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace ocp::detail {

/// Threads that run jobs 0..n-1 of a batch together with the caller: each job is claimed once
/// (one atomic counter that carries the batch number, so a thread woken late cannot claim a job
/// of a later batch), and run() returns when every job of its batch is done.
class TickPool {
 public:
  explicit TickPool(int threads) {
    for (int i = 1; i < threads; ++i) threads_.emplace_back([this] { work(); });
  }
  ~TickPool() {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    start_.notify_all();
    for (auto& t : threads_) t.join();
  }
  TickPool(const TickPool&) = delete;
  TickPool& operator=(const TickPool&) = delete;

  void run(std::uint32_t n, const std::function<void(std::uint32_t)>& job) {
    std::uint64_t batch = 0;
    {
      const std::lock_guard lock(mutex_);
      batch = ++batch_;
      job_ = &job;
      n_ = n;
      done_.store(0, std::memory_order_relaxed);
      next_.store(batch << 32, std::memory_order_release);
    }
    start_.notify_all();
    claim_and_run(batch, n, job);
    for (std::uint32_t d = done_.load(std::memory_order_acquire); d < n; d = done_.load(std::memory_order_acquire))
      done_.wait(d, std::memory_order_acquire);
  }

 private:
  void claim_and_run(std::uint64_t batch, std::uint32_t n, const std::function<void(std::uint32_t)>& job) {
    std::uint64_t v = next_.load(std::memory_order_acquire);
    while (true) {
      if ((v >> 32) != batch || (v & 0xffffffffu) >= n) return;
      if (!next_.compare_exchange_weak(v, v + 1, std::memory_order_acq_rel)) continue;
      job(static_cast<std::uint32_t>(v & 0xffffffffu));
      if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == n) done_.notify_all();
      v = next_.load(std::memory_order_acquire);
    }
  }

  void work() {
    std::uint64_t seen = 0;
    while (true) {
      std::uint64_t batch = 0;
      std::uint32_t n = 0;
      const std::function<void(std::uint32_t)>* job = nullptr;
      {
        std::unique_lock lock(mutex_);
        start_.wait(lock, [&] { return stop_ || batch_ != seen; });
        if (stop_) return;
        batch = seen = batch_;
        n = n_;
        job = job_;
      }
      // The caller waits for all n jobs of this batch, so *job outlives every claimed job.
      claim_and_run(batch, n, *job);
    }
  }

  std::mutex mutex_;
  std::condition_variable start_;
  bool stop_ = false;
  std::uint64_t batch_ = 0;
  std::uint32_t n_ = 0;
  const std::function<void(std::uint32_t)>* job_ = nullptr;
  std::atomic<std::uint64_t> next_{0};  // batch << 32 | next job
  std::atomic<std::uint32_t> done_{0};
  std::vector<std::thread> threads_;
};

}  // namespace ocp::detail
