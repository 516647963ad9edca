#include "loaders/synth/cpu_dispatch.h"

#include <cstdlib>

namespace regnet {

bool UseAvx2() {
#if defined(REGNET_HAVE_AVX2_PATHS)
  static const bool use = __builtin_cpu_supports("avx2") &&
                          std::getenv("REGNET_DISABLE_AVX2") == nullptr;
  return use;
#else
  return false;
#endif
}

}  // namespace regnet
