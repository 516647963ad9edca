// `regnet register`: one method on the pairs of a dataset, with the DeMoN
// errors and the reprojection error (docs/PROTOCOL.md sections 1 and 3) before
// and after.
#include "tools/register_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/geometry/pose_distortion.h"
#include "core/geometry/trajectory.h"
#include "core/methods/registration_method.h"
#include "core/util/check.h"
#include "core/util/progress_bar.h"
#include "loaders/io/dataset.h"
#include "tools/command_util.h"
#include "tools/commands.h"

namespace regnet {
namespace {

// More pairs than this get a progress bar on stderr.
constexpr int kProgressBarMinPairs = 4;

struct PairOutcome {
  std::string name;
  Rigid3d pose;
  // v0's ground-truth pose, where a trajectory through the pair starts.
  Rigid3d world_from_cam0_gt;
  MotionErrors initial_errors;
  MotionErrors final_errors;
  double reprojection_initial = 0.0;  // % of the width; NaN without depth
  double reprojection_final = 0.0;
  double time_ms = 0.0;
  RegistrationSummary summary;
  RegistrationVerdict verdict;
  // Composed methods: each stage, and the index of the kept one (-1: the
  // start pose).
  std::vector<StageResult> stages;
  int kept_stage = -1;
};

double SafeReprojection(const ImagePair& pair, const Rigid3d& pose,
                        const ImageF& depth0) {
  if (pair.v0.depth.empty()) return std::numeric_limits<double>::quiet_NaN();
  return ReprojectionErrorPercent(pair, pose, depth0);
}

nlohmann::json JsonNumber(double v) {
  // JSON has no NaN / inf: null says "undefined" (no depth, or a point behind
  // v1).
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json RotationJson(const Rigid3d& pose) {
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    r.push_back(
        {pose.rotation(i, 0), pose.rotation(i, 1), pose.rotation(i, 2)});
  }
  return r;
}

nlohmann::json VerdictJson(const RegistrationVerdict& v) {
  return {{"trusted", v.trusted},
          {"reason", v.reason},
          {"checked", v.checked},
          {"photometric_cost", JsonNumber(v.cost)},
          {"unrelated_cost", JsonNumber(v.unrelated_cost)},
          {"overlap", JsonNumber(v.overlap)}};
}

// A composed method's stages: poses, terminations, times and checks.
nlohmann::json StagesJson(const PairOutcome& o) {
  nlohmann::json stages = nlohmann::json::array();
  for (const StageResult& s : o.stages) {
    const Eigen::Vector3d& t = s.cam1_from_cam0.translation;
    stages.push_back(
        {{"method", s.method},
         {"start", s.start},
         {"R", RotationJson(s.cam1_from_cam0)},
         {"t", {t.x(), t.y(), t.z()}},
         {"termination", TerminationTypeName(s.summary.termination)},
         {"message", s.summary.message},
         {"time_ms", s.summary.time_ms},
         {"check_cost",
          s.check_valid ? JsonNumber(s.check_cost) : nlohmann::json(nullptr)},
         {"check_num_valid", s.check_num_valid}});
  }
  return stages;
}

// The pair's pose, errors, time and termination.
nlohmann::json PairJson(const PairOutcome& o, const std::string& method) {
  const nlohmann::json r = RotationJson(o.pose);
  return {
      {"name", o.name},
      {"method", method},
      {"R", r},
      {"t",
       {o.pose.translation.x(), o.pose.translation.y(),
        o.pose.translation.z()}},
      {"rotation_error_deg", JsonNumber(o.final_errors.rotation_deg)},
      {"translation_error_deg", JsonNumber(o.final_errors.translation_deg)},
      {"rotation_error_initial_deg", JsonNumber(o.initial_errors.rotation_deg)},
      {"translation_error_initial_deg",
       JsonNumber(o.initial_errors.translation_deg)},
      {"reprojection_error_initial", JsonNumber(o.reprojection_initial)},
      {"reprojection_error_final", JsonNumber(o.reprojection_final)},
      {"time_ms", o.time_ms},
      {"termination", TerminationTypeName(o.summary.termination)},
      {"num_iterations", o.summary.num_iterations},
      {"message", o.summary.message},
  };
}

nlohmann::json ToJson(const PairOutcome& o, const std::string& method) {
  nlohmann::json j = PairJson(o, method);
  j["verdict"] = VerdictJson(o.verdict);
  if (!o.stages.empty()) {
    j["stages"] = StagesJson(o);
    j["kept_stage"] =
        o.kept_stage < 0 ? std::string("init") : o.stages[o.kept_stage].method;
  }
  return j;
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0.0;
  for (double x : v) s += x;
  return s / v.size();
}

void PrintTable(const std::vector<PairOutcome>& outcomes,
                const std::string& method, const std::string& path,
                const std::string& init_text) {
  std::printf("%s: %zu pairs, method %s, init %s\n", path.c_str(),
              outcomes.size(), method.c_str(), init_text.c_str());
  std::printf("%-28s %9s %9s %9s %9s %9s %9s %9s  %s\n", "pair", "rot0 deg",
              "rot deg", "tra0 deg", "tra deg", "reproj0 %", "reproj %", "ms",
              "termination");
  std::vector<double> rot, tra, rep, ms;
  int failures = 0, successes = 0, with_reprojection = 0;
  for (const PairOutcome& o : outcomes) {
    std::printf("%-28s %9.3f %9.3f %9.3f %9.3f %9.3f %9.3f %9.1f  %s%s%s\n",
                o.name.c_str(), o.initial_errors.rotation_deg,
                o.final_errors.rotation_deg, o.initial_errors.translation_deg,
                o.final_errors.translation_deg, o.reprojection_initial,
                o.reprojection_final, o.time_ms,
                TerminationTypeName(o.summary.termination),
                o.summary.usable() ? "" : ": ",
                o.summary.usable() ? "" : o.summary.message.c_str());
    if (!o.summary.usable()) ++failures;
    rot.push_back(o.final_errors.rotation_deg);
    tra.push_back(o.final_errors.translation_deg);
    ms.push_back(o.time_ms);
    if (!std::isnan(o.reprojection_final)) {
      ++with_reprojection;
      rep.push_back(o.reprojection_final);
      if (o.reprojection_final < kSuccessReprojectionPercent) ++successes;
    }
  }
  if (outcomes.empty()) return;
  std::printf(
      "rotation error deg mean %.3f median %.3f; translation error deg "
      "mean %.3f median %.3f; reprojection %% median %.3f; success "
      "(< %.0f %%) %d/%d; failures %d; time ms mean %.1f\n",
      Mean(rot), Median(rot), Mean(tra), Median(tra), Median(rep),
      kSuccessReprojectionPercent, successes, with_reprojection, failures,
      Mean(ms));
}

// Registers `pair` from `start` (without depth in mono mode) and measures the
// errors of the start and the estimate.
PairOutcome RegisterPair(const ImagePair& pair, const Rigid3d& start,
                         DepthMode mode, RegistrationMethod* method) {
  RegistrationResult result;
  if (mode == DepthMode::kMono) {
    ImagePair no_depth = pair;
    no_depth.v0.depth = ImageF();
    no_depth.v1.depth = ImageF();
    result = method->Register(no_depth, start);
  } else {
    result = method->Register(pair, start);
  }
  const Rigid3d gt = pair.cam1_from_cam0();
  PairOutcome o;
  o.name = pair.name;
  o.pose = result.cam1_from_cam0;
  o.world_from_cam0_gt = pair.v0.cam_from_world.Inverse();
  o.summary = result.summary;
  o.verdict = result.verdict;
  o.stages = result.stages;
  o.kept_stage = result.kept_stage;
  o.time_ms = result.summary.time_ms;
  o.initial_errors = ComputeMotionErrors(gt, start);
  o.final_errors = ComputeMotionErrors(gt, o.pose);
  o.reprojection_initial = SafeReprojection(pair, start, ImageF());
  o.reprojection_final = SafeReprojection(pair, o.pose, result.depth0);
  return o;
}

void PrintJson(const std::vector<PairOutcome>& outcomes,
               const RegisterCommandOptions& options,
               const MethodOptions& method_options, const std::string& method,
               const std::string& path) {
  nlohmann::json pairs = nlohmann::json::array();
  for (const PairOutcome& o : outcomes) pairs.push_back(ToJson(o, method));
  nlohmann::json doc = {
      {"data", path},
      {"method", method},
      {"init", options.init},
      {"iterations_per_level", method_options.iterations_per_level},
      // The working size: --size, or null when every pair is registered at
      // its stored size.
      {"width", options.size.empty() ? nlohmann::json(nullptr)
                                     : nlohmann::json(method_options.width)},
      {"height", options.size.empty() ? nlohmann::json(nullptr)
                                      : nlohmann::json(method_options.height)},
      {"mode", options.mode},
      {"pairs", pairs}};
  if (method == "conventional")
    doc["conventional_max_points"] = method_options.conventional_max_points;
  std::printf("%s\n", doc.dump(2).c_str());
}

// SequenceChainOrder, or an error naming --trajectory.
std::vector<size_t> TrajectoryChainOrder(const std::vector<std::string>& names,
                                         std::vector<std::string>* frames) {
  const auto order = SequenceChainOrder(names, frames);
  REGNET_CHECK(order.has_value())
      << "--trajectory: the pairs do not chain consecutive frames (names "
         "'<t0>_<t1>', each pair starting at the frame where another ends, "
         "as a TUM sequence with --tum-stride 1 gives)";
  return *order;
}

// Writes the chained trajectory of the outcomes and says so on stderr (stdout
// may be JSON).
void WriteTrajectory(const std::vector<PairOutcome>& outcomes,
                     const std::string& path) {
  std::vector<SequencePairEstimate> pairs;
  for (const PairOutcome& o : outcomes)
    pairs.push_back({o.name, o.pose, o.world_from_cam0_gt});
  const std::vector<TumPose> trajectory = ChainedTrajectory(pairs);
  WriteTumTrajectory(trajectory, path);
  std::fprintf(stderr,
               "wrote %s: %zu poses (world_from_cam, TUM format), the first "
               "at its ground-truth pose\n",
               path.c_str(), trajectory.size());
}

// What the method is created with: options.method_options with the working
// size and the input mode.
MethodOptions MethodOptionsFor(const RegisterCommandOptions& options) {
  MethodOptions m = options.method_options;
  if (!options.size.empty()) ParseSize(options.size, &m.width, &m.height);
  m.mode = options.mode == "mono" ? DepthMode::kMono : DepthMode::kRgbd;
  return m;
}

}  // namespace

InitSpec ParseInit(const std::string& text) {
  InitSpec spec;
  if (text == "identity") return spec;
  const std::string prefix = "distorted:";
  REGNET_CHECK(text.compare(0, prefix.size(), prefix) == 0)
      << "--init must be 'identity' or 'distorted:A_DEG,B,SEED' (or "
         "distorted:paper[,SEED], distorted:wide[,SEED]), got '"
      << text << "'";
  spec.distorted = true;
  try {
    spec.distortion = DistortionOptions::Parse(text.substr(prefix.size()));
  } catch (const Error& e) {
    REGNET_THROW() << "--init " << text << ": " << e.what();
  }
  return spec;
}

Rigid3d InitialPose(const ImagePair& pair, const InitSpec& spec) {
  if (!spec.distorted) return Rigid3d::Identity();
  // Trial 0 of the convergence study's trials for this pair (same seeds as
  // eval).
  return DistortedPose(pair.cam1_from_cam0(), MeanValidDepth(pair.v0.depth),
                       spec.distortion, pair.name, 0);
}

std::vector<TumPose> ChainedTrajectory(
    const std::vector<SequencePairEstimate>& pairs) {
  std::vector<std::string> names, frames;
  for (const auto& p : pairs) names.push_back(p.name);
  const std::vector<size_t> order = TrajectoryChainOrder(names, &frames);
  std::vector<Rigid3d> next_from_prev;
  for (size_t i : order) next_from_prev.push_back(pairs[i].cam1_from_cam0);
  const std::vector<Rigid3d> world_from_cam =
      ChainPairMotions(pairs[order.front()].world_from_cam0_gt, next_from_prev);
  std::vector<TumPose> trajectory;
  for (size_t k = 0; k < frames.size(); ++k) {
    TumPose pose;
    pose.timestamp = frames[k];
    pose.time = std::strtod(frames[k].c_str(), nullptr);
    pose.world_from_cam = world_from_cam[k];
    trajectory.push_back(pose);
  }
  return trajectory;
}

void RegisterCommandOptions::Check() const {
  REGNET_CHECK(!data.empty()) << "the dataset DATA is required";
  REGNET_CHECK(!method.empty()) << "--method is required";
  ParseInit(init);
  REGNET_CHECK(mode == "rgbd" || mode == "mono")
      << "--mode must be rgbd or mono, got '" << mode << "'";
  const MethodOptions m = MethodOptionsFor(*this);
  CheckInRange("--iters", m.iterations_per_level, kItersRange);
  REGNET_CHECK(m.conventional_max_points >= 0)
      << "--max-points must be >= 0, got " << m.conventional_max_points;
  CheckInRange("--threads", m.num_threads, kThreadsRange);
  REGNET_CHECK(size.empty() || !UsesModelInputSize(method))
      << "--size does not apply to method '" << method
      << "': the learned methods register at their model's input size";
  m.Check();
  CheckDatasetOptions(dataset);
  CheckInputFile(m.model_path, "--model");
}

void RegisterCommand(const RegisterCommandOptions& options) {
  options.Check();
  const MethodOptions method_options = MethodOptionsFor(options);
  const InitSpec init = ParseInit(options.init);
  auto method = CreateRegistrationMethod(options.method, method_options);
  auto dataset = OpenDataset(options.data, options.dataset);
  const std::vector<size_t> indices = PairIndices(*dataset, options.pairs);
  if (!options.trajectory.empty()) {
    // Refuse before any work when the pairs cannot make a trajectory.
    std::vector<std::string> names;
    for (size_t index : indices) names.push_back(dataset->PairNames()[index]);
    TrajectoryChainOrder(names, nullptr);
  }

  std::vector<PairOutcome> outcomes;
  ProgressBar progress("register " + options.method,
                       static_cast<int64_t>(indices.size()),
                       options.quiet || indices.size() < kProgressBarMinPairs);
  for (size_t index : indices) {
    const ImagePair pair = dataset->ReadPair(index);
    outcomes.push_back(RegisterPair(pair, InitialPose(pair, init),
                                    method_options.mode, method.get()));
    progress.Increment();
  }
  progress.Finish();
  if (options.json) {
    PrintJson(outcomes, options, method_options, method->Name(),
              dataset->path());
  } else {
    PrintTable(outcomes, method->Name(), dataset->path(), options.init);
  }
  if (!options.trajectory.empty())
    WriteTrajectory(outcomes, options.trajectory);
}

int RunRegister(int argc, char** argv) {
  CLI::App app{
      "Register image pairs of a dataset with one method (docs/PROTOCOL.md "
      "section 4) and print, per pair, the DeMoN rotation and "
      "translation-angle errors and the reprojection error (% of the image "
      "width) of the initial and the estimated pose. The reprojection error "
      "uses v0's ground-truth depth D0 for the initial pose and the method's "
      "depth (RegistrationResult::depth0, D0 in RGB-D mode) for the final "
      "one; it is undefined (NaN, JSON null) without D0 and infinite (null) "
      "when a point falls behind v1. Note: `sift` returns a unit "
      "translation, so its reprojection error is not meaningful. In mono "
      "mode the method sees the pair without any depth. --json prints "
      "{\"pairs\": [{\"name\", \"method\", \"R\": 3x3, \"t\": [3], "
      "\"rotation_error_deg\", \"translation_error_deg\", "
      "\"rotation_error_initial_deg\", \"translation_error_initial_deg\", "
      "\"reprojection_error_initial\", \"reprojection_error_final\", "
      "\"time_ms\", \"termination\", \"num_iterations\", \"message\"}, ...]} "
      "with R, t the estimated cam1_from_cam0. A pair the method cannot "
      "register is reported with termination \"failure\" "
      "and its initial pose.",
      "regnet register"};
  RegisterCommandOptions options;
  MethodOptions& method = options.method_options;
  std::string methods_help = "registration method:";
  for (const auto& n : RegistrationMethodNames()) methods_help += " " + n;
  app.add_option("data", options.data, "dataset file or directory")->required();
  app.add_option("--pair", options.pairs,
                 "only these pairs (by name; repeatable)");
  app.add_option("--method", options.method, methods_help)->required();
  app.add_option("--init", options.init,
                 "initial pose: identity, or distorted:A_DEG,B,SEED (rotation "
                 "components uniform in [-A, A] deg, translation norm uniform "
                 "in [0, B * mean(D0)]; also distorted:paper[,SEED] = 10,0.1 "
                 "and distorted:wide[,SEED] = 20,0.25); trial 0 of "
                 "`regnet eval`'s trials")
      ->capture_default_str();
  AddSizeOption(app, &options.size,
                "working resolution WxH (default: the stored size; not for "
                "the learned methods, which use their model's input size)");
  app.add_option("--mode", options.mode, "input mode: rgbd (D0 given) or mono")
      ->capture_default_str()
      ->check(CLI::IsMember({"rgbd", "mono"}));
  app.add_option("--model", method.model_path, "model file (learned methods)");
  AddIntOption(app, "--iters", &method.iterations_per_level,
               "iterations per pyramid level", kItersRange);
  app.add_option("--max-points", method.conventional_max_points,
                 "conventional: at most about N points per pyramid level (the "
                 "pixel of largest gradient of each block); 0 = every pixel "
                 "with depth, else at least 32")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  AddIntOption(app, "--threads", &method.num_threads,
               "CPU threads the method may use", kThreadsRange);
  AddDatasetOptions(app, &options.dataset);
  app.add_option("--trajectory", options.trajectory,
                 "also write the trajectory chained from the pair motions, "
                 "'timestamp tx ty tz qx qy qz qw' (world_from_cam, the TUM "
                 "benchmark's format) per frame, the first frame at its "
                 "ground-truth pose; needs pairs of consecutive frames (a TUM "
                 "sequence with --tum-stride 1)");
  app.add_flag("--json", options.json, "machine-readable output on stdout");
  app.add_flag("--quiet", options.quiet, "no progress bar");
  return RunCommand(app, argc, argv, [&]() {
    RegisterCommand(options);
    return 0;
  });
}

}  // namespace regnet
