#include "core/eval/evaluation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include "core/geometry/pose_distortion.h"
#include "core/geometry/se3.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A fronto-parallel plane at z = 2 seen by a 40x30 camera with f = 40; v1 is v0
// moved by (tx, 0, 0). A point shifted by dx in v1's frame moves by
// f * dx / z = 20 dx pixels, i.e. 50 dx % of the width.
ImagePair MakePair(const std::string& name, double tx, float depth = 2.0f) {
  ImagePair p;
  p.name = name;
  PinholeCamera cam;
  cam.fx = cam.fy = 40.0;
  cam.cx = 20.0;
  cam.cy = 15.0;
  for (Frame* f : {&p.v0, &p.v1}) {
    f->image = ImageRgb8(40, 30, 3, 128);
    f->depth = ImageF(40, 30, 1, depth);
    f->camera = cam;
  }
  p.v1.cam_from_world =
      Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(tx, 0.1 * tx, 0.0));
  return p;
}

// Test-local methods (the evaluation takes them through the injected factory):
//   keep:   returns the start (final error = initial error)
//   oracle: returns the ground truth of the pair it is given
//   half:   moves the start halfway to the ground truth (rotation and
//   translation) offset: ground truth moved by (0.05, 0, 0): 1 px = 2.5 % on
//   MakePair's plane depth2: ground truth with twice v0's depth (mono mode)
//   throw:  throws from Register
class FakeMethod : public RegistrationMethod {
 public:
  FakeMethod(std::string name, std::atomic<int>* calls,
             std::atomic<int>* calls_with_depth)
      : name_(std::move(name)),
        calls_(calls),
        calls_with_depth_(calls_with_depth) {}
  std::string Name() const override { return name_; }
  bool RequiresDepth() const override { return false; }
  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& init) override {
    if (calls_) ++*calls_;
    if (calls_with_depth_ && !pair.v0.depth.empty()) ++*calls_with_depth_;
    RegistrationResult r;
    const Rigid3d gt = pair.cam1_from_cam0();
    if (name_ == "keep") {
      r.cam1_from_cam0 = init;
    } else if (name_ == "oracle") {
      r.cam1_from_cam0 = gt;
    } else if (name_ == "half") {
      const Rigid3d delta = init * gt.Inverse();
      Vector6d xi;
      xi.head<3>() = 0.5 * delta.translation;
      xi.tail<3>() = 0.5 * SO3Log(delta.rotation);
      const Rigid3d half(SO3Exp(xi.tail<3>()), xi.head<3>());
      r.cam1_from_cam0 = half * gt;
    } else if (name_ == "offset") {
      r.cam1_from_cam0 = gt;
      r.cam1_from_cam0.translation.x() += 0.05;
    } else if (name_ == "depth2") {
      r.cam1_from_cam0 = gt;
      r.depth0 = ImageF(40, 30, 1, 4.0f);
    } else {
      throw std::runtime_error("fake failure");
    }
    return r;
  }

 private:
  std::string name_;
  std::atomic<int>* calls_;
  std::atomic<int>* calls_with_depth_;
};

MethodFactory FakeFactory(std::atomic<int>* calls = nullptr,
                          std::atomic<int>* calls_with_depth = nullptr) {
  return [=](const std::string& name, const MethodOptions&) {
    static const std::set<std::string> known = {"keep",   "oracle", "half",
                                                "offset", "depth2", "throw"};
    REGNET_CHECK(known.count(name)) << "unknown fake method " << name;
    return std::unique_ptr<RegistrationMethod>(
        new FakeMethod(name, calls, calls_with_depth));
  };
}

EvaluationOptions FakeOptions(std::vector<std::string> methods, int trials) {
  EvaluationOptions o;
  o.methods = std::move(methods);
  o.num_trials = trials;
  o.seed = 7;
  o.quiet = true;
  o.method_factory = FakeFactory();
  return o;
}

std::vector<RegistrationMethod*> Raw(
    const std::vector<std::unique_ptr<RegistrationMethod>>& v) {
  std::vector<RegistrationMethod*> out;
  for (const auto& m : v) out.push_back(m.get());
  return out;
}

std::vector<std::unique_ptr<RegistrationMethod>> Instances(
    const EvaluationOptions& o) {
  std::vector<std::unique_ptr<RegistrationMethod>> v;
  for (const auto& m : o.methods) {
    v.push_back(o.method_factory(m, o.MethodOptionsForRun()));
  }
  return v;
}

TEST(EvaluationOptions, CheckRejectsBadValues) {
  EvaluationOptions o = FakeOptions({"keep"}, 3);
  EXPECT_NO_THROW(o.Check());
  EXPECT_EQ(o.Distortion().max_rotation_deg, 10.0);
  EXPECT_EQ(o.Distortion().max_translation_ratio, 0.1);
  EXPECT_EQ(o.Distortion().seed, 7u);
  o.preset = DistortionPreset::kWide;
  EXPECT_EQ(o.Distortion().max_rotation_deg, 20.0);
  EXPECT_EQ(o.Distortion().max_translation_ratio, 0.25);
  EvaluationOptions bad = o;
  bad.methods = {};
  EXPECT_THROW(bad.Check(), Error);
  bad = o;
  bad.methods = {"keep", "keep"};
  EXPECT_THROW(bad.Check(), Error);
  bad = o;
  bad.num_trials = -1;
  EXPECT_THROW(bad.Check(), Error);
  bad = o;
  bad.shard_index = 3;
  bad.shard_count = 2;
  EXPECT_THROW(bad.Check(), Error);
  bad = o;
  bad.width = 320;
  EXPECT_THROW(bad.Check(), Error);
  EXPECT_THROW(ParseDistortionPreset("huge"), Error);
  EXPECT_EQ(ParseDistortionPreset("wide"), DistortionPreset::kWide);
  EXPECT_EQ(ParseDepthMode("mono"), DepthMode::kMono);
  EXPECT_THROW(ParseDepthMode("stereo"), Error);
}

// The starts sample PROTOCOL.md's ranges: each rotation-vector component in
// [-a, a], translation norm in [0, b mean(D0)], both ranges used.
TEST(TrialStart, SamplesThePresetRanges) {
  const ImagePair pair = MakePair("scene/0", 0.2, 3.0f);
  const Rigid3d gt = pair.cam1_from_cam0();
  for (DistortionPreset preset :
       {DistortionPreset::kPaper, DistortionPreset::kWide}) {
    EvaluationOptions o = FakeOptions({"keep"}, 0);
    o.preset = preset;
    const double a = o.Distortion().max_rotation_deg * M_PI / 180.0;
    const double b = o.Distortion().max_translation_ratio * 3.0;
    double max_component = 0.0, max_norm = 0.0, min_norm = kInf;
    for (int k = 0; k < 2000; ++k) {
      const Rigid3d delta = TrialStart(pair, o, k) * gt.Inverse();
      const Eigen::Vector3d phi = SO3Log(delta.rotation);
      for (int i = 0; i < 3; ++i) {
        EXPECT_LE(std::abs(phi[i]), a + 1e-9);
        max_component = std::max(max_component, std::abs(phi[i]));
      }
      const double n = delta.translation.norm();
      EXPECT_LE(n, b + 1e-12);
      max_norm = std::max(max_norm, n);
      min_norm = std::min(min_norm, n);
    }
    EXPECT_GT(max_component, 0.98 * a);
    EXPECT_GT(max_norm, 0.98 * b);
    EXPECT_LT(min_norm, 0.02 * b);
  }
}

// Starts depend on (seed, pair name, trial) only.
TEST(TrialStart, DependsOnSeedNameAndTrialOnly) {
  const ImagePair a = MakePair("p", 0.2);
  ImagePair a_copy = MakePair("p", 0.2);
  a_copy.v0.image = ImageRgb8(40, 30, 3, 7);  // other content, same name
  const ImagePair b = MakePair("q", 0.2);
  EvaluationOptions o = FakeOptions({"keep"}, 0);
  const Rigid3d s = TrialStart(a, o, 3);
  EXPECT_TRUE(s.ToMatrix().isApprox(TrialStart(a_copy, o, 3).ToMatrix(), 0.0));
  EXPECT_FALSE(s.ToMatrix().isApprox(TrialStart(a, o, 4).ToMatrix(), 1e-9));
  EXPECT_FALSE(s.ToMatrix().isApprox(TrialStart(b, o, 3).ToMatrix(), 1e-9));
  o.seed = 8;
  EXPECT_FALSE(s.ToMatrix().isApprox(TrialStart(a, o, 3).ToMatrix(), 1e-9));
}

TEST(EvaluatePair, EveryMethodRunsOnTheSameTrials) {
  const ImagePair pair = MakePair("p", 0.2);
  EvaluationOptions o = FakeOptions({"keep", "oracle"}, 5);
  const auto methods = Instances(o);
  const auto records = EvaluatePair(pair, "file", o, Raw(methods));
  ASSERT_EQ(records.size(), 12u);  // 2 methods x (identity + 5)
  for (int m = 0; m < 2; ++m) {
    EXPECT_EQ(records[m * 6].trial, kIdentityTrial);
    for (int k = 0; k < 5; ++k) {
      const TrialRecord& r = records[m * 6 + 1 + k];
      EXPECT_EQ(r.method, o.methods[m]);
      EXPECT_EQ(r.trial, k);
      EXPECT_EQ(r.file, "file");
      EXPECT_EQ(r.pair, "p");
      // Same start for both methods: same initial error.
      EXPECT_EQ(r.initial_error_pct, records[1 + k].initial_error_pct);
    }
  }
  // keep returns the start: its final pose is exactly TrialStart.
  for (int k = 0; k < 5; ++k) {
    EXPECT_TRUE(records[1 + k].cam1_from_cam0.ToMatrix().isApprox(
        TrialStart(pair, o, k).ToMatrix(), 0.0));
    EXPECT_EQ(records[1 + k].final_error_pct, records[1 + k].initial_error_pct);
    EXPECT_NEAR(records[7 + k].final_error_pct, 0.0, 1e-9);
  }
  EXPECT_NEAR(records[6].rotation_error_deg, 0.0, 1e-9);
  EXPECT_NEAR(records[6].translation_error_deg, 0.0, 1e-6);
}

// Hand-computed: on the z = 2 plane with f = 40, width 40, a translation error
// of dx moves every point by 20 dx px = 50 dx % of the width.
TEST(EvaluatePair, ReprojectionErrorOfAHandComputedCase) {
  const ImagePair pair = MakePair("p", 0.1);
  EvaluationOptions o = FakeOptions({"keep", "offset"}, 0);
  const auto methods = Instances(o);
  const auto records = EvaluatePair(pair, "f", o, Raw(methods));
  ASSERT_EQ(records.size(), 2u);
  // Identity start against t = (0.1, 0.01, 0): |(2, 0.2)| px of 40.
  const double identity_pct = std::hypot(2.0, 0.2) / 40.0 * 100.0;
  EXPECT_NEAR(records[0].initial_error_pct, identity_pct, 1e-9);
  EXPECT_NEAR(records[0].final_error_pct, identity_pct, 1e-9);
  EXPECT_NEAR(records[1].final_error_pct, 2.5, 1e-9);
  // The pose is exact in rotation; its translation direction is off.
  EXPECT_NEAR(records[1].rotation_error_deg, 0.0, 1e-9);
  const double expected_t =
      std::acos(Eigen::Vector3d(0.1, 0.01, 0)
                    .normalized()
                    .dot(Eigen::Vector3d(0.15, 0.01, 0).normalized())) *
      180.0 / M_PI;
  EXPECT_NEAR(records[1].translation_error_deg, expected_t, 1e-9);
  EXPECT_EQ(records[1].termination, "max_iterations");
}

// Mono: the methods see no depth; the final error uses the depth they return
// and the DeMoN depth errors are recorded for the identity start.
TEST(EvaluatePair, MonoModeUsesTheMethodsDepth) {
  const ImagePair pair = MakePair("p", 0.1);
  std::atomic<int> calls{0}, with_depth{0};
  EvaluationOptions o = FakeOptions({"depth2"}, 2);
  o.mode = DepthMode::kMono;
  o.method_factory = FakeFactory(&calls, &with_depth);
  const auto methods = Instances(o);
  const auto records = EvaluatePair(pair, "f", o, Raw(methods));
  EXPECT_EQ(calls.load(), 3);
  EXPECT_EQ(with_depth.load(), 0);
  // With depth 4 instead of 2, the ground-truth translation shifts points by
  // f t / 4 instead of f t / 2: errors |(1, 0.1)| px.
  EXPECT_NEAR(records[0].final_error_pct, std::hypot(1.0, 0.1) / 40.0 * 100.0,
              1e-9);
  EXPECT_NEAR(records[0].depth_l1_inv, 0.25 * std::hypot(0.1, 0.01), 1e-6);
  EXPECT_NEAR(records[0].depth_sc_inv, 0.0, 1e-6);
  EXPECT_NEAR(records[0].depth_l1_rel, 1.0, 1e-6);
  EXPECT_TRUE(std::isnan(records[1].depth_l1_inv));  // distorted trial

  // RGB-D: the method gets D0 and the error uses D0.
  o.mode = DepthMode::kRgbd;
  calls = 0;
  const auto rgbd = EvaluatePair(pair, "f", o, Raw(methods));
  EXPECT_EQ(with_depth.load(), 3);
  EXPECT_NEAR(rgbd[0].final_error_pct, 0.0, 1e-9);
}

TEST(EvaluatePair, AThrowingMethodIsRecordedAsAFailure) {
  const ImagePair pair = MakePair("p", 0.1);
  EvaluationOptions o = FakeOptions({"throw"}, 1);
  const auto methods = Instances(o);
  const auto records = EvaluatePair(pair, "f", o, Raw(methods));
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[1].termination, "exception");
  EXPECT_EQ(records[1].final_error_pct, records[1].initial_error_pct);
}

TEST(Bins, EdgesBelongToTheUpperBin) {
  EXPECT_EQ(InitialErrorBin(0.0), 0);
  EXPECT_EQ(InitialErrorBin(4.999999), 0);
  EXPECT_EQ(InitialErrorBin(5.0), 1);
  EXPECT_EQ(InitialErrorBin(9.99), 1);
  EXPECT_EQ(InitialErrorBin(10.0), 2);
  EXPECT_EQ(InitialErrorBin(25.0), 5);
  EXPECT_EQ(InitialErrorBin(29.999), 5);
  EXPECT_EQ(InitialErrorBin(30.0), 6);
  EXPECT_EQ(InitialErrorBin(100.0), 6);
  // Documented choice: above 100 % (and inf / NaN) is counted in the last bin.
  EXPECT_EQ(InitialErrorBin(250.0), 6);
  EXPECT_EQ(InitialErrorBin(kInf), 6);
  EXPECT_EQ(InitialErrorBin(kNaN), 6);
  const auto bins = EmptyErrorBins();
  ASSERT_EQ(bins.size(), 7u);
  EXPECT_EQ(bins[0].lo, 0.0);
  EXPECT_EQ(bins[0].hi, 5.0);
  EXPECT_EQ(bins[5].lo, 25.0);
  EXPECT_EQ(bins[5].hi, 30.0);
  EXPECT_EQ(bins[6].lo, 30.0);
  EXPECT_EQ(bins[6].hi, 100.0);
}

TrialRecord Rec(const std::string& method, const std::string& file, int trial,
                double initial, double final_pct, double rot = 0.0,
                double trans = 0.0) {
  TrialRecord r;
  r.method = method;
  r.file = file;
  r.pair = "p" + std::to_string(trial);
  r.trial = trial;
  r.initial_error_pct = initial;
  r.final_error_pct = final_pct;
  r.rotation_error_deg = rot;
  r.translation_error_deg = trans;
  r.termination = "max_iterations";
  return r;
}

TEST(Summarize, SuccessIsStrictlyBelowTheThreshold) {
  std::vector<TrialRecord> records = {
      Rec("m", "f", 0, 1.0, 4.9999), Rec("m", "f", 1, 1.0, 5.0),
      Rec("m", "f", 2, 1.0, 5.0001), Rec("m", "f", 3, 1.0, kInf),
      Rec("m", "f", 4, 1.0, kNaN)};
  const auto s = Summarize(records, {"m"});
  const MethodFileSummary& e = s.summaries.at("m").at("f");
  EXPECT_EQ(e.num_trials, 5);
  EXPECT_DOUBLE_EQ(e.success_ratio, 0.2);
  EXPECT_EQ(e.bins[0].count, 5);
  EXPECT_DOUBLE_EQ(e.bins[0].success_ratio, 0.2);
  EXPECT_TRUE(std::isnan(e.bins[1].success_ratio));  // empty bin
  EXPECT_EQ(e.bins[1].count, 0);
}

TEST(Summarize, BinsRecallAndMotionErrors) {
  std::vector<TrialRecord> records;
  // Identity trials: motion errors (rot 1, 2, 6 -> mean 3, median 2).
  for (double rot : {1.0, 2.0, 6.0}) {
    records.push_back(Rec("m", "f", kIdentityTrial, 50.0, 50.0, rot, 2 * rot));
  }
  // Distorted: (initial, final).
  const std::vector<std::pair<double, double>> trials = {
      {0.0, 0.5},  {4.9, 1.0},   {5.0, 1.5},    {12.0, 2.0},
      {30.0, 4.0}, {100.0, 5.0}, {150.0, 10.0}, {kInf, 0.1}};
  for (size_t i = 0; i < trials.size(); ++i) {
    records.push_back(Rec("m", "f", static_cast<int>(i), trials[i].first,
                          trials[i].second, 90.0));
  }
  // Another file, which must not mix in.
  records.push_back(Rec("m", "g", 0, 1.0, 99.0));
  const auto s = Summarize(records, {"m"});
  ASSERT_EQ(s.files, (std::vector<std::string>{"f", "g"}));
  const MethodFileSummary& e = s.summaries.at("m").at("f");
  EXPECT_EQ(e.num_pairs, 3);
  EXPECT_DOUBLE_EQ(e.rotation_error_deg.mean, 3.0);
  EXPECT_DOUBLE_EQ(e.rotation_error_deg.median, 2.0);
  EXPECT_DOUBLE_EQ(e.translation_error_deg.mean, 6.0);
  EXPECT_DOUBLE_EQ(e.translation_error_deg.median, 4.0);
  EXPECT_EQ(e.num_trials, 8);
  // final < 1: 0.5, 0.1; < 2: + 1.0, 1.5; < 5: + 2.0, 4.0.
  EXPECT_DOUBLE_EQ(e.recall_1, 2.0 / 8);
  EXPECT_DOUBLE_EQ(e.recall_2, 4.0 / 8);
  EXPECT_DOUBLE_EQ(e.recall_5, 6.0 / 8);
  EXPECT_DOUBLE_EQ(e.success_ratio, 6.0 / 8);
  const std::vector<int> counts = {2, 1, 1, 0, 0, 0, 4};
  for (int b = 0; b < 7; ++b) EXPECT_EQ(e.bins[b].count, counts[b]) << b;
  EXPECT_DOUBLE_EQ(e.bins[0].success_ratio, 1.0);
  // [30, 100]: 30 -> 4.0 ok, 100 -> 5.0 no, 150 -> 10 no, inf -> 0.1 ok.
  EXPECT_DOUBLE_EQ(e.bins[6].success_ratio, 0.5);
  EXPECT_EQ(e.initial_above_100, 2);
  EXPECT_EQ(s.summaries.at("m").at("g").num_trials, 1);
  EXPECT_DOUBLE_EQ(s.summaries.at("m").at("g").success_ratio, 0.0);
}

TEST(Summarize, MeanMedian) {
  EXPECT_TRUE(std::isnan(ComputeMeanMedian({}).mean));
  EXPECT_DOUBLE_EQ(ComputeMeanMedian({4, 1, 3, 2}).median, 2.5);
  EXPECT_DOUBLE_EQ(ComputeMeanMedian({4, 1, 3, 2}).mean, 2.5);
}

TEST(EvaluationFileName, KeepsNamesApartAndSafe) {
  EXPECT_EQ(EvaluationFileName("0001"), "0001");
  EXPECT_EQ(EvaluationFileName("group/0"), "group%2F0");
  EXPECT_EQ(EvaluationFileName("a b"), "a%20b");
  EXPECT_NE(EvaluationFileName("a/b"), EvaluationFileName("a%2Fb"));
  EXPECT_EQ(EvaluationFileName(".."), "%2E.");
  EXPECT_EQ(DataFileLabel("/x/y/sun3d_dev.h5"), "sun3d_dev");
  EXPECT_EQ(DataFileLabel("/x/tum_seq/"), "tum_seq");
}

// An in-memory data file whose reads are counted.
EvaluationInput MakeInput(const std::string& label,
                          const std::vector<std::string>& names,
                          std::atomic<int>* reads = nullptr) {
  EvaluationInput in;
  in.path = "/memory/" + label + ".h5";
  in.label = label;
  in.hash = "fnv1a64:" + label;
  in.pair_names = names;
  in.read_pair = [names, reads](size_t i) {
    if (reads) ++*reads;
    // Translation grows with the name's last digit so pairs differ.
    return MakePair(names[i], 0.05 + 0.03 * (names[i].back() - '0'));
  };
  return in;
}

std::vector<EvaluationInput> TwoFiles(std::atomic<int>* reads = nullptr) {
  return {MakeInput("alpha", {"a/0", "a/1", "a/2", "a/3", "a/4"}, reads),
          MakeInput("beta", {"b0", "b1", "b2"}, reads)};
}

TEST(RunEvaluation, WritesTheReportFiles) {
  const std::string dir = test::MakeTempDir("eval_files");
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  const EvaluationReport r = RunEvaluation(o, TwoFiles(), dir);
  EXPECT_EQ(r.pairs_evaluated, 8);
  EXPECT_EQ(r.records.size(), 8u * 2 * 5);
  for (const char* f : {"report.json", "summary.json", "summary.md",
                        "trials.csv", "cdf.csv", "success_by_bin.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / f)) << f;
  }
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) /
                                      "pairs/alpha/a%2F0.json"));
  const std::string summary = ReadFile(dir + "/summary.json");
  EXPECT_NE(summary.find("\"rotation_error_deg\""), std::string::npos);
  EXPECT_NE(summary.find("\"recall\""), std::string::npos);
  EXPECT_NE(summary.find("\"bins\""), std::string::npos);
  const std::string md = ReadFile(dir + "/summary.md");
  EXPECT_NE(md.find("## alpha"), std::string::npos);
  EXPECT_NE(md.find("| seed | 7 |"), std::string::npos);
  EXPECT_NE(md.find("fnv1a64:beta"), std::string::npos);
  // half converges from every start here (halving a <= 10 deg distortion).
  const MethodFileSummary& keep = r.summary.summaries.at("keep").at("alpha");
  const MethodFileSummary& half = r.summary.summaries.at("half").at("alpha");
  EXPECT_EQ(keep.num_trials, 20);
  EXPECT_EQ(keep.num_pairs, 5);
  EXPECT_GE(half.recall_5, keep.recall_5);
  // trials.csv: header + one line per trial.
  const std::string csv = ReadFile(dir + "/trials.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 80);
}

// Pairs are matched by name: the order of a file's pairs does not change any
// trial.
TEST(RunEvaluation, MatchesPairsByName) {
  const std::string d1 = test::MakeTempDir("eval_order1");
  const std::string d2 = test::MakeTempDir("eval_order2");
  EvaluationOptions o = FakeOptions({"half"}, 3);
  RunEvaluation(o, {MakeInput("f", {"p1", "p2", "p3"})}, d1);
  RunEvaluation(o, {MakeInput("f", {"p3", "p1", "p2"})}, d2);
  EXPECT_EQ(SummaryJson(LoadEvaluation(d1)), SummaryJson(LoadEvaluation(d2)));
  const auto a = LoadEvaluation(d1).records;
  const auto b = LoadEvaluation(d2).records;
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].pair, b[i].pair);
    EXPECT_EQ(a[i].final_error_pct, b[i].final_error_pct);
  }
}

TEST(RunEvaluation, ResumeSkipsDonePairsAndGivesTheSameSummary) {
  const std::string full = test::MakeTempDir("eval_full");
  const std::string resumed = test::MakeTempDir("eval_resumed");
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  const std::string reference = SummaryJson(RunEvaluation(o, TwoFiles(), full));

  // A first, partial run (the a/* pairs only), then the whole set.
  EvaluationOptions partial = o;
  partial.pair_glob = "a/*";
  EXPECT_EQ(RunEvaluation(partial, TwoFiles(), resumed).pairs_evaluated, 5);
  std::atomic<int> reads{0}, calls{0};
  EvaluationOptions counted = o;
  counted.method_factory = FakeFactory(&calls);
  counted.num_jobs = 2;
  const EvaluationReport r = RunEvaluation(counted, TwoFiles(&reads), resumed);
  EXPECT_EQ(r.pairs_skipped, 5);
  EXPECT_EQ(r.pairs_evaluated, 3);
  EXPECT_EQ(reads.load(), 3);
  EXPECT_EQ(calls.load(), 3 * 2 * 5);
  EXPECT_EQ(SummaryJson(r), reference);
  EXPECT_EQ(ReadFile(resumed + "/summary.json"), reference);

  // Resuming with another configuration is refused, naming the difference.
  EvaluationOptions other = o;
  other.seed = 8;
  try {
    RunEvaluation(other, TwoFiles(), resumed);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos)
        << e.what();
  }
}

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

TEST(RunEvaluation, RejectsUnknownMethodsBeforeAnyWork) {
  std::atomic<int> reads{0};
  EvaluationOptions o = FakeOptions({"keep", "nope"}, 1);
  const std::string dir = test::MakeTempDir("eval_unknown");
  EXPECT_THROW(RunEvaluation(o, TwoFiles(&reads), dir), Error);
  EXPECT_EQ(reads.load(), 0);
}

}  // namespace
}  // namespace regnet
