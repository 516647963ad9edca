#include "loaders/io/exr_depth.h"

#include <mutex>

#include "core/util/check.h"
#include "core/util/dynamic_library.h"

namespace regnet {
namespace {

const ExrDepthCodec& OpenExrDepthCodec() {
  const std::string path = FindOnDemandLibrary(
      REGNET_EXR_LIBRARY_NAME, REGNET_EXR_LIBRARY_DIR, kExrLibraryEnv);
  try {
    const DynamicLibrary library = DynamicLibrary::Open(path);
    const auto entry = reinterpret_cast<ExrDepthCodecEntry>(
        library.Symbol(REGNET_EXR_LIBRARY_ENTRY));
    const ExrDepthCodec* codec = entry(kExrDepthCodecAbiVersion);
    REGNET_CHECK(codec != nullptr)
        << path << " is from another build of the suite";
    return *codec;
  } catch (const Error& e) {
    REGNET_THROW() << "EXR depth files need OpenImageIO's library: " << e.what()
                   << " (set " << kExrLibraryEnv << " to its path)";
  }
}

}  // namespace

const ExrDepthCodec& GetExrDepthCodec() {
  static std::mutex mutex;
  static const ExrDepthCodec* codec = nullptr;
  std::lock_guard<std::mutex> lock(mutex);
  if (codec == nullptr) codec = &OpenExrDepthCodec();
  return *codec;
}

}  // namespace regnet
