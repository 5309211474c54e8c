// The parked thread pool (see parallel.hpp).
#include "parallel.hpp"

#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace microtiles {

void parallel_for(int n, int threads, const std::function<void(int)>& f) {
  if (threads <= 1 || n <= 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  struct Pool {
    std::mutex m;
    std::condition_variable wake, done;
    const std::function<void(int)>* job = nullptr;
    std::atomic<int> next{0};
    int n = 0, busy = 0;
    unsigned long generation = 0;
    std::exception_ptr error;
    std::vector<std::thread> workers;
    void work() {
      for (int i; (i = next++) < n;) {
        try {
          (*job)(i);
        } catch (...) {
          std::lock_guard<std::mutex> g(m);
          if (!error) error = std::current_exception();
        }
      }
    }
  };
  static Pool* pool = new Pool;  // intentionally leaked, see above
  Pool& P = *pool;
  std::unique_lock<std::mutex> lock(P.m);
  while (static_cast<int>(P.workers.size()) < threads - 1)
    P.workers.emplace_back([&P] {
      unsigned long seen = 0;
      for (;;) {
        std::unique_lock<std::mutex> l(P.m);
        P.wake.wait(l, [&] { return P.generation != seen; });
        seen = P.generation;
        l.unlock();
        P.work();
        l.lock();
        if (--P.busy == 0) P.done.notify_all();
      }
    });
  P.job = &f;
  P.n = n;
  P.next = 0;
  P.error = nullptr;
  P.busy = static_cast<int>(P.workers.size());
  ++P.generation;
  lock.unlock();
  P.wake.notify_all();
  P.work();
  lock.lock();
  P.done.wait(lock, [&] { return P.busy == 0; });
  if (P.error) std::rethrow_exception(P.error);
}

}  // namespace microtiles
