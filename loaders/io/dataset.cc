#include "loaders/io/dataset.h"

#include <filesystem>
#include <system_error>

#include "core/util/check.h"
#include "loaders/io/demon_h5_dataset.h"
#include "loaders/io/demon_h5_writer.h"
#include "loaders/io/directory_dataset.h"
#include "loaders/io/tum_dataset.h"

namespace regnet {

size_t PairDataset::IndexOf(const std::string& name) const {
  const auto& names = PairNames();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return i;
  }
  REGNET_THROW() << path() << ": no pair named '" << name << "'";
}

namespace {

bool EndsWithH5(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  return ext == ".h5" || ext == ".hdf5";
}

// True when some subdirectory of `dir` holds cameras.json.
bool HasPairDirectories(const std::filesystem::path& dir) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.is_directory(ec) &&
        std::filesystem::exists(entry.path() / "cameras.json", ec)) {
      return true;
    }
  }
  return false;
}

}  // namespace

std::unique_ptr<PairDataset> OpenDataset(const std::string& path,
                                         const DatasetOptions& options) {
  options.Check();
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  REGNET_CHECK(fs::exists(status)) << path << ": no such file or directory";
  if (fs::is_regular_file(status)) {
    REGNET_CHECK(EndsWithH5(path))
        << path << ": not a dataset (expected a DeMoN .h5 file, a TUM RGB-D "
        << "directory with rgb.txt or a directory of <pair>/cameras.json)";
    return OpenDemonH5Dataset(path);
  }
  REGNET_CHECK(fs::is_directory(status))
      << path << ": neither a regular file nor a directory";
  if (fs::exists(fs::path(path) / "rgb.txt", ec)) {
    return OpenTumDataset(path, options);
  }
  REGNET_CHECK(HasPairDirectories(path))
      << path << ": directory is not a dataset (expected rgb.txt for TUM RGB-D "
      << "or subdirectories <pair>/cameras.json)";
  return OpenDirectoryDataset(path);
}

std::unique_ptr<PairWriter> CreatePairWriter(const std::string& path,
                                             const WriteOptions& options) {
  options.Check();
  if (EndsWithH5(path)) return CreateDemonH5Writer(path, options);
  return CreateDirectoryWriter(path, options);
}

void DatasetOptions::Check() const {
  REGNET_CHECK(tum_stride >= 1)
      << "TUM stride must be >= 1, got " << tum_stride;
}

void WriteOptions::Check() const {
  REGNET_CHECK(webp_quality >= 0 && webp_quality <= 100)
      << "WebP quality must be in [0, 100], got " << webp_quality;
  REGNET_CHECK(webp_method >= 0 && webp_method <= 6)
      << "WebP method must be in [0, 6], got " << webp_method;
}

}  // namespace regnet
