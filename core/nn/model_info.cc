// The torch-free members of ModelInfo (core/nn/regnet_model.h), for code
// outside libregnet_learned.so that prints and queries model files.
#include <sstream>
#include <string>

#include "core/nn/regnet_model.h"

namespace regnet {

std::string ModelInfo::Brief() const {
  std::ostringstream s;
  s << "model " << path << ": config " << config.name << " ("
    << config.input_width << "x" << config.input_height << "), jacobian "
    << JacobianModeName(config.jacobian_mode) << ", hash " << hash;
  return s.str();
}

std::string ModelInfo::MetadataValue(const std::string& key) const {
  std::stringstream s(metadata);
  std::string line;
  while (std::getline(s, line)) {
    if (line.size() > key.size() && line.compare(0, key.size(), key) == 0 &&
        line[key.size()] == '=') {
      return line.substr(key.size() + 1);
    }
  }
  return "";
}

}  // namespace regnet
