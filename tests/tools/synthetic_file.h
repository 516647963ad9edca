#pragma once

// A DeMoN .h5 file of synthetic pairs for the command tests: small motion, no
// photometric change, lossless images, so that registrations of it converge.

#include <cstdint>
#include <string>

#include "loaders/io/dataset.h"
#include "loaders/synth/synth_generator.h"

namespace regnet {
namespace test {

// Writes pairs 0 .. num_pairs - 1 of generator `seed` at width x height to
// `path` and returns the path.
inline std::string WriteSyntheticFile(const std::string& path, int width,
                                      int height, uint64_t seed,
                                      int num_pairs) {
  SynthOptions options;
  options.width = width;
  options.height = height;
  options.motion = SynthMotionPreset::Small();
  options.photometric.enabled = false;
  const SynthGenerator generator(seed, options);
  WriteOptions write;
  write.lossless = true;
  auto writer = CreatePairWriter(path, write);
  for (int i = 0; i < num_pairs; ++i) writer->Write(generator.Generate(i));
  writer->Commit();
  return path;
}

}  // namespace test
}  // namespace regnet
