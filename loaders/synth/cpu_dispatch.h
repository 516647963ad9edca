#pragma once

namespace regnet {

// Whether the synthetic renderer and the texture filter take their AVX2 paths:
// the build has them (x86-64 with GCC or Clang), the CPU has AVX2 and the
// environment does not set REGNET_DISABLE_AVX2 (read once, at the first call).
// Both paths give the same bits; the switch exists for tests and timing.
bool UseAvx2();

}  // namespace regnet
