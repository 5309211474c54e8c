// One libFuzzer target per reader (built by -DMICROTILES_FUZZ=ON with clang: CMakeLists.txt,
// scripts/fuzz.sh). MICROTILES_FUZZ_TARGET names it (tests/fuzz/entry_points.hpp). An exception
// other than InputError, a crash, a sanitizer report or a broken invariant is a finding.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <streambuf>
#include <string>

#include "entry_points.hpp"

namespace {
// Discards everything: Scene cleaning warns on std::cerr, thousands of times a second.
struct NullBuffer : std::streambuf {
  int overflow(int c) override { return c; }
};
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  static NullBuffer null;
  std::cerr.rdbuf(&null);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string message;
  const auto outcome = microtiles_fuzz::run(MICROTILES_FUZZ_TARGET,
                                            std::string_view(reinterpret_cast<const char*>(data), size), &message);
  if (outcome == microtiles_fuzz::Outcome::Internal) {
    std::fprintf(stderr, "internal error (not an InputError): %s\n", message.c_str());
    std::abort();
  }
  return 0;
}
