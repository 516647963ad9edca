#pragma once

namespace regnet {

// glibc malloc tuning (no mmap for large blocks, a high
// trim threshold): large buffers allocated afresh (LibTorch's activations,
// rendered images) otherwise page-fault on every use. Process-wide; commands
// call it at the start of training, inference or rendering. No effect off
// glibc.
void TuneMalloc();

}  // namespace regnet
