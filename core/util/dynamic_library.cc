#include "core/util/dynamic_library.h"

#include <dlfcn.h>
#include <link.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "core/util/check.h"

namespace regnet {
namespace fs = std::filesystem;

DynamicLibrary DynamicLibrary::Open(const std::string& path) {
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    REGNET_THROW() << "cannot load " << path << ": "
                   << (why ? why : "unknown dlopen error");
  }
  return DynamicLibrary(handle, path);
}

void* DynamicLibrary::Symbol(const char* name) const {
  dlerror();
  void* symbol = dlsym(handle_, name);
  const char* why = dlerror();
  REGNET_CHECK(why == nullptr && symbol != nullptr)
      << path_ << " has no symbol " << name << ": "
      << (why ? why : "null address");
  return symbol;
}

std::string ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

std::string FindOnDemandLibrary(const std::string& file_name,
                                const std::string& install_dir,
                                const char* env_var) {
  const char* env = env_var ? std::getenv(env_var) : nullptr;
  if (env != nullptr && *env != '\0') return env;
  const fs::path dir = ExecutableDir();
  const fs::path beside = dir / file_name;
  const fs::path installed = (dir / install_dir / file_name).lexically_normal();
  std::error_code ec;
  if (fs::is_regular_file(beside, ec)) return beside.string();
  return installed.string();
}

bool IsLibraryLoaded(const std::string& name_part) {
  auto visit = [](dl_phdr_info* info, size_t, void* data) -> int {
    const auto* part = static_cast<const std::string*>(data);
    return info->dlpi_name != nullptr &&
           std::string(info->dlpi_name).find(*part) != std::string::npos;
  };
  return dl_iterate_phdr(visit, const_cast<std::string*>(&name_part)) != 0;
}

}  // namespace regnet
