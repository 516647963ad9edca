#include "core/util/fnv1a.h"

#include <cstdio>
#include <fstream>
#include <vector>

#include "core/util/check.h"
#include "core/util/file_util.h"

namespace regnet {

namespace {

std::string Hex(uint64_t h) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx",
                static_cast<unsigned long long>(h));
  return text;
}

}  // namespace

uint64_t Fnv1a64(const void* data, size_t size, uint64_t state) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    state ^= bytes[i];
    state *= 1099511628211ull;
  }
  return state;
}

std::string Fnv1a64Hex(const std::string& bytes) {
  return Hex(Fnv1a64(bytes.data(), bytes.size()));
}

std::string HashFileHex(const std::string& path) {
  CheckRegularFile(path);
  std::ifstream file(path, std::ios::binary);
  REGNET_CHECK(file) << path << ": cannot open for hashing";
  uint64_t h = kFnv1a64Basis;
  std::vector<char> buffer(1 << 20);
  while (file) {
    file.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    h = Fnv1a64(buffer.data(), static_cast<size_t>(file.gcount()), h);
  }
  REGNET_CHECK(file.eof()) << path << ": read error while hashing";
  return Hex(h);
}

}  // namespace regnet
