#pragma once

// Merging evaluation directories (shards, or runs over other data files) into
// one.

#include <string>
#include <vector>

#include "core/eval/eval_report.h"

namespace regnet {

// Copies the pair files of several evaluation directories into out_dir and
// rebuilds the report; the configurations must agree and a pair present twice
// must hold the same trials. The summary equals that of one run over all the
// pairs.
EvaluationReport MergeEvaluations(const std::vector<std::string>& dirs,
                                  const std::string& out_dir);

}  // namespace regnet
