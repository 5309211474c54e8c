// Output files that are replaced only when complete (SPEC §4): a result is written to a
// temporary file in its target's folder, flushed to disk, and renamed over the target, so an
// interruption, a full disk or an exception leaves the previous file intact and never a truncated
// one. Linux: the temporary is unnamed (O_TMPFILE) where the filesystem allows it, so even a kill
// leaves nothing behind; elsewhere it is ".NAME.tmp-*" next to the target.
#pragma once
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "microtiles/export.hpp"  // OutputError
#include "util/text.hpp"          // printable

namespace microtiles {


// Checks early, creating nothing, that `dir` (option `what`, e.g. "-o") is an output folder or can
// be made one: a bad -o then fails before any work, and an interrupted run leaves no empty folder.
// Throws InputError / OutputError.
void check_output_dir(const std::string& dir, const std::string& what);
// Creates `dir` and its parents if missing (then probes it as check_output_dir does).
void make_output_dir(const std::string& dir, const std::string& what);

// Checks early that the output file `path` (option `what`) can be written: not empty, not a
// folder, its folder exists and accepts new files. Throws InputError.
void check_output_file(const std::string& path, const std::string& what);

// One output file. Write to stream(); commit() makes it the target. Destroyed uncommitted, the
// temporary vanishes and the target is untouched. A symlinked target is followed (the link stays);
// an existing target that is not a regular file (/dev/null, a FIFO) is written in place, since
// renaming over a device is wrong; write errors are reported either way.
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path);
  ~AtomicFile();
  std::ostream& stream();
  // Flushes and syncs the temporary; throws OutputError on any write error. commit() calls it.
  void finish();
  // Renames the complete file over the target. Throws InputError / OutputError.
  void commit();
  const std::string& path() const;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Files replaced together: every one is written and flushed before the first is renamed, and
// none is renamed once a stop was requested (src/util/cancel.hpp). Renamed in the order added.
class OutputSet {
 public:
  std::ostream& add(const std::string& path);
  void commit();

 private:
  std::vector<std::unique_ptr<AtomicFile>> files_;
};

// AtomicFile for a whole text.
void write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace microtiles
