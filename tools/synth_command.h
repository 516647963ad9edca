#pragma once

#include <cstdint>
#include <string>

namespace regnet {

// `regnet synth --out FILE --pairs N`: synthetic DeMoN-format pairs.
struct SynthCommandOptions {
  // The output (--out): NAME.h5 for a DeMoN file, else a directory.
  std::string out;
  // Number of pairs (--pairs), in kPairCountRange (tools/command_util.h).
  int64_t pairs = 0;
  // Generator seed (--seed); pair i depends only on (seed, i).
  uint64_t seed = 0;
  // Image size "WxH" (--size).
  std::string size = "256x192";
  // Motion preset (--motion): demon or small.
  std::string motion = "demon";
  // Directory of texture images used besides the procedural ones (--textures;
  // "" = procedural only).
  std::string textures;
  // No per-view photometric changes (--no-photometric).
  bool no_photometric = false;
  // Rendering threads (--jobs), in kJobsRange; the output does not depend on
  // it.
  int jobs = 1;
  // Lossless WebP images (--lossless).
  bool lossless = false;
  // libwebp effort of the lossy images (--webp-method), 0 (fastest) .. 6
  // (smallest). At 256x192, method 0 encodes about 2.5x faster than libwebp's
  // default 4 at the same PSNR (within 0.1 dB) and about 7 % more bytes
  // (docs/BENCHMARKS.md, "Synthetic pairs").
  int webp_method = 0;
  // No progress bar (--quiet).
  bool quiet = false;
  // Replace an existing --out (--force); without it one is refused.
  bool force = false;

  void Check() const;
};

// Renders the pairs and writes them in index order, so a seed gives the same
// file at any number of jobs; prints one closing line with the rate, the mean
// co-visibility and the number of redrawn poses on stdout.
void SynthCommand(const SynthCommandOptions& options);

}  // namespace regnet
