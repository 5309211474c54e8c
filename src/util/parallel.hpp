// A parked thread pool shared by the exact engine and the voxel method (private header).
#pragma once
#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace microtiles {

// Runs f(0), ..., f(n-1) on `threads` threads (the caller is one of them). Workers are created
// once and parked forever, never destroyed: CORE keeps its numbers in thread-local memory pools,
// and a pool must outlive every number allocated from it (results cross threads). The first
// exception thrown by f is rethrown in the caller.
void parallel_for(int n, int threads, const std::function<void(int)>& f);

// n independent tasks that one thread (the owner) needs in order, and that idle threads may run
// ahead of it (HelpBoard). Whoever runs a task, its result is the same: only the order in which the
// owner uses them matters.
class TaskBatch {
 public:
  static constexpr size_t kAll = static_cast<size_t>(-1);
  // Helpers stay at most `ahead` tasks ahead of the owner (their results wait in memory). Only
  // the first `published` tasks may run; the owner publishes more as their inputs are written.
  TaskBatch(size_t n, std::function<void(size_t)> task, size_t ahead = kAll, size_t published = kAll);
  // The owner: tasks 0..count-1 are ready (count only grows, and stays <= n).
  void publish(size_t count) {
    if (count > n_) throw std::logic_error("internal error: publishing more tasks than a batch holds");
    published_ = count;
  }
  // The owner: runs unclaimed tasks (the next first) until task k (published) is done; rethrows a
  // task's exception.
  void wait_for(size_t k);
  bool done(size_t k) const { return done_[k]; }
  bool run_next();  // claims and runs the next unclaimed published task; false when none is left
  bool open_to_helpers() const {
    const size_t next = next_.load(), wanted = wanted_.load();
    return next < published_.load() && (next <= wanted || next - wanted < ahead_);
  }

 private:
  friend class HelpBoard;
  size_t n_, ahead_;
  std::function<void(size_t)> task_;
  std::atomic<size_t> next_{0}, wanted_{0}, published_;
  std::unique_ptr<std::atomic<bool>[]> done_;
  std::atomic<int> helpers_{0};  // HelpBoard threads inside run_next()
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

// Elements at stable addresses, appended by one thread while others read those already handed
// out (through a TaskBatch's publish): chunks are allocated as needed, the table of chunks once,
// for at most `capacity` elements (so appending never moves what a reader holds).
template <class T>
class StableVector {
 public:
  explicit StableVector(size_t capacity = 0) : chunks_((capacity + kChunk - 1) / kChunk) {}
  size_t size() const { return size_; }
  size_t capacity() const { return chunks_.size() * kChunk; }
  T& operator[](size_t k) { return chunks_[k / kChunk][k % kChunk]; }
  const T& operator[](size_t k) const { return chunks_[k / kChunk][k % kChunk]; }
  void push_back(T x) {
    if (size_ == capacity()) throw std::logic_error("internal error: a StableVector outgrew its capacity");
    std::unique_ptr<T[]>& chunk = chunks_[size_ / kChunk];
    if (!chunk) chunk.reset(new T[kChunk]);
    chunk[size_ % kChunk] = std::move(x);
    ++size_;
  }

 private:
  static constexpr size_t kChunk = 256;
  std::vector<std::unique_ptr<T[]>> chunks_;
  size_t size_ = 0;
};

// Batches posted for idle threads to help with.
class HelpBoard {
 public:
  void post(TaskBatch* b);
  void retire(TaskBatch* b);  // no helper is inside b when this returns
  bool help();                // runs one task of a posted batch; false when there is none
  // Posts a batch for the lifetime of this object.
  struct Posted {
    HelpBoard& board;
    TaskBatch* batch;
    Posted(HelpBoard& h, TaskBatch* b) : board(h), batch(b) { board.post(batch); }
    ~Posted() { board.retire(batch); }
  };

 private:
  std::mutex mutex_;
  std::vector<TaskBatch*> open_;
};

}  // namespace microtiles
