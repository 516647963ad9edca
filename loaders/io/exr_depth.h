#pragma once

// One-channel float depth maps in OpenEXR files, through OpenImageIO.
// OpenImageIO is linked only into libregnet_exr.so, which GetExrDepthCodec()
// opens on the first EXR read or write: loading OpenImageIO costs about a
// second of start-up, which every command that opens a dataset (`info` on a
// DeMoN file included) would otherwise pay.

#include <string>

#include "core/geometry/image.h"

namespace regnet {

// What libregnet_exr.so provides.
class ExrDepthCodec {
 public:
  virtual ~ExrDepthCodec() = default;

  // Writes `depth` as one float channel "Y" (what OpenImageIO and OpenCV
  // expect of a one-channel EXR), zip-compressed, without a capture date (the
  // same depth gives the same file). Throws regnet::Error naming the path.
  virtual void Write(const std::string& path, const ImageF& depth) const = 0;
  // Reads the first channel of a 2-D EXR (non-finite values as stored);
  // `channels` gets the file's channel count. Throws regnet::Error naming the
  // path for a file it cannot read or a volume.
  virtual ImageF Read(const std::string& path, int* channels) const = 0;
};

// The C entry point of libregnet_exr.so: its codec when `abi_version` is the
// kExrDepthCodecAbiVersion it was built with, nullptr otherwise.
#define REGNET_EXR_LIBRARY_ENTRY "RegnetExrDepthCodec"
constexpr int kExrDepthCodecAbiVersion = 1;
extern "C" {
using ExrDepthCodecEntry = const ExrDepthCodec* (*)(int abi_version);
}

// The environment variable that overrides where libregnet_exr.so is looked
// for (FindOnDemandLibrary, core/util/dynamic_library.h: else beside the
// running executable, else REGNET_LIBRARY_RELATIVE_DIR from it).
constexpr const char kExrLibraryEnv[] = "REGNET_EXR_LIBRARY";

// Opens libregnet_exr.so once per process (thread-safe); throws
// regnet::Error naming the path and dlerror() when it is missing or fails to
// load (again on every call).
const ExrDepthCodec& GetExrDepthCodec();

}  // namespace regnet
