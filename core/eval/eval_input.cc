#include "core/eval/eval_input.h"

#include <filesystem>

#include "core/util/fnv1a.h"

namespace regnet {

std::string DataFileLabel(const std::string& path) {
  std::filesystem::path p(path);
  while (!p.empty() && p.filename().empty()) p = p.parent_path();  // "dir/"
  return p.stem().string();
}

std::string HashFile(const std::string& path) {
  return "fnv1a64:" + HashFileHex(path);
}

}  // namespace regnet
