// The one parallel-for of the studies (rollout, tune, clock): n indexed jobs
// on a few threads.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace twip::sim {

// Runs job(i) once for every i in [0, n) on min(threads, n) threads, the
// calling thread one of them (threads <= 0: one per core). Indices are handed
// out in increasing order. If a job throws, no further index is started, the
// jobs already running finish, and the exception of the lowest index that
// threw is rethrown here: for jobs that throw deterministically, the same
// exception whatever the thread count. Results that do not depend on the
// thread count are the job's part: it writes to slot i, never in order of
// completion; anything it shares with other jobs it locks itself.
template <class Job>
void ParallelFor(size_t n, int threads, Job&& job) {
  if (n == 0) return;
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const size_t workers = std::min(static_cast<size_t>(threads), n);
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::exception_ptr error;
  size_t error_index = n;
  auto work = [&] {
    while (!stop.load()) {
      const size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        job(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (i < error_index) {
          error_index = i;
          error = std::current_exception();
        }
        stop = true;
      }
    }
  };
  std::vector<std::thread> pool;
  try {
    for (size_t t = 1; t < workers; ++t) pool.emplace_back(work);
  } catch (...) {  // no thread to be had: stop the ones started, then report it
    stop = true;
    for (std::thread& t : pool) t.join();
    throw;
  }
  work();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace twip::sim
