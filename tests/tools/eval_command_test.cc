#include "tools/eval_command.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/geometry/se3.h"
#include "core/methods/registration_method.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "loaders/io/dataset.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"
#include "viz/display.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

int RunCli(const std::vector<std::string>& args) {
  return test::RunCommand(args).exit_code;
}

// Test-local methods: "keep" returns the start; "half" moves it halfway to the
// ground truth. Register calls are counted.
class FakeMethod : public RegistrationMethod {
 public:
  FakeMethod(std::string name, std::atomic<int>* calls)
      : name_(std::move(name)), calls_(calls) {}
  std::string Name() const override { return name_; }
  bool RequiresDepth() const override { return false; }
  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& init) override {
    ++*calls_;
    RegistrationResult r;
    r.cam1_from_cam0 = init;
    if (name_ == "half") {
      const Rigid3d gt = pair.cam1_from_cam0();
      const Rigid3d delta = init * gt.Inverse();
      r.cam1_from_cam0 = Rigid3d(SO3Exp(0.5 * SO3Log(delta.rotation)),
                                 0.5 * delta.translation) *
                         gt;
    }
    return r;
  }

 private:
  std::string name_;
  std::atomic<int>* calls_;
};

std::atomic<int> g_calls{0};
// MethodOptions::conventional_max_points of the last method made.
std::atomic<int> g_max_points{-1};

// "conventional" here is a stand-in that keeps the start (its name is what
// makes eval record the point budget).
MethodFactory Factory() {
  return [](const std::string& name, const MethodOptions& options) {
    REGNET_CHECK(name == "keep" || name == "half" || name == "conventional")
        << "unknown method " << name;
    g_max_points = options.conventional_max_points;
    return std::unique_ptr<RegistrationMethod>(new FakeMethod(name, &g_calls));
  };
}

int RunFakeEval(const std::vector<std::string>& args) {
  const auto eval = [](int argc, char** argv) {
    return RunEvalWithFactory(argc, argv, Factory());
  };
  return test::RunCommand(eval, args).exit_code;
}

// A small DeMoN .h5 file: 5 pairs of a textured plane at z = 2 with different
// motions.
std::string WriteSyntheticFile(const std::string& dir,
                               const std::string& name) {
  const std::string path = dir + "/" + name;
  auto writer = CreatePairWriter(path);
  for (int i = 0; i < 5; ++i) {
    ImagePair p;
    p.name = "pair" + std::to_string(i);
    PinholeCamera cam;
    cam.fx = cam.fy = 40.0;
    cam.cx = 20.0;
    cam.cy = 15.0;
    for (Frame* f : {&p.v0, &p.v1}) {
      f->image = ImageRgb8(40, 30, 3);
      for (size_t k = 0; k < f->image.size(); ++k) {
        f->image.data()[k] = static_cast<uint8_t>((k * 37 + i * 11) % 251);
      }
      f->depth = ImageF(40, 30, 1, 2.0f);
      f->camera = cam;
    }
    p.v1.cam_from_world = Rigid3d(SO3Exp(Eigen::Vector3d(0.0, 0.01 * i, 0.0)),
                                  Eigen::Vector3d(0.05 + 0.02 * i, 0.01, 0.0));
    writer->Write(p);
  }
  writer->Commit();
  return path;
}

class EvalCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::MakeTempDir("eval_cli");
    data_ = WriteSyntheticFile(dir_, "synthetic_a.h5") + "," +
            WriteSyntheticFile(dir_, "synthetic_b.h5");
  }
  std::vector<std::string> Args(const std::string& out) const {
    return {"eval",     "--data",  data_,        "--methods", "half,keep",
            "--trials", "6",       "--seed",     "3",         "--out",
            out,        "--quiet", "--no-charts"};
  }
  std::string dir_;
  std::string data_;
};

TEST_F(EvalCommandTest, WritesTheReportAndItsSummaryShape) {
  const std::string out = dir_ + "/one";
  ASSERT_EQ(RunFakeEval(Args(out)), 0);
  for (const char* f : {"report.json", "summary.json", "summary.md",
                        "trials.csv", "cdf.csv", "success_by_bin.csv"}) {
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  }
  const auto summary = nlohmann::json::parse(ReadFile(out + "/summary.json"));
  EXPECT_EQ(summary["config"]["seed"], 3);
  EXPECT_EQ(summary["config"]["trials"], 6);
  // No conventional in the run: its point budget is not part of the
  // configuration.
  EXPECT_FALSE(summary["config"].contains("conventional_max_points"));
  EXPECT_EQ(summary["data"].size(), 2u);
  const auto& e = summary["results"]["half"]["synthetic_a"];
  for (const char* key : {"rotation_error_deg", "translation_error_deg"}) {
    EXPECT_TRUE(e[key].contains("mean")) << key;
    EXPECT_TRUE(e[key].contains("median")) << key;
  }
  EXPECT_TRUE(e["success_ratio"].is_number());
  EXPECT_TRUE(e["recall"].contains("1") && e["recall"].contains("2") &&
              e["recall"].contains("5"));
  ASSERT_EQ(e["bins"].size(), 7u);
  int count = 0;
  for (const auto& b : e["bins"]) count += b["count"].get<int>();
  EXPECT_EQ(count, 5 * 6);
  EXPECT_EQ(e["bins"][6]["lo"], 30.0);
  EXPECT_EQ(e["bins"][6]["hi"], 100.0);
  const auto report = nlohmann::json::parse(ReadFile(out + "/report.json"));
  EXPECT_EQ(report["trials"].size(),
            2u * 5 * 2 * 7);  // files x pairs x methods x trials
  EXPECT_EQ(report["trials"][0]["trial"], "identity");
}

TEST_F(EvalCommandTest, ResumeAndShardsGiveTheSummaryOfOneRun) {
  const std::string one = dir_ + "/one";
  ASSERT_EQ(RunFakeEval(Args(one)), 0);
  const std::string reference = ReadFile(one + "/summary.json");

  // Resume: nothing is run again.
  g_calls = 0;
  ASSERT_EQ(RunFakeEval(Args(one)), 0);
  EXPECT_EQ(g_calls.load(), 0);
  EXPECT_EQ(ReadFile(one + "/summary.json"), reference);

  // Three shards with two jobs each, then eval-merge.
  std::vector<std::string> merge = {"eval-merge"};
  for (int k = 1; k <= 3; ++k) {
    const std::string out = dir_ + "/shard" + std::to_string(k);
    auto args = Args(out);
    args.insert(args.end(),
                {"--shard", std::to_string(k) + "/3", "--jobs", "2"});
    ASSERT_EQ(RunFakeEval(args), 0);
    merge.push_back(out);
  }
  merge.insert(merge.end(), {"--out", dir_ + "/merged", "--no-charts"});
  ASSERT_EQ(RunCli(merge), 0);
  EXPECT_EQ(ReadFile(dir_ + "/merged/summary.json"), reference);

  // A shard with another seed does not merge.
  auto other = Args(dir_ + "/other");
  other[8] = "4";  // --seed
  ASSERT_EQ(RunFakeEval(other), 0);
  EXPECT_EQ(RunCli({"eval-merge", one, dir_ + "/other", "--out", dir_ + "/bad",
                    "--no-charts"}),
            1);
  EXPECT_FALSE(fs::exists(dir_ + "/bad"));
  // Nor does resuming into a directory of another configuration.
  auto resume_other = Args(one);
  resume_other[8] = "4";
  EXPECT_EQ(RunFakeEval(resume_other), 1);
}

// --max-points reaches the methods and, with conventional in the run, the
// configuration (so runs with another budget neither resume nor merge).
TEST_F(EvalCommandTest, MaxPointsReachesTheMethodsAndTheConfiguration) {
  const std::string out = dir_ + "/budget";
  auto args = Args(out);
  args[4] = "conventional,keep";
  args.insert(args.end(), {"--max-points", "123"});
  ASSERT_EQ(RunFakeEval(args), 0);
  EXPECT_EQ(g_max_points.load(), 123);
  const auto summary = nlohmann::json::parse(ReadFile(out + "/summary.json"));
  EXPECT_EQ(summary["config"]["conventional_max_points"], 123);
  EXPECT_NE(ReadFile(out + "/summary.md").find("at most about 123"),
            std::string::npos);
  args.back() = "456";
  EXPECT_EQ(RunFakeEval(args), 1) << "resumed a run of another budget";
}

TEST_F(EvalCommandTest, BadArgumentsFailWithACode) {
  auto with = [&](std::vector<std::string> extra) {
    auto args = Args(dir_ + "/bad");
    args.insert(args.end(), extra.begin(), extra.end());
    return RunFakeEval(args);
  };
  EXPECT_EQ(with({"--shard", "3/2"}), 1);
  EXPECT_EQ(with({"--mode", "stereo"}), 1);
  EXPECT_EQ(with({"--preset", "huge"}), 1);
  EXPECT_EQ(with({"--size", "320"}), 1);
  EXPECT_EQ(with({"--max-points", "-1"}), 1);
  EXPECT_NE(RunFakeEval({"eval", "--methods", "keep", "--out", dir_ + "/x"}),
            0);
  auto unknown = Args(dir_ + "/bad");
  unknown[4] = "keep,nope";
  EXPECT_EQ(RunFakeEval(unknown), 1);
  auto missing = Args(dir_ + "/bad");
  missing[2] = dir_ + "/absent.h5";
  EXPECT_EQ(RunFakeEval(missing), 1);
  EXPECT_EQ(RunCli({"eval-merge", dir_ + "/empty", "--out", dir_ + "/m"}), 1);
}

// The bounds eval and register share: one set of limits per flag.
TEST_F(EvalCommandTest, SharedFlagsHaveTheBoundsOfRegister) {
  const std::vector<std::vector<std::string>> refused = {
      {"--jobs", "100000"},
      {"--threads", "100000"},
      {"--iters", "100001"},
      {"--trials", "1000000000"},
      {"--jobs", "0"},
      {"--seed", "-1"},
      {"--size", "100000x100000"}};
  for (const auto& extra : refused) {
    auto args = Args(dir_ + "/bounds");
    args.insert(args.end(), extra.begin(), extra.end());
    const test::CommandOutput run = test::RunCommand(
        [](int argc, char** argv) {
          return RunEvalWithFactory(argc, argv, Factory());
        },
        args);
    EXPECT_NE(run.exit_code, 0) << extra[0] << " " << extra[1];
    EXPECT_NE(run.err.find(extra[0]), std::string::npos) << run.err;
    const std::vector<std::string> register_args = {
        "register", dir_ + "/synthetic_a.h5", "--method", "sift", extra[0],
        extra[1]};
    if (extra[0] == "--iters" || extra[0] == "--threads" ||
        extra[0] == "--size") {
      EXPECT_NE(RunCli(register_args), 0) << extra[0] << " " << extra[1];
    }
  }
  EXPECT_FALSE(fs::exists(dir_ + "/bounds"));
}

TEST_F(EvalCommandTest, AnEmptySelectionIsAnError) {
  auto args = Args(dir_ + "/none");
  args.insert(args.end(), {"--pairs", "zzz*"});
  test::CommandOutput run = test::RunCommand(
      [](int argc, char** argv) {
        return RunEvalWithFactory(argc, argv, Factory());
      },
      args);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("--pairs 'zzz*' selects none of the 10 pairs"),
            std::string::npos)
      << run.err;
  // A shard beyond the selection selects nothing either.
  args = Args(dir_ + "/none");
  args.insert(args.end(), {"--pairs", "pair1", "--shard", "3/4"});
  run = test::RunCommand(
      [](int argc, char** argv) {
        return RunEvalWithFactory(argc, argv, Factory());
      },
      args);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("--shard 3/4 selects no pair"), std::string::npos)
      << run.err;
  EXPECT_FALSE(fs::exists(dir_ + "/none"));
}

TEST_F(EvalCommandTest, AModelThatIsNotARegularFileIsRefusedAtOnce) {
  const std::string fifo = dir_ + "/model.fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  auto args = Args(dir_ + "/fifo");
  args.insert(args.end(), {"--model", fifo});
  const auto start = std::chrono::steady_clock::now();
  const test::CommandOutput run = test::RunCommand(
      [](int argc, char** argv) {
        return RunEvalWithFactory(argc, argv, Factory());
      },
      args);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("--model " + fifo + ": not a regular file"),
            std::string::npos)
      << run.err;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  args.back() = dir_;
  EXPECT_EQ(RunFakeEval(args), 1);
}

TEST_F(EvalCommandTest, OutputIsResumedReplacedWithForceOrRefused) {
  const std::string out = dir_ + "/out";
  ASSERT_EQ(RunFakeEval(Args(out)), 0);
  // --force discards the evaluation: every trial runs again.
  g_calls = 0;
  auto force = Args(out);
  force.push_back("--force");
  ASSERT_EQ(RunFakeEval(force), 0);
  EXPECT_GT(g_calls.load(), 0);
  // eval-merge refuses an existing evaluation unless --force replaces it.
  const std::string merged = dir_ + "/merged";
  ASSERT_EQ(RunCli({"eval-merge", out, "--out", merged, "--no-charts"}), 0);
  const std::string summary = ReadFile(merged + "/summary.json");
  EXPECT_EQ(RunCli({"eval-merge", out, "--out", merged, "--no-charts"}), 1);
  EXPECT_EQ(
      RunCli({"eval-merge", out, "--out", merged, "--no-charts", "--force"}),
      0);
  EXPECT_EQ(ReadFile(merged + "/summary.json"), summary);
  EXPECT_EQ(RunCli({"eval-merge", out, "--out", out, "--force"}), 1);
  // A directory that holds something else is never written into.
  const std::string other = dir_ + "/other";
  fs::create_directory(other);
  std::ofstream(other + "/notes.txt") << "mine";
  for (const bool with_force : {false, true}) {
    auto args = Args(other);
    std::vector<std::string> merge = {"eval-merge", out, "--out", other};
    if (with_force) {
      args.push_back("--force");
      merge.push_back("--force");
    }
    EXPECT_EQ(RunFakeEval(args), 1) << with_force;
    EXPECT_EQ(RunCli(merge), 1) << with_force;
  }
  EXPECT_EQ(ReadFile(other + "/notes.txt"), "mine");
}

TEST_F(EvalCommandTest, CallableWithOptions) {
  EvalCommandOptions options;
  options.data = data_;
  options.methods = "keep";
  options.out = dir_ + "/direct";
  options.pairs = "pair[12]";
  options.no_charts = true;
  options.evaluation.num_trials = 2;
  options.evaluation.quiet = true;
  options.evaluation.method_factory = Factory();
  EvaluationReport report;
  const test::CommandOutput run = test::CaptureOutput([&]() {
    report = EvalCommand(options);
    return 0;
  });
  EXPECT_EQ(report.pairs_evaluated, 2 * 2);  // 2 files x 2 pairs
  EXPECT_EQ(report.records.size(), 2u * 2 * 3);
  EXPECT_NE(run.out.find("summary: "), std::string::npos) << run.out;

  EvalMergeCommandOptions merge;
  merge.dirs = {options.out};
  merge.out = dir_ + "/direct_merged";
  merge.no_charts = true;
  const test::CommandOutput merged = test::CaptureOutput([&]() {
    EXPECT_EQ(EvalMergeCommand(merge).records.size(), report.records.size());
    return 0;
  });
  EXPECT_NE(merged.out.find("merged 1 directories"), std::string::npos);
}

TEST(EvalCommandOptions, CheckRefusesBadValues) {
  EvalCommandOptions options;
  options.data = "a.h5";
  options.methods = "conventional";
  options.out = "out";
  EXPECT_NO_THROW(options.Check());
  EvalCommandOptions bad = options;
  bad.data = ",";
  test::ExpectRefused(bad, "--data");
  bad = options;
  bad.methods = "";
  test::ExpectRefused(bad, "--methods");
  bad = options;
  bad.mode = "stereo";
  test::ExpectRefused(bad, "--mode");
  bad = options;
  bad.preset = "huge";
  test::ExpectRefused(bad, "--preset");
  bad = options;
  bad.size = "320";
  test::ExpectRefused(bad, "--size");
  bad = options;
  bad.shard = "3/2";
  test::ExpectRefused(bad, "--shard");
  bad = options;
  bad.evaluation.num_trials = -1;
  test::ExpectRefused(bad, "--trials");
  bad = options;
  bad.evaluation.conventional_max_points = -1;
  test::ExpectRefused(bad, "--max-points");
  bad = options;
  bad.evaluation.num_jobs = 0;
  test::ExpectRefused(bad, "--jobs");
  bad = options;
  bad.evaluation.threads_per_method = 0;
  test::ExpectRefused(bad, "--threads");
  bad = options;
  bad.dataset.tum_stride = 0;
  test::ExpectRefused(bad, "--tum-stride");
  bad = options;
  bad.report_pairs = -1;
  test::ExpectRefused(bad, "--report-pairs");

  EvalMergeCommandOptions merge;
  merge.dirs = {"a"};
  merge.out = "m";
  EXPECT_NO_THROW(merge.Check());
  merge.report_pairs = -1;
  test::ExpectRefused(merge, "--report-pairs");
  merge.report_pairs = 2;
  merge.out = "";
  test::ExpectRefused(merge, "--out");
}

// The registered `conventional` method on one real DeMoN pair, through RunEval.
// On a TUM sequence the summary holds the relative pose error of the chained
// identity-start trajectory: "keep" stays at the identity, so each E_k is the
// true pair motion.
TEST_F(EvalCommandTest, RelativePoseErrorOfATumSequence) {
  REGNET_REQUIRE_SHARED(tum, "data/tum_fr1_xyz");
  const std::string out = dir_ + "/tum";
  ASSERT_EQ(
      RunFakeEval({"eval", "--data", tum, "--methods", "keep,half", "--trials",
                   "1", "--out", out, "--quiet", "--no-charts"}),
      0);
  const auto dataset = OpenDataset(tum);
  double sum_t2 = 0.0, sum_r2 = 0.0;
  for (size_t k = 0; k < dataset->NumPairs(); ++k) {
    const Rigid3d gt = dataset->ReadPair(k).cam1_from_cam0();
    sum_t2 += gt.translation.squaredNorm();
    const double deg = SO3Log(gt.rotation).norm() * 180.0 / M_PI;
    sum_r2 += deg * deg;
  }
  const double n = static_cast<double>(dataset->NumPairs());
  const auto summary = nlohmann::json::parse(ReadFile(out + "/summary.json"));
  const auto& keep = summary["results"]["keep"]["tum_fr1_xyz"]["trajectory"];
  EXPECT_EQ(keep["frames"], 3);
  EXPECT_EQ(keep["rpe"]["delta_frames"], 1);
  EXPECT_NEAR(keep["rpe"]["translation_rmse_m"].get<double>(),
              std::sqrt(sum_t2 / n), 1e-9);
  EXPECT_NEAR(keep["rpe"]["rotation_rmse_deg"].get<double>(),
              std::sqrt(sum_r2 / n), 1e-6);
  // half is halfway to the ground truth: a smaller error.
  const auto& half = summary["results"]["half"]["tum_fr1_xyz"]["trajectory"];
  EXPECT_LT(half["rpe"]["translation_rmse_m"].get<double>(),
            keep["rpe"]["translation_rmse_m"].get<double>());
  EXPECT_NE(ReadFile(out + "/summary.md").find("RPE transl. RMSE (m)"),
            std::string::npos);
}

// report.html: the tables without a display or with --no-charts, and the
// charts and one figure per method of the chosen pairs with one.
TEST_F(EvalCommandTest, WritesTheHtmlReport) {
  const std::string plain = dir_ + "/plain";
  ASSERT_EQ(RunFakeEval(Args(plain)), 0);
  const std::string html = ReadFile(plain + "/report.html");
  EXPECT_NE(html.find("<h2>synthetic_a</h2>"), std::string::npos);
  EXPECT_NE(html.find("--no-charts"), std::string::npos);
  EXPECT_EQ(html.find("data:image/png"), std::string::npos);
  // eval-merge writes the same page for the merged directory.
  const std::string merged = dir_ + "/merged";
  ASSERT_EQ(RunCli({"eval-merge", plain, "--out", merged, "--no-charts"}), 0);
  EXPECT_EQ(ReadFile(merged + "/report.html"), html);
  if (!HasDisplay()) GTEST_SKIP() << "no X display for the charts and figures";
  const std::string drawn = dir_ + "/drawn";
  ASSERT_EQ(RunFakeEval({"eval", "--data", data_, "--methods", "half,keep",
                         "--trials", "3", "--out", drawn, "--quiet",
                         "--report-pairs", "1"}),
            0);
  const std::string page = ReadFile(drawn + "/report.html");
  // Per file 2 charts and 2 figures (one pair, two methods).
  size_t images = 0;
  for (size_t at = page.find("src=\"data:image/png;base64,");
       at != std::string::npos;
       at = page.find("src=\"data:image/png;base64,", at + 1))
    ++images;
  EXPECT_EQ(images, 2u * (2 + 2));
  for (const char* f : {"figures/synthetic_a/pair0/half.png",
                        "figures/synthetic_b/pair0/keep.png"}) {
    EXPECT_TRUE(fs::exists(fs::path(drawn) / f)) << f;
  }
  EXPECT_FALSE(fs::exists(fs::path(drawn) / "figures/synthetic_a/pair1"));
  EXPECT_NE(page.find("pair0: half: rot "), std::string::npos);
}

TEST(EvalCommandRealData, ConventionalOnOneSun3dPair) {
  REGNET_REQUIRE_SHARED(path, "data/demon/sun3d_dev.h5");
  const std::string first = OpenDataset(path)->PairNames().front();
  const std::string out = test::MakeTempDir("eval_real");
  ASSERT_EQ(RunCli({"eval", "--data", path, "--methods", "conventional",
                    "--trials", "3", "--size", "160x120", "--pairs", first,
                    "--out", out, "--quiet", "--no-charts"}),
            0);
  const auto report = nlohmann::json::parse(ReadFile(out + "/report.json"));
  ASSERT_EQ(report["trials"].size(), 4u);
  for (const auto& t : report["trials"]) {
    EXPECT_EQ(t["pair"], first);
    EXPECT_TRUE(t["initial_error_pct"].is_number());
    EXPECT_TRUE(t["rotation_error_deg"].is_number());
  }
  const auto summary = nlohmann::json::parse(ReadFile(out + "/summary.json"));
  EXPECT_EQ(summary["results"]["conventional"]["sun3d_dev"]["num_pairs"], 1);
}

}  // namespace
}  // namespace regnet
