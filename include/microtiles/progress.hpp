// Progress of the long calls (decompose, voxel, similar, verify, compare): named stages, each
// with a count of work items. The library reports; a sink the caller installs shows it (the CLI
// draws one updating line per stage on a terminal). No sink is installed by default.
#pragma once
#include <string>

namespace microtiles {

class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  // A stage begins with `total` items (0: not counted). Stages do not nest; a stage that begins
  // ends the one before.
  virtual void begin(const std::string& stage, long long total) = 0;
  // `done` items of the current stage are finished. Called from worker threads, possibly often:
  // implementations lock and throttle themselves.
  virtual void update(long long done) = 0;
  // The current stage is finished.
  virtual void end() = 0;
  // A developer's diagnostic line (per-sheet counts and timings); ignored unless wanted.
  virtual void detail(const std::string& /*text*/) {}
};

// The process-wide sink every library call reports to; nullptr (the default) for none. Not owned:
// it must outlive the calls that report to it.
void set_progress_sink(ProgressSink* sink);
ProgressSink* progress_sink();

}  // namespace microtiles
