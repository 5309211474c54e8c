// A parked thread pool shared by the exact engine and the voxel method (private header).
#pragma once
#include <functional>

namespace microtiles {

// Runs f(0), ..., f(n-1) on `threads` threads (the caller is one of them). Workers are created
// once and parked forever, never destroyed: CORE keeps its numbers in thread-local memory pools,
// and a pool must outlive every number allocated from it (results cross threads). The first
// exception thrown by f is rethrown in the caller.
void parallel_for(int n, int threads, const std::function<void(int)>& f);

}  // namespace microtiles
