#pragma once

#include <string>
#include <utility>

namespace regnet {

// A shared library opened with dlopen on demand. It is never closed: objects
// it created (methods, problems) may live until the process exits.
class DynamicLibrary {
 public:
  // Opens `path` (RTLD_NOW | RTLD_LOCAL); throws regnet::Error naming the path
  // and dlerror() when it is missing or fails to load.
  static DynamicLibrary Open(const std::string& path);

  // The address of the exported symbol `name`; throws regnet::Error naming
  // the library and dlerror() when it is absent.
  void* Symbol(const char* name) const;

  const std::string& path() const { return path_; }

 private:
  DynamicLibrary(void* handle, std::string path)
      : handle_(handle), path_(std::move(path)) {}

  void* handle_ = nullptr;
  std::string path_;
};

// The folder of the running executable (/proc/self/exe), "" if unknown.
std::string ExecutableDir();

// Where a library opened on demand is looked for, first match wins: the path
// in the environment variable `env_var` when it is set and non-empty (taken as
// is, found or not); else `file_name` beside the running executable (the build
// tree); else `file_name` in `install_dir`, relative to the executable's
// folder (an installed tree, e.g. "../lib/regnet"). When neither file exists,
// the install location, so that the error names where it belongs.
std::string FindOnDemandLibrary(const std::string& file_name,
                                const std::string& install_dir,
                                const char* env_var);

// True when a library whose file name contains `name_part` (e.g.
// "libtorch_cpu") is mapped into this process (dl_iterate_phdr).
bool IsLibraryLoaded(const std::string& name_part);

}  // namespace regnet
