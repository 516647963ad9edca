#pragma once

// A small texture bank for the synthetic generator's tests.

#include "loaders/synth/procedural_texture.h"

namespace regnet {
namespace test {

// Eight procedural textures of 64x64 texels.
inline TextureBankOptions SmallBank() {
  TextureBankOptions options;
  options.num_procedural = 8;
  options.procedural.size = 64;
  return options;
}

}  // namespace test
}  // namespace regnet
