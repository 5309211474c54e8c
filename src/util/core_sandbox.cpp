// See core_sandbox.hpp.
#include "util/core_sandbox.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <vector>

extern char** environ;

namespace microtiles {

namespace {

namespace fs = std::filesystem;

std::mutex g_mutex;
int g_depth = 0;
int g_home = -1;      // the caller's working directory (O_PATH), restored at the end
std::string g_dir;    // the private directory; empty when none could be made (CORE then uses the cwd)
int g_watch = -1;     // write end of the watcher's pipe
pid_t g_watcher = -1;

// A process that removes `dir` once our end of its pipe closes without a word: the kernel closes it
// however this process ends (SIGKILL, a crash, exit()). In its own session, so Ctrl-C or a kill of
// our process group does not take it along; it ignores HUP/INT/TERM/QUIT as well.
void start_watcher(const std::string& dir) {
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0) return;
  posix_spawn_file_actions_t fa;
  posix_spawnattr_t at;
  posix_spawn_file_actions_init(&fa);
  posix_spawnattr_init(&at);
  posix_spawn_file_actions_adddup2(&fa, p[0], 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
#if defined(__GLIBC__) && (__GLIBC__ > 2 || __GLIBC_MINOR__ >= 34)
  posix_spawn_file_actions_addclosefrom_np(&fa, 3);  // hold none of the caller's files
#endif
#if defined(__GLIBC__) && (__GLIBC__ > 2 || __GLIBC_MINOR__ >= 29)
  posix_spawn_file_actions_addchdir_np(&fa, "/");  // nor its working directory
#endif
  short flags = POSIX_SPAWN_SETSIGMASK;
#ifdef POSIX_SPAWN_SETSID
  flags |= POSIX_SPAWN_SETSID;
#endif
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&at, &none);
  posix_spawnattr_setflags(&at, flags);
  const char* script = "trap '' HUP INT TERM QUIT; read -r x || rm -rf -- \"$1\"";
  const char* argv[] = {"/bin/sh", "-c", script, "microtiles-sandbox-watcher", dir.c_str(), nullptr};
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, "/bin/sh", &fa, &at, const_cast<char* const*>(argv), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&at);
  ::close(p[0]);
  if (rc != 0) {  // best effort: without a watcher only a crash leaves the directory behind
    ::close(p[1]);
    return;
  }
  g_watch = p[1];
  g_watcher = pid;
}

void stop_watcher() {
  if (g_watch < 0) return;
  (void)!::write(g_watch, "k\n", 2);  // "keep": the directory is already gone (or someone else's)
  ::close(g_watch);
  g_watch = -1;
  while (::waitpid(g_watcher, nullptr, 0) < 0 && errno == EINTR) {
  }
  g_watcher = -1;
}

void enter() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_depth++ > 0) return;
  g_home = ::open(".", O_PATH | O_DIRECTORY | O_CLOEXEC);
  if (g_home < 0) return;  // no way back: stay where we are
  std::error_code ec;
  const fs::path base = fs::absolute(fs::temp_directory_path(ec), ec);
  if (ec) return;
  std::string tmpl = (base / "microtiles-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) return;
  start_watcher(tmpl);
  if (::chdir(tmpl.c_str()) != 0) {
    ::rmdir(tmpl.c_str());
    stop_watcher();
    return;
  }
  g_dir = tmpl;
}

// CORE's warning lines, "CORE WARNING (at FILE: LINE): MESSAGE", reported once each with a count.
void report(const std::string& file) {
  std::map<std::string, int> count;
  std::vector<std::string> order;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) {
    const size_t at = line.find("): ");
    const std::string msg = at == std::string::npos ? line : line.substr(at + 3);
    // Harmless: CORE's floating-point filter (CORE/Filter.h, filteredFp::sqrt) warns when the
    // double approximation of a radicand is negative, i.e. the radicand is zero or nearly so (a
    // tangency: CGAL's conic traits take sqrt(B^2 - 4AC) at points where it is exactly 0). The
    // filter then gives up ("value 0, error bound large") and the sign is decided exactly; a
    // radicand that is really negative is a separate fatal CORE ERROR (Expr_impl.h,
    // SqrtRep::computeExactFlags), never this warning. So it says nothing about the result.
    if (msg.empty() || msg == "possible negative sqrt!") continue;
    if (count[msg]++ == 0) order.push_back(msg);
  }
  for (const std::string& msg : order)
    std::cerr << "warning: " << msg << " (" << count[msg] << "x; reported by CGAL's exact number type CORE)\n";
}

void leave() noexcept {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (--g_depth > 0) return;
  if (g_home < 0) return;
  if (!g_dir.empty()) (void)!::fchdir(g_home);
  ::close(g_home);
  g_home = -1;
  if (g_dir.empty()) return;
  const std::string dir = g_dir;
  g_dir.clear();
  try {
    report(dir + "/Core_Diagnostics");
  } catch (...) {
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  stop_watcher();
}

}  // namespace

CoreSandbox::CoreSandbox() {
  try {
    enter();
  } catch (...) {  // a sandbox is best effort; the engine runs either way
  }
}

CoreSandbox::~CoreSandbox() { leave(); }

}  // namespace microtiles
