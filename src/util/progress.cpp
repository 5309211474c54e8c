#include "util/progress.hpp"

#include "util/cancel.hpp"

namespace microtiles {

namespace {
std::atomic<ProgressSink*> g_sink{nullptr};
}

void set_progress_sink(ProgressSink* sink) { g_sink.store(sink); }
ProgressSink* progress_sink() { return g_sink.load(); }

ProgressStage::ProgressStage(const std::string& name, long long total) : sink_(g_sink.load()) {
  check_stop();
  if (sink_) sink_->begin(name, total);
}

ProgressStage::~ProgressStage() {
  if (sink_) sink_->end();
}

void ProgressStage::advance(long long items) {
  const long long done = done_.fetch_add(items) + items;
  if (sink_) sink_->update(done);
}

void progress_detail(const std::string& text) {
  check_stop();
  if (ProgressSink* s = g_sink.load()) s->detail(text);
}

}  // namespace microtiles
