// CORE, CGAL's exact number type, writes its diagnostics with core_error()
// (CGAL/CORE/CoreAux_impl.h): it appends them to the file "Core_Diagnostics" in the *working
// directory* (CORE_DIAGFILE is a constant, not a setting) and calls exit(1) when it cannot open it
// (a read-only working directory). There is no way to point it elsewhere, so a CoreSandbox makes
// the working directory a private temporary directory while the engine runs.
//
// - Nested and concurrent sandboxes share one directory (reference counted); the caller's working
//   directory comes back when the last one ends. Resolve relative paths before entering.
// - The directory is removed when the last sandbox ends; if the process dies first (a crash,
//   SIGKILL, CORE's own exit(1)), a watcher process (/bin/sh, its own session) that waits on a pipe
//   from this process removes it, since the kernel closes the pipe however the process ends.
// - Each distinct CORE warning is reported once on std::cerr as "warning: ..." when the last
//   sandbox ends, except "possible negative sqrt!", which is harmless (see core_sandbox.cpp).
#pragma once

namespace microtiles {

class CoreSandbox {
 public:
  CoreSandbox();
  ~CoreSandbox();
  CoreSandbox(const CoreSandbox&) = delete;
  CoreSandbox& operator=(const CoreSandbox&) = delete;
};

}  // namespace microtiles
