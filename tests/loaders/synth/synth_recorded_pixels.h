#pragma once

// The pixels the synthetic generator is held to
// (tests/loaders/synth/synth_generator_test.cc, and synth_scalar_test.cc for
// the build without SSE2).

#include <cstdint>

#include "core/util/fnv1a.h"
#include "loaders/synth/synth_generator.h"

namespace regnet {

// The recorded pixels come from x86-64 CPUs with FMA and AVX2, where glibc's
// libm runs its FMA variants of sin, cos, exp, log and pow; other CPUs take
// other code paths, which may round a last bit differently.
inline bool LibmMatchesTheRecording() {
#if defined(__x86_64__) && defined(__GLIBC__)
  return __builtin_cpu_supports("fma") && __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}
constexpr const char* kOtherLibm =
    "the recorded pixels were made on x86-64 with FMA / AVX2 and glibc; this "
    "platform's libm may round differently";

// One generator run and the FNV-1a 64 of every image and depth byte (float32,
// little-endian) of its first pairs.
struct RecordedRun {
  uint64_t seed;
  int width, height;
  const char* motion;
  int taps;
  bool photometric;
  int pairs;
  uint64_t hash;
};

// Recorded after spheres were shaded in float lanes (the last change of the
// pixels, when samples/data was re-made). Covers 256x192 and 640x480, the
// small-motion preset with 2 texture taps, and views without photometric
// changes. A mismatch on another platform means it renders other pixels, so the
// bundled sample and the shipped models' training data are not reproduced there
// either.
inline constexpr RecordedRun kRecordedRuns[] = {
    {7, 256, 192, "demon", 4, true, 6, 0x630bdd763187ef36ull},
    {8, 640, 480, "demon", 4, true, 2, 0xf63df3406bdd1db6ull},
    {9, 256, 192, "small", 2, true, 6, 0x24b7151d71087b0aull},
    {10, 256, 192, "demon", 4, false, 4, 0x009d158c4ba6e34full},
};

inline uint64_t HashOfRun(const RecordedRun& run) {
  SynthOptions options;
  options.width = run.width;
  options.height = run.height;
  options.motion = SynthMotionPreset::ByName(run.motion);
  options.render.max_anisotropic_taps = run.taps;
  options.photometric.enabled = run.photometric;
  const SynthGenerator generator(run.seed, options);
  uint64_t h = kFnv1a64Basis;
  for (int i = 0; i < run.pairs; ++i) {
    const ImagePair pair = generator.Generate(i);
    for (const Frame* f : {&pair.v0, &pair.v1}) {
      h = Fnv1a64(f->image.data(), f->image.size(), h);
      h = Fnv1a64(f->depth.data(), f->depth.size() * sizeof(float), h);
    }
  }
  return h;
}

}  // namespace regnet
