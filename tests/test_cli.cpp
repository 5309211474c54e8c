// The CLI's error contract (SPEC §2.1, §4): bad input -> exit code 2 and exactly one stderr line
// starting with "error:"; degenerate triangles dropped with a warning and counted; `info` numbers.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <signal.h>
#include <pty.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.hpp"
#include "scenes.hpp"

namespace fs = std::filesystem;

namespace {

using namespace cli_test;

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream is(s);
  for (std::string l; std::getline(is, l);) v.push_back(l);
  return v;
}

std::string engine_data(const std::string& name) { return scenes::test_data_path("engine/" + name); }
std::string box() { return scenes::data_path("box_2x3x5.off"); }

void check_input_error(const std::vector<std::string>& args) {
  Run r = run(args);
  std::string joined;
  for (const auto& a : args) joined += a + " ";
  INFO("microtiles " << joined);
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  const auto l = lines(r.err);
  CHECK(l.size() == 1);
  CHECK(r.err.rfind("error:", 0) == 0);
  CHECK((!r.err.empty() && r.err.back() == '\n'));
}

// Like check_input_error, stopped after 20 s (a FIFO read by mistake would hang forever).
void check_input_error_soon(const std::vector<std::string>& args) {
  Run r = run_in({}, "timeout 20", args);
  std::string joined;
  for (const auto& a : args) joined += a + " ";
  INFO("microtiles " << joined);
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  CHECK(lines(r.err).size() == 1);
  CHECK(r.err.rfind("error:", 0) == 0);
}

// The entries of a folder (hidden temporaries included).
std::set<std::string> entries(const fs::path& dir) {
  std::set<std::string> v;
  for (const auto& e : fs::directory_iterator(dir)) v.insert(e.path().filename().string());
  return v;
}

// The CLI started directly (no shell: a shell would start it with SIGINT ignored when in the
// background), stdout and stderr to files. Killed (SIGKILL) if still running at the end of scope.
struct Child {
  pid_t pid = -1;
  int status = 0;
  fs::path out, err;
  Child(const std::vector<std::string>& args, const std::vector<std::string>& env) {
    static int n = 0;
    out = temp_dir() / ("child_out" + std::to_string(n) + ".txt");
    err = temp_dir() / ("child_err" + std::to_string(n) + ".txt");
    ++n;
    std::vector<std::string> argv{MICROTILES_CLI};
    argv.insert(argv.end(), args.begin(), args.end());
    pid = ::fork();
    if (pid == 0) {
      for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      sigset_t none;
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int i = ::open("/dev/null", O_RDONLY);
      ::dup2(o, 1);
      ::dup2(e, 2);
      ::dup2(i, 0);
      std::vector<char*> a;
      for (auto& s : argv) a.push_back(s.data());
      a.push_back(nullptr);
      ::execv(a[0], a.data());
      ::_exit(127);
    }
  }
  // Waits up to `seconds`; true when it exited.
  bool wait(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (pid > 0) {
      const pid_t w = ::waitpid(pid, &status, WNOHANG);
      if (w == pid) {
        pid = -1;
        return true;
      }
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }
  int code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status); }
  ~Child() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
    }
  }
};

// Polls `ready` every 20 ms for up to `seconds`.
template <class F>
bool eventually(double seconds, F ready) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!ready()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

// A binary little-endian PLY whose header announces 8 vertices and 12 faces but holds only 3
// vertices (36 bytes) and no faces.
std::string short_binary_ply() {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n";
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  s.append(reinterpret_cast<const char*>(v), sizeof v);
  const fs::path p = temp_dir() / "short.ply";
  std::ofstream(p, std::ios::binary) << s;
  return p.string();
}

}  // namespace

TEST_CASE("CLI: bad input exits with code 2 and one 'error:' line", "[cli]") {
  const std::string out = (temp_dir() / "bad_out").string();
  SECTION("truncated OFF") { check_input_error({"decompose", engine_data("truncated.off"), "--r", "0.25", "-o", out}); }
  SECTION("OBJ with nan") { check_input_error({"decompose", engine_data("nan.obj"), "--r", "0.25", "-o", out}); }
  SECTION("face index out of range") {
    check_input_error({"decompose", engine_data("bad_index.off"), "--r", "0.25", "-o", out});
  }
  SECTION("binary PLY shorter than its header") {
    check_input_error({"decompose", short_binary_ply(), "--r", "0.25", "-o", out});
  }
  SECTION("--r 0") { check_input_error({"decompose", box(), "--r", "0", "-o", out}); }
  SECTION("--r -1") { check_input_error({"decompose", box(), "--r", "-1", "-o", out}); }
  SECTION("--r abc") { check_input_error({"decompose", box(), "--r", "abc", "-o", out}); }
  SECTION("missing file") {
    check_input_error({"decompose", (temp_dir() / "does_not_exist.off").string(), "--r", "0.25", "-o", out});
  }
  SECTION("info on a truncated file") { check_input_error({"info", engine_data("truncated.off")}); }
}

// Only zero-area triangles: nothing is left, an error (exit 2) of one line: warnings are held until
// the command succeeds (issue 28).
TEST_CASE("CLI: a scene of only degenerate triangles is an error", "[cli]") {
  const std::string out = (temp_dir() / "bad_out").string();
  check_input_error({"decompose", engine_data("only_degenerate.off"), "--r", "0.25", "-o", out});
}

// box_with_degenerate.off = the 2x3x5 box (12 triangles) + one zero-area triangle. It is dropped
// with a warning and counted; the rest is the box of test_engine.cpp at r = 1/4: 3 classes,
// 6 + 12 + 8 instances, 12 triangles left.
TEST_CASE("CLI: a zero-area triangle is dropped with a warning and counted", "[cli]") {
  const fs::path out = temp_dir() / "degenerate_out";
  Run r = run({"decompose", engine_data("box_with_degenerate.off"), "--r", "0.25", "-o", out.string()});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.find("warning") != std::string::npos);
  CHECK(r.err.find("error:") == std::string::npos);
  REQUIRE(fs::exists(out / "decomposition.json"));
  nlohmann::json j = nlohmann::json::parse(slurp(out / "decomposition.json"));
  CHECK(j["dropped_degenerate"] == 1);
  CHECK(j["r"] == "0.25");
  CHECK(j["r2"] == "1/16");
  CHECK(j["stats"]["triangles"] == 12);
  CHECK(j["classes"].size() == 3);
  CHECK(j["instances"].size() == 26);
  CHECK(fs::exists(out / "tiles.ply"));
}

// --no-carry computes every cell of the keep instead of carrying the congruent ones: no cell is
// carried then, the two routes have as many cells in all, and the same classes and instances.
TEST_CASE("CLI: decompose --no-carry computes every cell, with the same result", "[cli]") {
  auto decomposed = [](const std::string& name, const std::vector<std::string>& extra) {
    const fs::path out = temp_dir() / name;
    std::vector<std::string> args{"decompose", scenes::data_path("keep.off"), "--r", "1/4", "-o", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    Run r = run(args);
    INFO("stderr: " << r.err);
    REQUIRE(r.code == 0);
    return nlohmann::json::parse(slurp(out / "decomposition.json"));
  };
  const nlohmann::json carried = decomposed("carry_out", {}), direct = decomposed("no_carry_out", {"--no-carry"});
  CHECK(carried["stats"]["cells"]["carried"].get<int>() > 0);
  CHECK(direct["stats"]["cells"]["carried"] == 0);
  CHECK(carried["stats"]["cells"]["computed"].get<int>() + carried["stats"]["cells"]["carried"].get<int>() ==
        direct["stats"]["cells"]["computed"].get<int>());
  CHECK(carried["classes"].size() == direct["classes"].size());
  CHECK(carried["instances"].size() == direct["instances"].size());
}

// data/box_2x3x5.off: 8 vertices, 2 triangles per face = 12, 6 planes, 12 feature edges (the box
// edges; the face diagonals join coplanar faces), one connected component.
TEST_CASE("CLI: the engine runs in a private directory, relative paths still work", "[cli]") {
  // decompose runs the engine in a fresh directory under TMPDIR (CORE writes its diagnostics file
  // into the working directory): the relative input and output paths must still mean the caller's
  // directory, and the private directory must be gone afterwards.
  const fs::path home = temp_dir() / "sandbox_home", tmp = temp_dir() / "sandbox_tmp";
  fs::remove_all(home);
  fs::remove_all(tmp);
  fs::create_directories(home);
  fs::create_directories(tmp);
  fs::copy_file(box(), home / "box.off");
  const Run r = run_in(home, "TMPDIR=" + quote(tmp.string()), {"decompose", "box.off", "--r", "1/4", "-o", "rel_out"});
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(fs::exists(home / "rel_out" / "decomposition.json"));
  CHECK(fs::exists(home / "rel_out" / "tiles.ply"));
  CHECK(fs::is_empty(tmp));
}

TEST_CASE("CLI: info on the bundled box", "[cli]") {
  Run r = run({"info", box()});
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  REQUIRE(r.code == 0);
  std::map<std::string, std::string> kv;
  for (const auto& l : lines(r.out)) {
    auto c = l.find(':');
    if (c == std::string::npos) continue;
    std::string k = l.substr(0, c), v = l.substr(c + 1);
    v.erase(0, v.find_first_not_of(' '));
    kv[k] = v;
  }
  CHECK(kv["triangles"] == "12");
  CHECK(kv["vertices"] == "8");
  CHECK(kv["planes"] == "6");
  CHECK(kv["feature edges"] == "12");
  CHECK(kv["components"] == "1");
}

// ---- issue 28: hostile options, full disks and interruptions --------------------------------

// An output folder that cannot be used is the user's error (2), found before any work, and
// nothing is created.
TEST_CASE("CLI: a bad output folder is a user error", "[cli]") {
  const fs::path base = temp_dir() / "bad_target";
  fs::remove_all(base);
  fs::create_directories(base);
  std::ofstream(base / "a_file") << "x";
  const std::string long_name((base / std::string(300, 'n')).string());
  for (const std::string& target : {std::string("/proc/x"), std::string("/dev/null"), (base / "a_file").string(),
                                    std::string(""), long_name, (base / "a_file" / "sub").string()}) {
    check_input_error({"decompose", box(), "--r", "1/4", "-o", target});
    check_input_error({"voxel", box(), "--r", "1/4", "--resolution", "16", "-o", target});
    check_input_error({"similar", box(), box(), "--r", "1/4", "-o", target});
  }
  CHECK(entries(base) == std::set<std::string>{"a_file"});
}

// --threads beyond the cores is clamped to them with a one-line warning (README); 0 is refused.
TEST_CASE("CLI: --threads beyond the cores is clamped with a warning", "[cli]") {
  const fs::path out = temp_dir() / "threads_out";
  Run r = run({"decompose", box(), "--r", "1/4", "--threads", "100000", "-o", out.string()});
  INFO("stderr: " << r.err);
  CHECK(r.code == 0);
  const auto l = lines(r.err);
  REQUIRE(l.size() == 1);
  CHECK(l[0].rfind("warning: --threads 100000: using ", 0) == 0);
  CHECK(fs::exists(out / "decomposition.json"));
  check_input_error({"decompose", box(), "--r", "1/4", "--threads", "0", "-o", out.string()});
  check_input_error({"voxel", box(), "--threads", "-2", "-o", out.string()});
}

// query, groups, rules, compare, render and view on a folder that has no readable
// decomposition.json: missing folder, a file instead of a folder, an empty folder,
// decomposition.json a folder or a FIFO.
TEST_CASE("CLI: a folder without a readable decomposition.json is a user error", "[cli]") {
  const fs::path base = temp_dir() / "no_json";
  fs::remove_all(base);
  fs::create_directories(base / "empty");
  fs::create_directories(base / "json_dir" / "decomposition.json");
  fs::create_directories(base / "fifo");
  REQUIRE(::mkfifo((base / "fifo" / "decomposition.json").c_str(), 0644) == 0);
  std::ofstream(base / "plain") << "x";
  const fs::path good = temp_dir() / "no_json_good";
  REQUIRE(run({"decompose", box(), "--r", "1/4", "-o", good.string()}).code == 0);
  for (const char* sub : {"missing", "plain", "empty", "json_dir", "fifo"}) {
    const std::string dir = (base / sub).string();
    check_input_error_soon({"query", dir, "--instances", "0"});
    check_input_error_soon({"groups", dir});
    check_input_error_soon({"rules", dir});
    check_input_error_soon({"compare", good.string(), dir});
    check_input_error_soon({"compare", dir, good.string()});
    check_input_error_soon({"render", dir});
    check_input_error_soon({"view", dir, "-o", (base / "view.html").string()});
  }
}

TEST_CASE("CLI: options that make no sense are refused", "[cli]") {
  const fs::path dir = temp_dir() / "nonsense";
  REQUIRE(run({"decompose", box(), "--r", "1/4", "-o", dir.string()}).code == 0);
  const std::string d = dir.string(), out = (temp_dir() / "nonsense_out").string();
  const std::vector<std::vector<std::string>> cases{
      {"decompose", box(), "--r", "", "-o", out},  // would silently fall back to --r-rel
      {"decompose", box(), "--r-rel", "", "-o", out},
      {"decompose", box(), "--r", "1/4", "--tolerance", "inf", "-o", out},
      {"decompose", box(), "--r", "1/4", "--tolerance", "nan", "-o", out},
      {"decompose", box(), "--r", "1/4", "--tolerance", "0", "-o", out},
      {"decompose", box(), "--r", "1/4", "--tolerance", "-0.1", "-o", out},
      {"decompose", box(), "--r", "1/4", "--oriented=3", "-o", out},
      {"decompose", box(), "--r", "1/4", "--json=0", "-o", out},
      {"decompose", box(), "--r", "1/4", "--no-carry=false", "-o", out},
      {"voxel", box(), "--reflections=1", "-o", out},
      {"voxel", box(), "--h", "", "-o", out},
      {"similar", box(), box(), "--no-png=1", "-o", out},
      {"render", d, "--highlight", "99999", "-o", out + ".png"},
      {"render", d, "--highlight", "-1", "-o", out + ".png"},
      {"render", box(), "--highlight", "0", "-o", out + ".png"},  // a plain mesh has no classes
      {"render", d, "--view", "", "-o", out + ".png"},
      {"render", d, "-o", ""},
      {"compare", d, d, "--k", "inf"},
      {"compare", d, d, "--k", "nan"},
      {"compare", d, d, "--csv", ""},
      {"validate", box(), "--resolutions", "64,64", "-o", out},
      {"validate", box(), "--resolutions", "64,", "-o", out},
      {"validate", box(), "--csv", "", "-o", out},
      {"query", d, "--class", "-3"},
      {"query", d, "--instances", ""},
      {"groups", d, "--json=yes"},
      {"rules", d, "-o", ""},
      {"verify", box(), d, "--margin", ""},
  };
  for (const auto& c : cases) check_input_error(c);
  CHECK(!fs::exists(out));
  CHECK(!fs::exists(out + ".png"));
  // Wrong wording: a resolution list is not an instance list.
  Run r = run({"validate", box(), "--resolutions", "a,b", "-o", out});
  CHECK(r.code == 2);
  CHECK(r.err.find("positive integers") != std::string::npos);
  CHECK(r.err.find("instance") == std::string::npos);
}

// An error is one line: warnings before it are dropped, control characters in paths escaped.
TEST_CASE("CLI: an error is one line", "[cli]") {
  // box_with_degenerate.off warns (one triangle dropped) before --r is read.
  const std::string out = (temp_dir() / "one_line_out").string();
  check_input_error({"decompose", engine_data("box_with_degenerate.off"), "--r", "abc", "-o", out});
  const fs::path nl = temp_dir() / "bad\nname.off";
  fs::copy_file(engine_data("truncated.off"), nl, fs::copy_options::overwrite_existing);
  Run r = run({"info", nl.string()});
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  CHECK(lines(r.err).size() == 1);
  CHECK(r.err.find("bad\\nname.off") != std::string::npos);
  // On success the warnings come, each on its line, a newline in a path escaped there too.
  const fs::path nl2 = temp_dir() / "warn\nname.off";
  fs::copy_file(engine_data("box_with_degenerate.off"), nl2, fs::copy_options::overwrite_existing);
  r = run({"decompose", nl2.string(), "--r", "1/4", "-o", out});
  CHECK(r.code == 0);
  REQUIRE(!lines(r.err).empty());
  for (const auto& l : lines(r.err)) CHECK(l.rfind("warning:", 0) == 0);
}

// Results are replaced only when complete: a write that fails (full disk, file-size limit), a kill
// in the middle of a write, or a folder that refuses files leaves the previous result as it was and
// no temporary behind.
TEST_CASE("CLI: a failed or killed write leaves the previous result intact", "[cli]") {
  const fs::path dir = temp_dir() / "atomic_out";
  fs::remove_all(dir);
  REQUIRE(run({"decompose", box(), "--r", "1/4", "-o", dir.string()}).code == 0);
  const std::string json = slurp(dir / "decomposition.json"), ply = slurp(dir / "tiles.ply");
  const std::set<std::string> names{"decomposition.json", "tiles.ply"};

  SECTION("decomposition.json a symlink to /dev/full (ENOSPC)") {
    fs::remove(dir / "decomposition.json");
    fs::create_symlink("/dev/full", dir / "decomposition.json");
    Run r = run({"decompose", box(), "--r", "1/3", "-o", dir.string()});
    INFO("stderr: " << r.err);
    CHECK(r.code == 4);
    CHECK(lines(r.err).size() == 1);
    CHECK(r.err.find("No space left on device") != std::string::npos);
    CHECK(slurp(dir / "tiles.ply") == ply);
    CHECK(fs::is_symlink(dir / "decomposition.json"));
    CHECK(entries(dir) == names);
    r = run({"compare", dir.string(), dir.string(), "--csv", "/dev/full"});
    CHECK(r.code == 2);  // decomposition.json is /dev/full: not a regular file
  }
  SECTION("a file-size limit (EFBIG) while writing") {
    Run r = run_in({}, "sh -c 'ulimit -f 16; exec \"$0\" \"$@\"'", {"decompose", box(), "--r", "1/3", "-o", dir.string()});
    INFO("stderr: " << r.err);
    CHECK(r.code == 4);
    CHECK(lines(r.err).size() == 1);
    CHECK(slurp(dir / "decomposition.json") == json);
    CHECK(slurp(dir / "tiles.ply") == ply);
    CHECK(entries(dir) == names);
  }
  SECTION("killed while blocked in the middle of a write") {
    // decomposition.json is a FIFO nobody reads: the CLI fills the pipe and blocks inside its
    // write, after tiles.ply was written to its temporary. SIGKILL then.
    fs::remove(dir / "decomposition.json");
    REQUIRE(::mkfifo((dir / "decomposition.json").c_str(), 0644) == 0);
    const int rd = ::open((dir / "decomposition.json").c_str(), O_RDONLY | O_NONBLOCK);
    REQUIRE(rd >= 0);
    {
      Child c({"decompose", scenes::data_path("keep.off"), "--r", "1/4", "-o", dir.string()}, {});
      const bool full = eventually(120, [&] {
        int n = 0;
        return ::ioctl(rd, FIONREAD, &n) == 0 && n >= 65536;
      });
      CHECK(full);
      ::kill(c.pid, SIGKILL);
      REQUIRE(c.wait(10));
    }
    ::close(rd);
    CHECK(slurp(dir / "tiles.ply") == ply);
    CHECK(entries(dir) == names);
  }
  SECTION("a folder that refuses new files") {
    // Root ignores permission bits: then a folder of sysfs, which refuses files to everyone.
    std::string target = (dir / "locked").string();
    if (::geteuid() == 0) {
      target = "/sys/kernel";
      if (!fs::is_directory(target) || ::open(target.c_str(), O_TMPFILE | O_WRONLY, 0600) >= 0) return;
    } else {
      fs::create_directories(target);
      fs::permissions(target, fs::perms::owner_read | fs::perms::owner_exec);
    }
    check_input_error({"decompose", box(), "--r", "1/4", "-o", target});
    check_input_error({"rules", dir.string(), "-o", target + "/rules.json"});
    check_input_error({"render", dir.string(), "-o", target + "/x.png"});
  }
  SECTION("a complete run replaces both files") {
    Run r = run({"decompose", box(), "--r", "1/3", "-o", dir.string()});
    CHECK(r.code == 0);
    CHECK(slurp(dir / "decomposition.json") != json);
    CHECK(entries(dir) == names);
  }
}

// CORE's diagnostics directory (src/util/core_sandbox.hpp) is removed even when the process is killed:
// its watcher removes it once the pipe from the killed process closes.
TEST_CASE("CLI: no CORE sandbox directory survives a kill", "[cli]") {
  const fs::path tmp = temp_dir() / "sandbox_kill_tmp", out = temp_dir() / "sandbox_kill_out";
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  Child c({"decompose", scenes::data_path("castle.off"), "-o", out.string()}, {"TMPDIR=" + tmp.string()});
  REQUIRE(eventually(120, [&] { return !fs::is_empty(tmp); }));
  ::kill(c.pid, SIGKILL);
  REQUIRE(c.wait(10));
  CHECK(eventually(10, [&] { return fs::is_empty(tmp); }));
  CHECK(!fs::exists(out / "decomposition.json"));
}

// Ctrl-C during the overlay: exit 130 within seconds (the engine polls check_stop(); 0.6 s here),
// "error: interrupted" as the only error line, the previous result untouched and no temporary
// directory left. The bound is generous for loaded machines.
TEST_CASE("CLI: SIGINT during a long decompose exits 130 and replaces nothing", "[cli][interrupt]") {
  const fs::path tmp = temp_dir() / "sigint_tmp", out = temp_dir() / "sigint_out";
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  REQUIRE(run({"decompose", box(), "--r", "1/4", "-o", out.string()}).code == 0);
  const std::string json = slurp(out / "decomposition.json"), ply = slurp(out / "tiles.ply");
  Child c({"decompose", scenes::data_path("castle.off"), "-o", out.string()},
          {"TMPDIR=" + tmp.string(), "MICROTILES_PROGRESS=1"});
  REQUIRE(eventually(300, [&] { return slurp(c.err).find("regions and overlay") != std::string::npos; }));
  ::kill(c.pid, SIGINT);
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(c.wait(900));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO("exit " << c.code() << " " << seconds << " s after SIGINT");
  const std::string err = slurp(c.err);
  INFO("stderr: " << err);
  CHECK(c.code() == 130);
  CHECK(seconds < 15);
  const auto l = lines(err);
  REQUIRE(!l.empty());
  CHECK(l.back() == "error: interrupted");
  for (size_t i = 0; i + 1 < l.size(); ++i) CHECK(l[i].rfind("[microtiles] ", 0) == 0);  // progress only
  CHECK(slurp(out / "decomposition.json") == json);
  CHECK(slurp(out / "tiles.ply") == ply);
  CHECK(entries(out) == std::set<std::string>{"decomposition.json", "tiles.ply"});
  CHECK(eventually(10, [&] { return fs::is_empty(tmp); }));
}

// SIGTERM (e.g. from `timeout`) is handled like Ctrl-C: exit 128 + 15, nothing written.
TEST_CASE("CLI: SIGTERM during a decompose exits 143 and writes nothing", "[cli][interrupt]") {
  const fs::path out = temp_dir() / "sigterm_out";
  fs::remove_all(out);
  Child c({"decompose", scenes::data_path("castle.off"), "-o", out.string()}, {"MICROTILES_PROGRESS=1"});
  REQUIRE(eventually(300, [&] { return slurp(c.err).find("candidates...") != std::string::npos; }));
  ::kill(c.pid, SIGTERM);
  REQUIRE(c.wait(60));
  INFO("stderr: " << slurp(c.err));
  CHECK(c.code() == 143);
  CHECK(lines(slurp(c.err)).back() == "error: interrupted");
  CHECK(!fs::exists(out));
}

// ---- progress (include/microtiles/progress.hpp, apps/progress_line.cpp) ----

// box_2x3x5 in the default convention has 6 sheets (one per face plane), each with a discrete
// region (its corners), so the overlay reports 6 sheets and --verbose prints 6 per-sheet lines.
TEST_CASE("CLI: progress is silent off a terminal, and --verbose prints stages and diagnostics", "[cli][progress]") {
  const fs::path out = temp_dir() / "progress_out";
  const Run quiet = run({"decompose", box(), "--r", "1/4", "-o", out.string()});
  CHECK(quiet.code == 0);
  CHECK(quiet.err.empty());
  const Run loud = run({"decompose", box(), "--r", "1/4", "-o", out.string(), "--verbose"});
  INFO("stderr: " << loud.err);
  CHECK(loud.code == 0);
  const auto l = lines(loud.err);
  int sheets = 0;
  for (const auto& line : l) {
    CHECK(line.rfind("[microtiles] ", 0) == 0);
    sheets += line.rfind("[microtiles]   sheet ", 0) == 0;
  }
  CHECK(sheets == 6);
  CHECK(loud.err.find("[microtiles] slippage: 6/6 done in ") != std::string::npos);
  CHECK(loud.err.find("[microtiles] regions and overlay: 6/6 done in ") != std::string::npos);
  for (const char* stage : {"candidates", "instances", "adjacency", "classes", "docking images", "slippable classes"})
    CHECK(loud.err.find(std::string("[microtiles] ") + stage + "...\n") != std::string::npos);
  CHECK(loud.err.find("[microtiles] writing " + out.string() + ": done in ") != std::string::npos);
  // The readers' stages (quadratic in repetition when the compact form is expanded): silent off
  // a terminal, shown by --verbose, in the commands that read a decomposition.
  for (const char* cmd : {"groups", "query", "rules"}) {
    std::vector<std::string> args{cmd, out.string()};
    if (std::string(cmd) == "query") args.insert(args.end(), {"--class", "0"});
    const Run plain = run(args);
    INFO(cmd << " stderr: " << plain.err);
    CHECK(plain.code == 0);
    CHECK(plain.err.empty());
    args.push_back("--verbose");
    const Run told = run(args);
    INFO(cmd << " --verbose stderr: " << told.err);
    CHECK(told.code == 0);
    const std::string json = out.string() + "/decomposition.json";
    CHECK(told.err.find("[microtiles] reading " + json + ": done in ") != std::string::npos);
    CHECK(told.err.find("[microtiles] F_o from the compact form: done in ") != std::string::npos);
  }
}

// On a terminal (a pseudo-terminal here): one line per stage, redrawn in place with "\r" and
// erase-line, ending in its final state; no diagnostics without --verbose.
TEST_CASE("CLI: progress on a terminal is one updating line per stage", "[cli][progress]") {
  const fs::path out = temp_dir() / "progress_tty_out";
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 1);  // the summary: only stderr stays on the terminal
    std::vector<std::string> argv{MICROTILES_CLI, "decompose", box(), "--r", "1/4", "-o", out.string()};
    std::vector<char*> a;
    for (auto& s : argv) a.push_back(s.data());
    a.push_back(nullptr);
    ::execv(a[0], a.data());
    ::_exit(127);
  }
  std::string tty;
  char buf[4096];
  for (ssize_t n; (n = ::read(master, buf, sizeof buf)) > 0;) tty.append(buf, size_t(n));  // EIO at the end
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(master);
  INFO("terminal: " << tty);
  CHECK((WIFEXITED(status) && WEXITSTATUS(status) == 0));
  // The terminal turns "\n" into "\r\n".
  CHECK(tty.find("\r\x1b[K[microtiles] regions and overlay 6/6 [########################] ") != std::string::npos);
  CHECK(tty.find("\r\x1b[K[microtiles] slippage 6/6 [########################] ") != std::string::npos);
  CHECK(tty.find("sheet ") == std::string::npos);
  CHECK(tty.find("error") == std::string::npos);
}
