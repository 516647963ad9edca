#pragma once

#include <functional>

namespace regnet {

// Runs fn(i) for i in [0, n) on up to num_threads threads (1 = inline, in
// order). Indices are handed out dynamically. The first exception thrown by fn
// stops the hand-out and is rethrown on the calling thread after all threads
// joined.
void ParallelFor(int n, int num_threads, const std::function<void(int)>& fn);

}  // namespace regnet
