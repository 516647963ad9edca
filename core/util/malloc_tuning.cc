#include "core/util/malloc_tuning.h"

// <cstdlib> defines __GLIBC__ on glibc (through <features.h>); without a libc
// header the test below would silently compile TuneMalloc to nothing.
#include <cstdlib>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace regnet {

void TuneMalloc() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace regnet
