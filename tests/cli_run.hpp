// Running the microtiles CLI from tests: a per-process temp directory, reading files whole, and
// one run() that captures exit code, stdout and stderr.
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace cli_test {

namespace fs = std::filesystem;

inline fs::path temp_dir() {
  static fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("microtiles_test_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct Run {
  int code = -1;
  std::string out, err;
};

// The CLI started in `cwd` (empty: this process's) with the environment assignments `env`
// (e.g. "TMPDIR=/x").
inline Run run_in(const fs::path& cwd, const std::string& env, const std::vector<std::string>& args);

inline Run run(const std::vector<std::string>& args) { return run_in({}, "", args); }

inline Run run_in(const fs::path& cwd, const std::string& env, const std::vector<std::string>& args) {
  static int n = 0;
  const fs::path o = temp_dir() / ("out" + std::to_string(n) + ".txt");
  const fs::path e = temp_dir() / ("err" + std::to_string(n) + ".txt");
  ++n;
  std::string cmd = cwd.empty() ? std::string() : "cd " + quote(cwd.string()) + " && ";
  if (!env.empty()) cmd += env + " ";
  cmd += quote(MICROTILES_CLI);
  for (const auto& a : args) cmd += " " + quote(a);
  cmd += " >" + quote(o.string()) + " 2>" + quote(e.string()) + " </dev/null";
  int st = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(o);
  r.err = slurp(e);
  return r;
}

}  // namespace cli_test
