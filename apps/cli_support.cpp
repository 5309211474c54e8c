// One-line messages and held warnings, Ctrl-C and SIGTERM, and the output helpers of the CLI.
#include "cli.hpp"

// PNGs are encoded in memory and written by AtomicFile (stbi_write_png ignores fwrite errors).
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

namespace microtiles::cli {

// ---- one-line messages ----

std::vector<std::string> g_args;  // the command line: its paths are escaped wherever they appear

bool has_control(const std::string& s) {
  for (unsigned char c : s)
    if (c < 0x20 || c == 0x7f) return true;
  return false;
}

std::string escape_args(std::string text) {
  for (const std::string& a : g_args) {
    if (!has_control(a)) continue;
    const std::string to = printable(a);
    for (size_t at = text.find(a); at != std::string::npos; at = text.find(a, at + to.size()))
      text.replace(at, a.size(), to);
  }
  return text;
}

// One line: paths from the command line escaped, other line breaks (multi-line library texts) as
// "; ", any other control character escaped.
std::string one_line(const std::string& msg) { return single_line(escape_args(msg)); }

void write_stderr(const std::string& s) {
  for (size_t done = 0; done < s.size();) {
    const ssize_t w = ::write(2, s.data() + done, s.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return;
    done += size_t(w);
  }
}

// The library reports warnings on std::cerr as it goes; they are held until the command has
// succeeded, so that an error is the only line on stderr.

HeldStderr* g_stderr = nullptr;  // never destroyed: std::cerr may be used during static destruction

// CORE ends the process with exit(1) on a fatal error (CoreAux_impl.h, core_error): one line and
// the internal-error code instead of its text and 1 (which means "verify failed").
void on_exit() {
  if (!g_stderr) return;
  const std::string msg = g_stderr->core_error();
  if (msg.empty()) return;
  write_stderr("error: internal: CGAL's exact number type CORE failed: " + one_line(msg) + "\n");
  ::_exit(3);
}

// ---- Ctrl-C and SIGTERM ----

volatile std::sig_atomic_t g_signal = 0;

void on_stop_signal(int sig) {
  g_signal = sig;
  request_stop();  // the engine polls check_stop() (src/util/cancel.hpp) and unwinds: nothing replaced
}

// For the commands whose engine polls check_stop() (decompose, voxel, validate, similar, compare,
// verify); the others die at once, which is safe too since outputs are replaced only when complete.
// A second signal kills at once (SA_RESETHAND). Signals ignored at startup (a background job of a
// non-interactive shell) stay ignored.
void install_stop_handlers() {
  for (int sig : {SIGINT, SIGTERM}) {
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART | SA_RESETHAND;
    sigaction(sig, &sa, nullptr);
  }
}

void install_signal_handlers() {
  // Beyond a file-size limit (ulimit -f) a write then fails with EFBIG, reported, instead of
  // SIGXFSZ killing the process.
  std::signal(SIGXFSZ, SIG_IGN);
}

// ---- inputs and outputs ----

std::string reason(int e) { return std::system_category().message(e); }

// query, groups, rules, compare and render read DIR/NAME: say what is wrong in the user's terms
// before a reader meets a missing file, a folder or a FIFO.
void require_file_in(const std::string& dir, const std::string& name) {
  const std::string shown = printable(dir), f = dir + "/" + name;
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0)
    throw InputError(errno == ENOENT ? shown + ": no such folder (expected the output folder of 'microtiles decompose')"
                                     : "cannot read " + shown + ": " + reason(errno));
  if (!S_ISDIR(st.st_mode)) throw InputError(shown + " is not a folder (expected the output folder of 'microtiles decompose')");
  if (::stat(f.c_str(), &st) != 0)
    throw InputError(errno == ENOENT ? shown + " has no " + name + " (run 'microtiles decompose MESH -o " + shown + "' first)"
                                     : "cannot read " + printable(f) + ": " + reason(errno));
  if (!S_ISREG(st.st_mode)) throw InputError(printable(f) + " is not a regular file");
  const int fd = ::open(f.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError("cannot read " + printable(f) + ": " + reason(errno));
  ::close(fd);
}

std::string png_bytes(const Image& im) {
  std::string out;
  auto sink = [](void* ctx, void* data, int size) {
    static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), size_t(size));
  };
  if (!stbi_write_png_to_func(sink, &out, im.width, im.height, 3, im.rgb.data(), im.width * 3))
    throw std::runtime_error("PNG encoding failed");
  return out;
}

// A picture of a decomposition folder just written, replaced as a whole. The decomposition itself
// is already in place, so a failure here says so.
void write_folder_png(const std::string& dir, const RenderOptions& ro, const std::string& png) {
  check_stop();
  try {
    write_file_atomically(png, png_bytes(render(load_render_input(dir), ro)));
  } catch (const OutputError& e) {
    throw OutputError(std::string(e.what()) + " (the decomposition itself was written)");
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (the decomposition itself was written)");
  }
}

// JSON text; invalid UTF-8 (a file name need not be UTF-8) is replaced instead of thrown on.
std::string dump(const nlohmann::ordered_json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}



// The default of --threads: the cores this process may run on (the results do not depend on it).
int all_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

// --threads beyond the cores is clamped with a warning: the work is CPU-bound, so more threads are
// not faster, and each costs a stack (100000 cannot even be started).
int thread_count(int requested) {
  if (requested < 1) throw InputError("--threads must be >= 1");
  const int cores = all_cores();
  if (requested <= cores) return requested;
  std::cerr << "warning: --threads " << requested << ": using " << cores << ", the number of cores\n";
  return cores;
}

}  // namespace microtiles::cli
