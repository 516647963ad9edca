#include "core/methods/learned_library.h"

#include <mutex>

#include "core/util/check.h"
#include "core/util/dynamic_library.h"

namespace regnet {

std::string LearnedLibraryPath() {
  return FindOnDemandLibrary(REGNET_LEARNED_LIBRARY_NAME,
                             REGNET_LEARNED_LIBRARY_DIR, kLearnedLibraryEnv);
}

const LearnedLibrary& OpenLearnedLibrary(const std::string& path) {
  try {
    const DynamicLibrary library = DynamicLibrary::Open(path);
    const auto entry = reinterpret_cast<LearnedLibraryEntry>(
        library.Symbol(REGNET_LEARNED_LIBRARY_ENTRY));
    const LearnedLibrary* learned = entry(kLearnedLibraryAbiVersion);
    REGNET_CHECK(learned != nullptr)
        << path << " is from another build of the suite (interface version "
        << kLearnedLibraryAbiVersion << " expected)";
    return *learned;
  } catch (const Error& e) {
    REGNET_THROW() << "the learned methods, the model problem and training "
                      "need LibTorch's library: "
                   << e.what() << " (set " << kLearnedLibraryEnv
                   << " to its path)";
  }
}

const LearnedLibrary& GetLearnedLibrary() {
  static std::mutex mutex;
  static const LearnedLibrary* learned = nullptr;
  std::lock_guard<std::mutex> lock(mutex);
  if (learned == nullptr) learned = &OpenLearnedLibrary(LearnedLibraryPath());
  return *learned;
}

}  // namespace regnet
