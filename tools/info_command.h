#pragma once

#include <string>

#include "loaders/io/dataset.h"

namespace regnet {

// `regnet info PATH`: what a dataset holds, pair by pair.
struct InfoCommandOptions {
  // The dataset: a DeMoN .h5 file, a TUM RGB-D directory or a converted
  // directory.
  std::string path;
  // Print JSON instead of the table (--json).
  bool json = false;
  // Threads decoding pairs (--jobs), in kJobsRange.
  int jobs = 1;
  // How TUM sequences are paired (--tum-*).
  DatasetOptions dataset;

  void Check() const;
};

// Prints one line per pair (image size, v0's intrinsics, valid depth fraction
// and range of both views, ground-truth motion) and the totals, or the JSON
// document `regnet info --help` describes, on stdout.
void InfoCommand(const InfoCommandOptions& options);

}  // namespace regnet
