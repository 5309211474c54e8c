// Cooperative cancellation: a process-wide flag that a signal handler may set and long
// loops poll. Nothing is rolled back here; callers discard partial results (SPEC §4: outputs are
// replaced only when complete).
#pragma once
#include <stdexcept>

namespace microtiles {

// Thrown by check_stop() once a stop was requested. The CLI maps it to exit 128 + signal (130 for
// Ctrl-C) and one line; no output file is replaced.
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted") {}
};

// Async-signal-safe (a lock-free atomic store): may be called from a SIGINT/SIGTERM handler.
void request_stop() noexcept;
bool stop_requested() noexcept;
// Clears the flag (tests, or a library caller that handled an Interrupted and goes on).
void clear_stop() noexcept;
// Throws Interrupted when a stop was requested. Cheap (one relaxed load): fine in inner loops.
void check_stop();

}  // namespace microtiles
