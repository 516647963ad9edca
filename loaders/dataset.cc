#include "loaders/dataset.h"

#include "core/check.h"

namespace regnet {

size_t PairDataset::IndexOf(const std::string& name) const {
  const auto& names = PairNames();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return i;
  }
  REGNET_THROW() << path() << ": no pair named '" << name << "'";
}

void DatasetOptions::Check() const {
  REGNET_CHECK(tum_stride >= 1) << "TUM stride must be >= 1, got " << tum_stride;
}

void WriteOptions::Check() const {
  REGNET_CHECK(webp_quality >= 0 && webp_quality <= 100)
      << "WebP quality must be in [0, 100], got " << webp_quality;
}

}  // namespace regnet
