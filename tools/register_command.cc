// `regnet register DATA --method M ...`: registers pairs with one method and
// prints the DeMoN errors and the reprojection error before and after
// (docs/PROTOCOL.md sections 1 and 3).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/geometry/pose_distortion.h"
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
  MotionErrors initial_errors;
  MotionErrors final_errors;
  double reprojection_initial = 0.0;  // % of the width; NaN without depth
  double reprojection_final = 0.0;
  double time_ms = 0.0;
  RegistrationSummary summary;
};

// The starting pose of `pair` under --init.
struct InitSpec {
  bool distorted = false;
  DistortionOptions distortion;
};

InitSpec ParseInit(const std::string& text) {
  InitSpec spec;
  if (text == "identity") return spec;
  const std::string prefix = "distorted:";
  REGNET_CHECK(text.compare(0, prefix.size(), prefix) == 0)
      << "--init must be 'identity' or 'distorted:A_DEG,B,SEED' (or "
         "distorted:paper[,SEED], distorted:wide[,SEED]), got '"
      << text << "'";
  spec.distorted = true;
  spec.distortion = DistortionOptions::Parse(text.substr(prefix.size()));
  return spec;
}

Rigid3d InitialPose(const ImagePair& pair, const InitSpec& spec) {
  if (!spec.distorted) return Rigid3d::Identity();
  // Trial 0 of the convergence study's trials for this pair (same seeds as
  // eval).
  return DistortedPose(pair.cam1_from_cam0(), MeanValidDepth(pair.v0.depth),
                       spec.distortion, pair.name, 0);
}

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

nlohmann::json ToJson(const PairOutcome& o, const std::string& method) {
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    r.push_back(
        {o.pose.rotation(i, 0), o.pose.rotation(i, 1), o.pose.rotation(i, 2)});
  }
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
      "rotation error deg mean %.3f median %.3f; translation error deg mean "
      "%.3f "
      "median %.3f; reprojection %% median %.3f; success (< %.0f %%) %d/%d; "
      "failures %d; time ms mean %.1f\n",
      Mean(rot), Median(rot), Mean(tra), Median(tra), Median(rep),
      kSuccessReprojectionPercent, successes, with_reprojection, failures,
      Mean(ms));
}

}  // namespace

int RunRegister(int argc, char** argv) {
  CLI::App app{
      "Register image pairs of a dataset with one method (docs/PROTOCOL.md "
      "section "
      "4) "
      "and print, per pair, the DeMoN rotation and translation-angle errors "
      "and "
      "the reprojection error (% of the image width) of the initial and the "
      "estimated pose. The reprojection error uses v0's ground-truth depth D0 "
      "for "
      "the initial pose and the method's depth (RegistrationResult::depth0, D0 "
      "in "
      "RGB-D mode) for the final one; it is undefined (NaN, JSON null) without "
      "D0 "
      "and infinite (null) when a point falls behind v1. Note: `sift` returns "
      "a "
      "unit translation, so its reprojection error is not meaningful. In mono "
      "mode the method sees the pair without any depth. --json prints "
      "{\"pairs\": [{\"name\", \"method\", \"R\": 3x3, \"t\": [3], "
      "\"rotation_error_deg\", \"translation_error_deg\", "
      "\"rotation_error_initial_deg\", \"translation_error_initial_deg\", "
      "\"reprojection_error_initial\", \"reprojection_error_final\", "
      "\"time_ms\", "
      "\"termination\", \"num_iterations\", \"message\"}, ...]} with R, t the "
      "estimated cam1_from_cam0. A pair the method cannot register is reported "
      "with termination \"failure\" and its initial pose.",
      "regnet register"};
  std::string path, method_name, init_text = "identity", size_text,
                                 mode_text = "rgbd";
  std::vector<std::string> pair_names;
  bool json = false, quiet = false;
  MethodOptions options;
  DatasetOptions dataset_options;
  std::string methods_help = "registration method:";
  for (const auto& n : RegistrationMethodNames()) methods_help += " " + n;
  app.add_option("data", path, "dataset file or directory")->required();
  app.add_option("--pair", pair_names,
                 "only these pairs (by name; repeatable)");
  app.add_option("--method", method_name, methods_help)->required();
  app.add_option(
         "--init", init_text,
         "initial pose: identity, or distorted:A_DEG,B,SEED (rotation "
         "components uniform in [-A, A] deg, translation norm uniform in "
         "[0, B * mean(D0)]; also distorted:paper[,SEED] = 10,0.1 and "
         "distorted:wide[,SEED] = 20,0.25); trial 0 of `regnet eval`'s "
         "trials")
      ->capture_default_str();
  app.add_option("--size", size_text,
                 "working resolution WxH (default: the stored size; learned "
                 "methods use their model's size)");
  app.add_option("--mode", mode_text, "input mode: rgbd (D0 given) or mono")
      ->capture_default_str()
      ->check(CLI::IsMember({"rgbd", "mono"}));
  app.add_option("--model", options.model_path, "model file (learned methods)");
  app.add_option("--iters", options.iterations_per_level,
                 "iterations per pyramid level")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  app.add_option("--max-points", options.conventional_max_points,
                 "conventional: at most about N points per pyramid level (the "
                 "pixel of largest gradient of each block); 0 = every pixel "
                 "with depth, else at least 32")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--threads", options.num_threads,
                 "CPU threads the method may use")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--tum-stride", dataset_options.tum_stride,
                 "TUM input: pair frame i with frame i + stride")
      ->capture_default_str();
  app.add_option("--tum-pairs", dataset_options.tum_pairs,
                 "TUM input: explicit pairs \"t0:t1,t0:t1\" of rgb timestamps");
  app.add_option("--tum-intrinsics", dataset_options.tum_intrinsics,
                 "TUM input: \"fx,fy,cx,cy\"");
  app.add_flag("--json", json, "machine-readable output on stdout");
  app.add_flag("--quiet", quiet, "no progress bar");

  return RunCommand(app, argc, argv, [&]() {
    if (!size_text.empty())
      ParseSize(size_text, &options.width, &options.height);
    options.mode = mode_text == "mono" ? DepthMode::kMono : DepthMode::kRgbd;
    const InitSpec init = ParseInit(init_text);
    auto method = CreateRegistrationMethod(method_name, options);
    auto dataset = OpenDataset(path, dataset_options);

    std::vector<size_t> indices;
    if (pair_names.empty()) {
      for (size_t i = 0; i < dataset->NumPairs(); ++i) indices.push_back(i);
    } else {
      for (const auto& name : pair_names)
        indices.push_back(dataset->IndexOf(name));
    }

    std::vector<PairOutcome> outcomes;
    ProgressBar progress("register " + method_name,
                         static_cast<int64_t>(indices.size()),
                         quiet || indices.size() < kProgressBarMinPairs);
    for (size_t index : indices) {
      const ImagePair pair = dataset->ReadPair(index);
      const Rigid3d gt = pair.cam1_from_cam0();
      const Rigid3d start = InitialPose(pair, init);
      RegistrationResult result;
      if (options.mode == DepthMode::kMono) {
        ImagePair no_depth = pair;
        no_depth.v0.depth = ImageF();
        no_depth.v1.depth = ImageF();
        result = method->Register(no_depth, start);
      } else {
        result = method->Register(pair, start);
      }
      PairOutcome o;
      o.name = pair.name;
      o.pose = result.cam1_from_cam0;
      o.summary = result.summary;
      o.time_ms = result.summary.time_ms;
      o.initial_errors = ComputeMotionErrors(gt, start);
      o.final_errors = ComputeMotionErrors(gt, o.pose);
      o.reprojection_initial = SafeReprojection(pair, start, ImageF());
      o.reprojection_final = SafeReprojection(pair, o.pose, result.depth0);
      outcomes.push_back(std::move(o));
      progress.Increment();
    }
    progress.Finish();

    if (json) {
      nlohmann::json pairs = nlohmann::json::array();
      for (const PairOutcome& o : outcomes)
        pairs.push_back(ToJson(o, method->Name()));
      nlohmann::json doc = {
          {"data", dataset->path()},
          {"method", method->Name()},
          {"init", init_text},
          {"iterations_per_level", options.iterations_per_level},
          {"width", options.width},
          {"height", options.height},
          {"mode", mode_text},
          {"pairs", pairs}};
      if (method->Name() == "conventional")
        doc["conventional_max_points"] = options.conventional_max_points;
      std::printf("%s\n", doc.dump(2).c_str());
    } else {
      PrintTable(outcomes, method->Name(), dataset->path(), init_text);
    }
    return 0;
  });
}

}  // namespace regnet
