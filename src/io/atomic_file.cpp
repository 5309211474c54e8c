// See atomic_file.hpp.
#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <streambuf>
#include <system_error>

#include "util/cancel.hpp"
#include "microtiles/scene.hpp"

namespace microtiles {

namespace fs = std::filesystem;

namespace {

std::string reason(int e) { return std::system_category().message(e); }

// The disk or the system failed (exit 4), as opposed to a target that cannot be written (exit 2).
bool system_failure(int e) { return e == ENOSPC || e == EDQUOT || e == EIO || e == EFBIG || e == ENOMEM; }

[[noreturn]] void fail(int e, const std::string& what) {
  const std::string m = what + ": " + reason(e);
  if (system_failure(e)) throw OutputError(m);
  throw InputError(m);
}

// Writing into an opened temporary failed: always the system's fault (exit 4).
[[noreturn]] void fail_write(int e, const std::string& what) { throw OutputError(what + ": " + reason(e)); }

std::string parent_of(const std::string& target) {
  const std::string p = fs::path(target).parent_path().string();
  return p.empty() ? std::string(".") : p;
}

// The target a (possibly dangling) symlink names; anything else as given.
std::string resolve(const std::string& path) {
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return path;
  std::error_code ec;
  const fs::path t = fs::weakly_canonical(path, ec);
  return ec ? path : t.string();
}

// linkat() of an O_TMPFILE needs /proc/self/fd (without CAP_DAC_READ_SEARCH).
bool unnamed_temporaries() {
  static const bool ok = ::access("/proc/self/fd", X_OK) == 0;
  return ok;
}

std::string temp_name(const std::string& dir, const std::string& base) {
  static std::atomic<unsigned> counter{0};
  return (fs::path(dir) / ("." + base.substr(0, 100) + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++)))
      .string();
}

// A new named file in `dir` (O_EXCL: never someone else's). Returns -1 with errno set.
int create_named(const std::string& dir, const std::string& base, std::string* name) {
  for (int attempt = 0; attempt < 1000; ++attempt) {
    *name = temp_name(dir, base);
    const int fd = ::open(name->c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

// An unnamed file in `dir` (-1: not supported there; errno tells).
int create_unnamed(const std::string& dir) {
#ifdef O_TMPFILE
  if (unnamed_temporaries()) return ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
#endif
  errno = EOPNOTSUPP;
  return -1;
}

// Throws unless a new file can be created in `dir` (the real test: root ignores modes).
void probe_writable(const std::string& dir, const std::string& what) {
  int fd = create_unnamed(dir);
  if (fd < 0) {  // not supported there, or a real error: a named file tells which
    std::string name;
    fd = create_named(dir, "probe", &name);
    if (fd >= 0) ::unlink(name.c_str());
  }
  if (fd < 0) fail(errno, what);
  ::close(fd);
}

void sync_dir(const std::string& dir) {  // best effort: makes the rename itself durable
  const int d = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (d < 0) return;
  ::fsync(d);
  ::close(d);
}

// A stream buffer over a file descriptor that remembers the first write error (errno).
class FdBuf : public std::streambuf {
 public:
  explicit FdBuf(int fd) : fd_(fd), buf_(1 << 16) { setp(buf_.data(), buf_.data() + buf_.size()); }
  int error() const { return err_; }

 protected:
  int overflow(int c) override {
    if (!drain()) return traits_type::eof();
    if (c != traits_type::eof()) {
      *pptr() = char(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (n < std::streamsize(epptr() - pptr())) {
      std::copy(s, s + n, pptr());
      pbump(int(n));
      return n;
    }
    return drain() && write_all(s, size_t(n)) ? n : 0;
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  bool drain() {
    const size_t n = size_t(pptr() - pbase());
    setp(buf_.data(), buf_.data() + buf_.size());
    return write_all(buf_.data(), n);
  }
  bool write_all(const char* p, size_t n) {
    while (n > 0 && err_ == 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno != EINTR) err_ = errno;
        continue;
      }
      p += w;
      n -= size_t(w);
    }
    return err_ == 0;
  }
  int fd_, err_ = 0;
  std::vector<char> buf_;
};

}  // namespace

// ---- output folders and files ----

namespace {

// The levels of `dir` that do not exist yet, deepest first; throws when an existing one is not a
// folder or cannot be looked at (ENAMETOOLONG, EACCES).
std::vector<std::string> missing_levels(const std::string& dir_in, const std::string& what, std::string* existing) {
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  const std::string shown = printable(dir_in);
  std::vector<std::string> missing;
  struct stat st;
  for (fs::path q = dir;; q = q.parent_path()) {
    if (q.empty()) {
      *existing = ".";
      break;
    }
    if (::stat(q.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) {
        if (missing.empty()) throw InputError(shown + " exists and is not a folder (" + what + " names the output folder)");
        throw InputError("cannot create output folder " + shown + ": " + printable(q.string()) + " is not a folder");
      }
      *existing = q.string();
      break;
    }
    if (errno != ENOENT) fail(errno, "cannot create output folder " + shown);
    missing.push_back(q.string());
    if (q == q.parent_path()) break;
  }
  return missing;
}

}  // namespace

void check_output_dir(const std::string& dir, const std::string& what) {
  if (dir.empty()) throw InputError(what + ": empty path");
  std::string existing;
  const auto missing = missing_levels(dir, what, &existing);
  probe_writable(existing, (missing.empty() ? "cannot write into output folder " : "cannot create output folder ") +
                               printable(dir));
}

void make_output_dir(const std::string& dir, const std::string& what) {
  if (dir.empty()) throw InputError(what + ": empty path");
  std::string existing;
  const auto missing = missing_levels(dir, what, &existing);
  for (auto it = missing.rbegin(); it != missing.rend(); ++it)
    if (::mkdir(it->c_str(), 0777) != 0 && errno != EEXIST) fail(errno, "cannot create output folder " + printable(dir));
  probe_writable(dir, "cannot write into output folder " + printable(dir));
}

void check_output_file(const std::string& path, const std::string& what) {
  if (path.empty()) throw InputError(what + ": empty path");
  const std::string shown = printable(path), target = resolve(path);
  struct stat st;
  if (::stat(target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw InputError(shown + " is a folder (" + what + " names a file)");
    if (!S_ISREG(st.st_mode)) return;  // a device or FIFO: written in place
  } else if (errno != ENOENT) {
    fail(errno, "cannot write " + shown);
  }
  const std::string dir = parent_of(target);
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw InputError("cannot write " + shown + ": no folder " + printable(dir));
  probe_writable(dir, "cannot write " + shown);
}

// ---- AtomicFile ----

struct AtomicFile::Impl {
  std::string path, shown, target, dir, temp;  // temp: a named temporary to remove
  int fd = -1;
  bool in_place = false, unnamed = false, finished = false, committed = false;
  std::unique_ptr<FdBuf> buf;
  std::unique_ptr<std::ostream> os;
};

AtomicFile::AtomicFile(const std::string& path) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.shown = printable(path);
  if (path.empty()) throw InputError("empty output path");
  m.target = resolve(path);
  struct stat st;
  bool keep_mode = false;
  if (::stat(m.target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw InputError("cannot write " + m.shown + ": it is a folder");
    if (!S_ISREG(st.st_mode)) {
      m.in_place = true;
      m.fd = ::open(m.target.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
      if (m.fd < 0) fail(errno, "cannot write " + m.shown);
    }
    keep_mode = true;
  } else if (errno != ENOENT) {
    fail(errno, "cannot write " + m.shown);
  }
  if (!m.in_place) {
    m.dir = parent_of(m.target);
    m.fd = create_unnamed(m.dir);
    m.unnamed = m.fd >= 0;
    if (m.fd < 0) m.fd = create_named(m.dir, fs::path(m.target).filename().string(), &m.temp);
    if (m.fd < 0) fail(errno, "cannot write " + m.shown);
    if (keep_mode) ::fchmod(m.fd, st.st_mode & 07777);  // a replaced file keeps its permissions
  }
  m.buf = std::make_unique<FdBuf>(m.fd);
  m.os = std::make_unique<std::ostream>(m.buf.get());
}

AtomicFile::~AtomicFile() {
  Impl& m = *impl_;
  if (m.fd >= 0) ::close(m.fd);
  if (!m.committed && !m.temp.empty()) ::unlink(m.temp.c_str());
}

std::ostream& AtomicFile::stream() { return *impl_->os; }
const std::string& AtomicFile::path() const { return impl_->path; }

void AtomicFile::finish() {
  Impl& m = *impl_;
  if (m.finished) return;
  m.os->flush();
  if (m.buf->error()) fail_write(m.buf->error(), "cannot write " + m.shown);
  if (::fsync(m.fd) != 0 && !(m.in_place && (errno == EINVAL || errno == EROFS || errno == ENOTSUP)))
    fail_write(errno, "cannot write " + m.shown);
  m.finished = true;
}

void AtomicFile::commit() {
  Impl& m = *impl_;
  if (m.committed) return;
  finish();
  if (m.unnamed) {  // give the unnamed file a name next to the target, then rename that
    const std::string proc = "/proc/self/fd/" + std::to_string(m.fd);
    const std::string base = fs::path(m.target).filename().string();
    for (int attempt = 0;; ++attempt) {
      m.temp = temp_name(m.dir, base);
      if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, m.temp.c_str(), AT_SYMLINK_FOLLOW) == 0) break;
      const int e = errno;
      m.temp.clear();
      if (e != EEXIST || attempt > 1000) fail(e, "cannot write " + m.shown);
    }
  }
  const int fd = m.fd;
  m.fd = -1;
  if (::close(fd) != 0 && errno != EINTR) fail_write(errno, "cannot write " + m.shown);
  if (!m.in_place) {
    if (::rename(m.temp.c_str(), m.target.c_str()) != 0) fail(errno, "cannot replace " + m.shown);
    m.temp.clear();
    sync_dir(m.dir);
  }
  m.committed = true;
}

// ---- OutputSet ----

std::ostream& OutputSet::add(const std::string& path) {
  files_.push_back(std::make_unique<AtomicFile>(path));
  return files_.back()->stream();
}

void OutputSet::commit() {
  for (auto& f : files_) f->finish();
  check_stop();  // interrupted before the first rename: the previous result stays whole
  for (auto& f : files_) f->commit();
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
  AtomicFile f(path);
  f.stream().write(bytes.data(), std::streamsize(bytes.size()));
  f.commit();
}

}  // namespace microtiles
