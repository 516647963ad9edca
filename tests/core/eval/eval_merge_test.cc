#include "core/eval/eval_merge.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/eval/eval_json.h"
#include "core/eval/eval_run.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/core/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

using test::FakeOptions;
using test::TwoFiles;

TEST(MergeEvaluations, ShardsMergeToTheSummaryOfOneRun) {
  const std::string full = test::MakeTempDir("eval_one");
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  const std::string reference = SummaryJson(RunEvaluation(o, TwoFiles(), full));
  std::vector<std::string> shard_dirs;
  int evaluated = 0;
  for (int k = 1; k <= 3; ++k) {
    shard_dirs.push_back(test::MakeTempDir("eval_shard"));
    EvaluationOptions s = o;
    s.shard_index = k;
    s.shard_count = 3;
    const EvaluationReport r = RunEvaluation(s, TwoFiles(), shard_dirs.back());
    evaluated += r.pairs_evaluated;
    EXPECT_NE(SummaryJson(r), reference);
  }
  EXPECT_EQ(evaluated, 8);
  const std::string merged = test::MakeTempDir("eval_merged");
  const EvaluationReport m = MergeEvaluations(shard_dirs, merged);
  EXPECT_EQ(SummaryJson(m), reference);
  EXPECT_EQ(ReadFile(merged + "/summary.json"), reference);
  EXPECT_EQ(m.records.size(), 80u);

  // Merging a directory of another configuration is refused.
  const std::string other_dir = test::MakeTempDir("eval_other");
  EvaluationOptions other = o;
  other.num_trials = 2;
  RunEvaluation(other, TwoFiles(), other_dir);
  EXPECT_THROW(MergeEvaluations({full, other_dir}, test::MakeTempDir("eval_x")),
               Error);
  // Overlapping directories with the same results merge fine.
  EXPECT_EQ(SummaryJson(MergeEvaluations({full, shard_dirs[0]},
                                         test::MakeTempDir("eval_overlap"))),
            reference);
}

}  // namespace
}  // namespace regnet
