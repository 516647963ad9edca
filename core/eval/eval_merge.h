#pragma once

// Merging evaluation directories (shards, or runs over other data files) into
// one.

#include <string>
#include <vector>

#include "core/eval/eval_report.h"

namespace regnet {

// Copies the pair files of several evaluation directories into out_dir and
// rebuilds the report there. Every pair file is checked (ReadPairFile), the
// configurations must agree, each data file must have one hash and a pair
// present twice must hold the same trials; otherwise regnet::Error names the
// file and nothing is written. out_dir must be new or an empty directory: the
// merge is written into a temporary directory beside it and renamed into
// place when complete. The summary equals that of one run over all the pairs.
EvaluationReport MergeEvaluations(const std::vector<std::string>& dirs,
                                  const std::string& out_dir);

}  // namespace regnet
