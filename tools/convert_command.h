#pragma once

#include <string>

#include "loaders/io/dataset.h"

namespace regnet {

// `regnet convert IN --to OUT`: pairs from one format into another.
struct ConvertCommandOptions {
  // The input dataset: a DeMoN .h5 file, a TUM RGB-D directory or a converted
  // directory.
  std::string input;
  // The output (--to): NAME.h5 for a DeMoN file, else a directory.
  std::string output;
  // Pairs to convert (--select): "" = all, "A:B" = indices [A, B) in dataset
  // order (either side may be empty), anything else a glob on pair names.
  std::string select;
  // "k/n" (--shard): convert only every n-th selected pair, starting at the
  // k-th, so the n tasks of an array job split one input.
  std::string shard = "1/1";
  // Threads decoding and encoding pairs (--jobs), in kJobsRange.
  int jobs = 1;
  // No progress bar and no closing line (--quiet).
  bool quiet = false;
  // WebP settings of a DeMoN output (--lossless, --quality), and whether an
  // existing output is replaced (--force sets write.overwrite).
  WriteOptions write;
  // How TUM sequences are paired (--tum-*).
  DatasetOptions dataset;

  void Check() const;
};

// Writes the selected pairs of this shard to options.output. The output
// appears only when complete; a failure leaves nothing behind.
void ConvertCommand(const ConvertCommandOptions& options);

}  // namespace regnet
