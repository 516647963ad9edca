// Texture::SampleQuadPairAvx2: the texture filter (texture_lanes.h) for two
// quads in the eight lanes of simd::F8 (lanes 0-3: quad0, 4-7: quad1). Only
// this file is compiled with -mavx2 (loaders/synth/CMakeLists.txt), and
// Texture::SampleQuads calls it only where the CPU has AVX2. The file is built
// without FMA and with -ffp-contract=off, so no product and sum are fused and
// each lane does the SSE2 filter's operations (the recorded-pixel tests run
// both).
#include "loaders/synth/simd_lanes.h"
#include "loaders/synth/texture_lanes.h"

namespace regnet {

void Texture::SampleQuadPairAvx2(const Quad& quad0, const Quad& quad1,
                                 int max_taps, QuadRgb* out0, QuadRgb* out1) {
  const Quad* const quads[2] = {&quad0, &quad1};
  QuadRgb* const outs[2] = {out0, out1};
  SampleLanes<simd::F8>(quads, max_taps, outs);
}

}  // namespace regnet
