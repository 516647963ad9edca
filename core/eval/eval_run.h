#pragma once

// A run of the evaluation over data files: selects the pairs (glob, shard),
// skips those already in the output directory (resume), evaluates the others
// in parallel, one pair file each, and rebuilds the report from the directory.

#include <string>
#include <vector>

#include "core/eval/eval_input.h"
#include "core/eval/eval_options.h"
#include "core/eval/eval_report.h"

namespace regnet {

// Evaluates every selected pair of `inputs` that is not in out_dir/pairs yet
// (resume), writes each pair's records to out_dir/pairs/<label>/<pair>.json
// atomically, then rebuilds the report from all pair files in out_dir (which
// must share this run's configuration) with WriteEvaluationReport. Pair files
// already there are checked first (ReadPairFile): a selected pair whose file
// fails is evaluated again, with a line on stderr naming the file and why; a
// failing file of a pair this run does not select stops it before any work.
EvaluationReport RunEvaluation(const EvaluationOptions& options,
                               const std::vector<EvaluationInput>& inputs,
                               const std::string& out_dir);

}  // namespace regnet
