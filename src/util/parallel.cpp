// The parked thread pool (see parallel.hpp).
#include "util/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <stdexcept>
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

TaskBatch::TaskBatch(size_t n, std::function<void(size_t)> task, size_t ahead, size_t published)
    : n_(n), ahead_(ahead), task_(std::move(task)), published_(std::min(n, published)), done_(new std::atomic<bool>[n]) {
  for (size_t k = 0; k < n; ++k) done_[k] = false;
}

bool TaskBatch::run_next() {
  size_t k = next_.load();
  do
    if (k >= published_.load()) return false;
  while (!next_.compare_exchange_weak(k, k + 1));
  try {
    task_(k);
  } catch (...) {
    std::lock_guard<std::mutex> g(error_mutex_);
    if (!error_) error_ = std::current_exception();
  }
  done_[k] = true;
  return true;
}

void TaskBatch::wait_for(size_t k) {
  if (k >= published_) throw std::logic_error("internal error: waiting for a task not published");
  wanted_ = k;
  while (!done_[k])
    if (!run_next()) std::this_thread::yield();  // a helper is on task k
  std::lock_guard<std::mutex> g(error_mutex_);
  if (error_) std::rethrow_exception(error_);
}

void HelpBoard::post(TaskBatch* b) {
  std::lock_guard<std::mutex> g(mutex_);
  open_.push_back(b);
}

void HelpBoard::retire(TaskBatch* b) {
  {
    std::lock_guard<std::mutex> g(mutex_);
    open_.erase(std::remove(open_.begin(), open_.end(), b), open_.end());
  }
  while (b->helpers_ > 0) std::this_thread::yield();
}

bool HelpBoard::help() {
  TaskBatch* b = nullptr;
  {
    std::lock_guard<std::mutex> g(mutex_);
    for (TaskBatch* o : open_)
      if (o->open_to_helpers()) {
        b = o;
        ++b->helpers_;
        break;
      }
  }
  if (!b) return false;
  const bool ran = b->run_next();
  --b->helpers_;
  return ran;
}

}  // namespace microtiles
