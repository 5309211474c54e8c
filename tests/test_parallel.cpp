// TaskBatch and HelpBoard (src/util/parallel.hpp): tasks published while they run, each exactly once
// and never before it is published, with a helper thread working through the board.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "util/parallel.hpp"

using microtiles::HelpBoard;
using microtiles::TaskBatch;

TEST_CASE("TaskBatch: streamed tasks run once each, never before they are published", "[parallel]") {
  constexpr size_t n = 2000;
  std::vector<std::atomic<int>> runs(n);
  for (auto& r : runs) r = 0;
  std::atomic<size_t> published{0};
  std::atomic<int> early{0};             // tasks that ran before their publication
  TaskBatch batch(
      n,
      [&](size_t k) {
        if (k >= published) ++early;
        for (volatile int spin = 0; spin < 50000; ++spin) {  // long enough to be caught running
        }
        ++runs[k];
      },
      64, 0);
  HelpBoard board;
  std::atomic<bool> stop{false};
  std::thread helper([&] {
    while (!stop)
      if (!board.help()) std::this_thread::yield();
  });
  {
    HelpBoard::Posted posted(board, &batch);
    // Published 1, 2, 3, 1, 2, 3, ... at a time; the owner gives the helper a moment, then
    // consumes in order up to the last one published: while the helper runs that one, the owner
    // must not claim the next, unpublished one.
    size_t next = 0;
    for (size_t c = 1, step = 1; next < n; step = step % 3 + 1, c = std::min(n, c + step)) {
      published = c;
      batch.publish(c);
      std::this_thread::sleep_for(std::chrono::microseconds(20));
      for (; next < c; ++next) {
        batch.wait_for(next);
        REQUIRE(batch.done(next));
      }
    }
  }
  stop = true;
  helper.join();
  CHECK(early == 0);
  size_t once = 0;
  for (auto& r : runs) once += r == 1;
  CHECK(once == n);  // every task ran exactly once, whoever ran it
}

TEST_CASE("TaskBatch: waiting for an unpublished task, and a task's exception, reach the owner", "[parallel]") {
  TaskBatch batch(10, [](size_t k) { if (k == 3) throw std::runtime_error("task 3"); }, TaskBatch::kAll, 2);
  batch.wait_for(1);
  REQUIRE_THROWS_AS(batch.wait_for(2), std::logic_error);  // only 0 and 1 are published
  REQUIRE_THROWS_AS(batch.publish(11), std::logic_error);  // it holds 10
  batch.publish(10);
  REQUIRE_THROWS_WITH(batch.wait_for(5), "task 3");  // tasks 2..5 ran on this thread, 3 threw
}

TEST_CASE("StableVector: appending keeps addresses, and stops at its capacity", "[parallel]") {
  microtiles::StableVector<std::vector<int>> v(1000);  // 4 chunks of 256
  REQUIRE(v.capacity() == 1024);
  std::vector<const std::vector<int>*> at;
  for (int k = 0; k < 1024; ++k) {
    v.push_back({k, k + 1});
    at.push_back(&v[k]);
  }
  size_t same = 0;
  for (int k = 0; k < 1024; ++k) same += &v[k] == at[k] && v[k] == std::vector<int>{k, k + 1};
  CHECK(same == 1024);  // nothing moved while 1023 more were appended
  REQUIRE_THROWS_AS(v.push_back({}), std::logic_error);
}

// CORE's diagnostics directory (src/util/core_sandbox.hpp) for library callers: decompose() runs in
// it, so a CORE warning never lands in (or, when read-only, aborts on) the caller's directory.
#include <filesystem>
#include <fstream>

#include "util/core_sandbox.hpp"

TEST_CASE("a CoreSandbox is a private working directory, nested, and gone afterwards", "[sandbox]") {
  namespace fs = std::filesystem;
  const fs::path home = fs::current_path();
  fs::path inner;
  {
    microtiles::CoreSandbox outer;
    inner = fs::current_path();
    CHECK(inner != home);
    { std::ofstream("Core_Diagnostics") << "CORE WARNING (test): written where CORE writes\n"; }
    {
      microtiles::CoreSandbox nested;
      CHECK(fs::current_path() == inner);  // one directory shared
    }
    CHECK(fs::current_path() == inner);
  }
  CHECK(fs::current_path() == home);
  CHECK_FALSE(fs::exists(inner));
  CHECK_FALSE(fs::exists(home / "Core_Diagnostics"));
}
