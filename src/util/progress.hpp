// Reporting progress from the library to the installed ProgressSink (include/microtiles/progress.hpp).
// Every report is also a point where a stop request ends the run (util/cancel.hpp).
#pragma once
#include <atomic>
#include <string>

#include "microtiles/progress.hpp"

namespace microtiles {

// One stage, from construction to destruction: `advance` from any thread.
class ProgressStage {
 public:
  ProgressStage(const std::string& name, long long total);
  ~ProgressStage();
  ProgressStage(const ProgressStage&) = delete;
  ProgressStage& operator=(const ProgressStage&) = delete;
  void advance(long long items = 1);

 private:
  ProgressSink* sink_;
  std::atomic<long long> done_{0};
};

// A diagnostic line for the sink (shown by the CLI under --verbose).
void progress_detail(const std::string& text);

}  // namespace microtiles
