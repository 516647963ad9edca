// regnet landscape with --model (feature-metric cost, learned and numerical
// Jacobians of one model) end to end on a synthetic pair and a fresh tiny
// model. The photometric landscape tests are in render_command_test.cc.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/geometry/se3.h"
#include "core/nn/model_problem.h"
#include "core/nn/regnet_model_torch.h"
#include "loaders/io/dataset.h"
#include "loaders/synth/synth_generator.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"
#include "tests/tools/synthetic_file.h"
#include "tests/viz/viz_test_util.h"
#include "tools/register_command.h"
#include "viz/landscape.h"
#include "viz/png.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

// Runs `regnet ARGS...`; `out` gets stdout and stderr.
int RunTool(const std::vector<std::string>& args, std::string* out) {
  const test::CommandOutput run = test::RunCommand(args);
  *out = run.out + run.err;
  return run.exit_code;
}

const std::string& Dir() {
  static const std::string dir = test::MakeTempDir("landscape_model");
  return dir;
}

// One synthetic RGB-D pair at 256x192 (the test model's input size).
const std::string& SyntheticData() {
  static const std::string path =
      test::WriteSyntheticFile(Dir() + "/s.h5", 256, 192, 3, 1);
  return path;
}

std::string FirstPair() { return OpenDataset(SyntheticData())->PairNames()[0]; }

// A fresh tiny-network model at a 256x192 input (level 0 is 8 x 6) with
// (mode kLearnedPose) or without (kNumerical) a JPN, saved once.
std::string TinyModel(JacobianMode mode) {
  const std::string path =
      Dir() + "/" + JacobianModeName(mode) + std::string(".pt");
  if (fs::exists(path)) return path;
  NetworkConfig c = NetworkConfig::Preset("tiny");
  c.name = "custom";
  c.input_width = 256;
  c.input_height = 192;
  c.jacobian_mode = mode;
  torch::manual_seed(9);
  RegNetModel model(c);
  // He initialisation of the FLN: LibTorch's default leaves a fresh level 0
  // constant (feature-metric cost ~1e-14, see model_problem_test.cc).
  torch::NoGradGuard no_grad;
  for (auto& p : model->fln()->named_parameters(true)) {
    if (p.value().dim() == 4) {
      torch::nn::init::kaiming_normal_(p.value(), 0.1, torch::kFanIn,
                                       torch::kLeakyReLU);
    }
  }
  SaveModel(model, path, "lm_lambda=0.02\n");
  return path;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  return cells;
}

// Refused while parsing, before the display, the data or the model is needed.
TEST(LandscapeCommand, GridMustBeOddAndOutputNew) {
  std::string out;
  EXPECT_NE(RunTool({"landscape", "absent.h5", "--pair", "p", "--grid", "4",
                     "--out", Dir() + "/even"},
                    &out),
            0);
  EXPECT_NE(out.find("must be odd"), std::string::npos) << out;
  EXPECT_NE(RunTool({"landscape", "absent.h5", "--pair", "p", "--threads",
                     "100000", "--out", Dir() + "/threads"},
                    &out),
            0);
  EXPECT_NE(out.find("--threads"), std::string::npos) << out;
  fs::create_directories(Dir() + "/existing");
  std::ofstream(Dir() + "/existing/landscape.csv") << "x";
  EXPECT_EQ(RunTool({"landscape", "absent.h5", "--pair", "p", "--out",
                     Dir() + "/existing"},
                    &out),
            1);
  EXPECT_NE(out.find("already exists (pass --force"), std::string::npos) << out;
}

TEST(LandscapeCommandModel, LearnedAndNumericalOfOneModel) {
  REGNET_REQUIRE_DISPLAY();
  const std::string model = TinyModel(JacobianMode::kLearnedPose);
  const std::string dir = Dir() + "/two_kinds";
  std::string out;
  ASSERT_EQ(RunTool({"landscape",    SyntheticData(),
                     "--pair",       FirstPair(),
                     "--axes",       "rx,tz",
                     "--range",      "3deg,0.04",
                     "--grid",       "7",
                     "--iterations", "2",
                     "--model",      model,
                     "--jacobian",   "learned,numerical",
                     "--threads",    "1",
                     "--out",        dir},
                    &out),
            0)
      << out;
  // The model's hash is printed, the basin of both kinds reported.
  const ModelInfo info = ReadModelInfo(model);
  EXPECT_NE(out.find(info.hash), std::string::npos) << out;
  EXPECT_NE(out.find("feature-metric cost of model level 0 of 4 (8x6"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("lambda 0.02 (fixed)"), std::string::npos) << out;
  EXPECT_NE(out.find("basin learned"), std::string::npos) << out;
  EXPECT_NE(out.find("basin numerical"), std::string::npos) << out;
  for (const char* f :
       {"landscape.csv", "cost_heatmap.png", "cost_surface.png", "basin.png"}) {
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  }

  std::ifstream csv(dir + "/landscape.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "rx_deg,tz,feature_metric_cost,num_valid,step_rx_learned,"
            "step_tz_learned,step_rx_numerical,step_tz_numerical,"
            "initial_reproj_pct,final_reproj_pct_learned,"
            "final_reproj_pct_numerical");
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(csv, line);)
    rows.push_back(SplitCsv(line));
  ASSERT_EQ(rows.size(), 49u);
  // The ground-truth cell (3, 3) = row 24: its cost is the model's
  // feature-metric cost at the ground truth, and its steps are finite.
  const std::vector<std::string>& gt_row = rows[24];
  ASSERT_EQ(gt_row.size(), 11u);
  EXPECT_NEAR(std::stod(gt_row[0]), 0.0, 1e-12);
  EXPECT_NEAR(std::stod(gt_row[1]), 0.0, 1e-12);
  const ImagePair pair = OpenDataset(SyntheticData())->ReadPair(0);
  const ModelProblem problem(model, pair);
  const CostAndStep at_gt = problem.Evaluate(pair.cam1_from_cam0(), 0, 0.02,
                                             ModelJacobianKind::kNumerical);
  ASSERT_TRUE(at_gt.valid);
  EXPECT_GT(at_gt.cost, 1e-6);  // informative features
  EXPECT_NEAR(std::stod(gt_row[2]), at_gt.cost, 1e-5 * at_gt.cost);
  EXPECT_EQ(std::stoi(gt_row[3]), at_gt.num_valid);
  EXPECT_NEAR(std::stod(gt_row[7]), at_gt.step[kTz], 1e-4 * at_gt.step.norm());
  for (int k = 4; k < 11; ++k) EXPECT_TRUE(std::isfinite(std::stod(gt_row[k])));
}

// A model's landscape evaluated for all cells in one batch per call equals,
// cell by cell to float tolerance, the one-pose calls of the same problem;
// the reprojection errors of the starts are the per-pose function's exactly.
TEST(LandscapeCommandModel, BatchedEqualsPerCellEvaluation) {
  const std::string model = TinyModel(JacobianMode::kLearnedPose);
  const ImagePair pair = OpenDataset(SyntheticData())->ReadPair(0);
  ModelProblemOptions mo;
  mo.num_threads = 1;
  const ModelProblem problem(model, pair, mo);
  RegistrationOptions solver = problem.SolverOptions();
  solver.iterations_per_level = 2;
  solver.initial_lambda = problem.FixedLambda();
  LandscapeOptions lo;
  lo.spec.grid = 5;
  lo.spec.half_ranges = {3.0 * M_PI / 180.0, 0.04};
  lo.lambda = problem.FixedLambda();
  lo.batch_size = lo.spec.NumCells();
  const ReprojectionErrorEvaluator reprojection(pair);
  LandscapeProblem lp;
  lp.cam1_from_cam0_gt = pair.cam1_from_cam0();
  lp.reprojection_pct = [&](const std::vector<Rigid3d>& poses) {
    return reprojection.Percent(poses, 2);
  };
  const std::vector<ModelJacobianKind> kinds = {ModelJacobianKind::kLearned,
                                                ModelJacobianKind::kNumerical};
  for (ModelJacobianKind kind : kinds) {
    LandscapeJacobian j;
    j.name = ModelJacobianKindName(kind);
    j.evaluate = [&, kind](const std::vector<Rigid3d>& poses, double lambda) {
      return problem.Evaluate(poses, 0, lambda, kind);
    };
    j.solve = [&, kind](const std::vector<Rigid3d>& starts) {
      return problem.Solve(starts, 0, kind, solver);
    };
    lp.jacobians.push_back(j);
  }
  const LandscapeResult result = ComputeLandscape(lp, lo);
  ASSERT_EQ(result.runs.size(), 2u);
  for (size_t k = 0; k < kinds.size(); ++k) {
    const LandscapeRun& run = result.runs[k];
    for (int cell = 0; cell < lo.spec.NumCells(); ++cell) {
      const std::string what = run.name + " cell " + std::to_string(cell);
      const Rigid3d start =
          PerturbLeft(lo.spec.Delta(cell), pair.cam1_from_cam0());
      const CostAndStep one = problem.Evaluate(start, 0, lo.lambda, kinds[k]);
      ASSERT_TRUE(one.valid) << what;
      EXPECT_EQ(run.slice.num_valid[cell], one.num_valid) << what;
      EXPECT_NEAR(run.slice.cost[cell], one.cost, 1e-5 * one.cost) << what;
      EXPECT_LT((run.slice.step[cell] - one.step).norm(),
                1e-4 * one.step.norm() + 1e-9)
          << what;
      const Rigid3d end = problem.Solve({start}, 0, kinds[k], solver)[0];
      // SolveLm's poses are float32 and the JPN's convolutions round
      // differently per batch size.
      EXPECT_LT((run.basin.final_pose[cell].ToMatrix() - end.ToMatrix()).norm(),
                1e-4)
          << what;
      EXPECT_EQ(run.basin.initial_error_pct[cell],
                ReprojectionErrorPercent(pair, start))
          << what;
      EXPECT_NEAR(run.basin.final_error_pct[cell],
                  ReprojectionErrorPercent(pair, end), 1e-4)
          << what;
    }
  }
}

TEST(LandscapeCommandModel, OneAxisAtAFinerLevel) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = Dir() + "/one_axis";
  std::string out;
  ASSERT_EQ(RunTool({"landscape", SyntheticData(), "--pair", FirstPair(),
                     "--axes", "tz", "--range", "0.04", "--grid", "9",
                     "--iterations", "1", "--level", "2", "--model",
                     TinyModel(JacobianMode::kNumerical), "--out", dir},
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("level 2 of 4 (32x24"), std::string::npos) << out;
  for (const char* f : {"cost.png", "step.png", "basin.png", "landscape.csv"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
}

TEST(LandscapeCommandModel, ClearRefusals) {
  REGNET_REQUIRE_DISPLAY();
  const std::string jpn = TinyModel(JacobianMode::kLearnedPose);
  const std::string no_jpn = TinyModel(JacobianMode::kNumerical);
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--jacobian", "learned"}, "--jacobian learned needs --model"},
      {{"--model", no_jpn, "--jacobian", "numerical,learned"},
       "has no Jacobian Prediction Network"},
      {{"--model", jpn, "--level", "4"},
       "--level 4 out of range: the model has 4 feature levels"},
      {{"--model", jpn, "--level", "1", "--jacobian", "learned"},
       "at level 0 only, not at --level 1"},
      {{"--model", jpn, "--levels", "3"}, "--levels does not apply"},
      {{"--model", jpn, "--size", "64x48"}, "--size does not apply"},
      {{"--model", Dir() + "/absent.pt"}, "absent.pt"},
  };
  int k = 0;
  for (const Case& c : cases) {
    std::vector<std::string> args = {"landscape",
                                     SyntheticData(),
                                     "--pair",
                                     FirstPair(),
                                     "--grid",
                                     "3",
                                     "--no-basin",
                                     "--out",
                                     Dir() + "/refused" + std::to_string(k++)};
    args.insert(args.end(), c.args.begin(), c.args.end());
    std::string out;
    EXPECT_EQ(RunTool(args, &out), 1) << c.message;
    EXPECT_NE(out.find(c.message), std::string::npos)
        << "expected '" << c.message << "' in: " << out;
  }
}

// Refused while parsing, before the display or the data is needed.
TEST(LandscapeCommand, MethodRefusals) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--method", "sift"}, "must be a direct method"},
      {{"--method", "conventional+sift-pnp"}, "its refining stage B"},
      {{"--method", "sift-pnp+regnet"}, "regnet needs --model"},
      {{"--init", "distorted:paper,1"}, "apply to --method only"},
      {{"--method", "conventional", "--init", "far"}, "--init must be"},
  };
  int k = 0;
  for (const Case& c : cases) {
    std::vector<std::string> args = {
        "landscape", "absent.h5",
        "--pair",    "p",
        "--out",     Dir() + "/method_refused" + std::to_string(k++)};
    args.insert(args.end(), c.args.begin(), c.args.end());
    std::string out;
    EXPECT_EQ(RunTool(args, &out), 1) << c.message;
    EXPECT_NE(out.find(c.message), std::string::npos)
        << "expected '" << c.message << "' in: " << out;
  }
}

// poses.csv rows by their first cell.
std::map<std::string, std::vector<std::string>> ReadPoses(
    const std::string& path, std::string* header) {
  std::ifstream csv(path);
  std::getline(csv, *header);
  std::map<std::string, std::vector<std::string>> rows;
  for (std::string line; std::getline(csv, line);) {
    const std::vector<std::string> cells = SplitCsv(line);
    rows[cells.at(0)] = cells;
  }
  return rows;
}

// A composed method's landscape: the slice is B's (regnet: the model's cost
// with its learned Jacobian), and poses.csv places the initial pose and the
// final pose that `regnet register` gives for the same start.
TEST(LandscapeCommandMethod, ComposedMethodMarksBsStartAndTheFinalPose) {
  REGNET_REQUIRE_DISPLAY();
  const std::string model = TinyModel(JacobianMode::kLearnedPose);
  const std::string dir = Dir() + "/composed";
  const std::string init = "distorted:paper,1";
  std::string out;
  ASSERT_EQ(RunTool({"landscape",    SyntheticData(),
                     "--pair",       FirstPair(),
                     "--axes",       "rx,tz",
                     "--range",      "10deg,0.2",
                     "--grid",       "5",
                     "--iterations", "1",
                     "--method",     "sift-pnp+regnet",
                     "--model",      model,
                     "--init",       init,
                     "--threads",    "1",
                     "--out",        dir},
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("feature-metric cost of model level 0"), std::string::npos)
      << out;
  EXPECT_NE(out.find("basin learned"), std::string::npos) << out;
  EXPECT_EQ(out.find("basin numerical"), std::string::npos) << out;
  for (const char* f :
       {"landscape.csv", "poses.csv", "cost_heatmap.png", "basin.png"}) {
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  }
  test::KeepForInspection(ReadPng(dir + "/cost_heatmap.png"),
                          "landscape_composed_heatmap");

  std::string header;
  const auto rows = ReadPoses(dir + "/poses.csv", &header);
  EXPECT_EQ(header,
            "pose,rx,tz,inside_slice,off_slice_translation,"
            "off_slice_rotation_deg,reprojection_error_pct,marker,"
            "description");
  ASSERT_EQ(rows.size(), 4u);
  for (const char* name : {"initial", "sift-pnp", "regnet", "final"})
    ASSERT_TRUE(rows.count(name)) << name;
  EXPECT_EQ(rows.at("final")[7], "square");
  // Exactly one of the initial pose and A's pose is drawn as B's start.
  EXPECT_NE(rows.at("initial")[7] == "cross",
            rows.at("sift-pnp")[7] == "cross");

  // The slice's coordinates of a pose: delta = log(T T_gt^-1), rx in deg.
  const ImagePair pair = OpenDataset(SyntheticData())->ReadPair(0);
  auto expect_at = [&](const std::vector<std::string>& row, const Rigid3d& t) {
    const Vector6d d = SE3Log(t * pair.cam1_from_cam0().Inverse());
    EXPECT_NEAR(std::stod(row[1]), d[kRx] * 180.0 / M_PI, 1e-6) << row[0];
    EXPECT_NEAR(std::stod(row[2]), d[kTz], 1e-6) << row[0];
    EXPECT_NEAR(std::stod(row[4]), Eigen::Vector3d(d[kTx], d[kTy], 0.0).norm(),
                1e-6)
        << row[0];
    EXPECT_NEAR(std::stod(row[6]), ReprojectionErrorPercent(pair, t), 1e-4)
        << row[0];
  };
  const Rigid3d start = InitialPose(pair, ParseInit(init));
  expect_at(rows.at("initial"), start);

  const test::CommandOutput reg =
      test::RunCommand({"register", SyntheticData(), "--pair", FirstPair(),
                        "--method", "sift-pnp+regnet", "--model", model,
                        "--init", init, "--threads", "1", "--json"});
  ASSERT_EQ(reg.exit_code, 0) << reg.err;
  const auto j = nlohmann::json::parse(reg.out)["pairs"][0];
  Rigid3d final_pose;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      final_pose.rotation(r, c) = j["R"][r][c].get<double>();
    final_pose.translation[r] = j["t"][r].get<double>();
  }
  expect_at(rows.at("final"), final_pose);
}

// With a conventional refining stage the slice is the photometric cost; a
// 1-D slice draws the markers as lines on the cost chart.
TEST(LandscapeCommandMethod, ConventionalRefinementOnOneAxis) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = Dir() + "/composed_photometric";
  std::string out;
  ASSERT_EQ(RunTool({"landscape", SyntheticData(), "--pair", FirstPair(),
                     "--axes", "rx", "--range", "10deg", "--grid", "5",
                     "--no-basin", "--method", "sift-pnp+conventional",
                     "--init", "distorted:paper,1", "--out", dir},
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("photometric cost of level 0"), std::string::npos) << out;
  EXPECT_NE(out.find("sift-pnp+conventional from distorted:paper,1"),
            std::string::npos)
      << out;
  std::string header;
  const auto rows = ReadPoses(dir + "/poses.csv", &header);
  EXPECT_EQ(header.rfind("pose,rx,inside_slice,", 0), 0u) << header;
  EXPECT_EQ(rows.size(), 4u);
  EXPECT_TRUE(fs::exists(dir + "/cost.png"));
}

}  // namespace
}  // namespace regnet
