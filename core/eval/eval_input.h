#pragma once

// One data file as the evaluation sees it (tools/ opens it with loaders/): its
// label in the reports, its content hash and a reader of its pairs.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "core/geometry/image_pair.h"

namespace regnet {

struct EvaluationInput {
  // The path as given, and its label in the reports (unique per run).
  std::string path;
  std::string label;
  // Content hash of the file ("fnv1a64:<hex>"), for the report.
  std::string hash;
  // Pair names in dataset order; read_pair(i) reads pair i (thread-safe).
  std::vector<std::string> pair_names;
  std::function<ImagePair(size_t)> read_pair;
};

// The label of a data file: its file name without directory and extension.
std::string DataFileLabel(const std::string& path);
// FNV-1a 64 of a file's bytes as "fnv1a64:<16 hex digits>"; throws when
// unreadable.
std::string HashFile(const std::string& path);

}  // namespace regnet
