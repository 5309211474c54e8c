// The CLI's view of library progress (include/microtiles/progress.hpp): on a terminal one line per
// stage, redrawn in place (stage, done/total, a bar, elapsed, ETA) and left as a summary when the
// stage ends; under --verbose also the library's diagnostic lines. Not a terminal: nothing, unless
// --verbose or MICROTILES_PROGRESS=1 (plain "[microtiles] ..." lines at stage boundaries, for logs).
#include "cli.hpp"

#include "microtiles/progress.hpp"

namespace microtiles::cli {

namespace {

std::string seconds_text(double s) {
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%.1f s", s);
  else std::snprintf(buf, sizeof buf, "%d min %02d s", int(s) / 60, int(s) % 60);
  return buf;
}

class ProgressLine : public ProgressSink {
 public:
  ProgressLine(bool terminal, bool plain, bool verbose) : terminal_(terminal), plain_(plain), verbose_(verbose) {}

  void begin(const std::string& stage, long long total) override {
    std::lock_guard<std::mutex> lock(m_);
    finish_locked();
    stage_ = stage;
    total_ = total;
    done_ = 0;
    active_ = true;
    start_ = last_draw_ = Clock::now();
    if (terminal_) draw_locked(false);
    else if (plain_) write_stderr("[microtiles] " + stage_ + "...\n");
  }

  void update(long long done) override {
    std::lock_guard<std::mutex> lock(m_);
    if (!active_ || done <= done_) return;
    done_ = done;
    if (!terminal_) return;
    const auto now = Clock::now();
    if (now - last_draw_ < std::chrono::milliseconds(100)) return;  // at most 10 redraws a second
    last_draw_ = now;
    draw_locked(false);
  }

  void end() override {
    std::lock_guard<std::mutex> lock(m_);
    finish_locked();
  }

  void detail(const std::string& text) override {
    if (!verbose_) return;
    std::lock_guard<std::mutex> lock(m_);
    // Above the stage's line: clear it, print the detail, redraw it.
    if (terminal_ && active_) write_stderr("\r\x1b[K");
    write_stderr("[microtiles]   " + text + "\n");
    if (terminal_ && active_) draw_locked(false);
  }

 private:
  using Clock = std::chrono::steady_clock;

  void finish_locked() {
    if (!active_) return;
    active_ = false;
    if (terminal_) {
      draw_locked(true);
    } else if (plain_) {
      write_stderr("[microtiles] " + stage_ + ": " + counted() + "done in " + seconds_text(elapsed()) + "\n");
    }
  }

  double elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  std::string counted() const {
    return total_ > 0 ? std::to_string(std::min(done_, total_)) + "/" + std::to_string(total_) + " " : "";
  }

  void draw_locked(bool final) {
    std::string line = "\r\x1b[K[microtiles] " + stage_;
    const double t = elapsed();
    if (total_ > 0) {
      constexpr int kBar = 24;
      const long long done = std::min(done_, total_);
      const int filled = int(kBar * done / total_);
      line += " " + std::to_string(done) + "/" + std::to_string(total_) + " [" + std::string(size_t(filled), '#') +
              std::string(size_t(kBar - filled), '-') + "]";
      line += " " + seconds_text(t);
      if (!final && done > 0 && done < total_) line += ", ETA " + seconds_text(t * double(total_ - done) / double(done));
    } else {
      line += " " + seconds_text(t);
    }
    if (final) line += "\n";
    write_stderr(line);
  }

  const bool terminal_, plain_, verbose_;
  std::mutex m_;
  std::string stage_;
  long long total_ = 0, done_ = 0;
  bool active_ = false;
  Clock::time_point start_, last_draw_;
};

}  // namespace

void install_progress(bool verbose) {
  const bool terminal = ::isatty(2) == 1;
  const char* env = std::getenv("MICROTILES_PROGRESS");
  const bool plain = !terminal && (verbose || (env && std::string(env) == "1"));
  if (!terminal && !plain) return;
  static ProgressLine line(terminal, plain, verbose);  // outlives every library call
  set_progress_sink(&line);
}

}  // namespace microtiles::cli
