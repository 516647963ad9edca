#include "core/methods/learned_methods.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>

#include "core/nn/regnet_model_torch.h"
#include "core/nn/torch_geometry.h"
#include "core/nn/trainer.h"
#include "core/util/check.h"
#include "core/util/malloc_tuning.h"

namespace regnet {
namespace {

// A [1,1,h,w] depth of the pipeline at v0's stored resolution.
ImageF StoredDepth(const torch::Tensor& depth, const ImagePair& pair) {
  const torch::Tensor d =
      ResizeMap(depth, pair.v0.image.height(), pair.v0.image.width(), false)
          .contiguous()
          .to(torch::kFloat32);
  ImageF stored(pair.v0.image.width(), pair.v0.image.height(), 1);
  std::memcpy(stored.data(), d.data_ptr<float>(),
              stored.size() * sizeof(float));
  return stored;
}

class LearnedMethod : public RegistrationMethod {
 public:
  LearnedMethod(const std::string& name, const MethodOptions& options)
      : name_(name), options_(options) {
    REGNET_CHECK(!options.model_path.empty())
        << "method '" << name << "' needs a model file (--model)";
    TuneMalloc();
    model_ = LoadModel(options.model_path, torch::kCPU, &info_);
    model_->eval();
    const bool jpn = info_.config.has_jpn();
    if (name == "learned-feature") {
      REGNET_CHECK(!jpn)
          << "method 'learned-feature' needs a model trained with the "
             "numerical Jacobian (regnet train --jacobian numerical); "
          << info_.path << " has a Jacobian Prediction Network ("
          << JacobianModeName(info_.config.jacobian_mode)
          << "): use it with 'regnet' or 'regnet-nj'";
    } else {
      REGNET_CHECK(jpn)
          << "method '" << name
          << "' needs a model trained with the learned Jacobian "
             "(regnet train --jacobian learned); "
          << info_.path
          << " was trained with the numerical Jacobian: use it with "
             "'learned-feature'";
    }
    learned_jacobian_ = name == "regnet";
    const std::string lambda = info_.MetadataValue("lm_lambda");
    lambda_ = lambda.empty() ? 1e-2 : std::stod(lambda);
    // Models from before the option ran every level with fixed lambda.
    adaptive_fine_levels_ =
        info_.MetadataValue("lm_adaptive_fine_levels") == "1";
    // Print each model once per process (tools create a method per thread).
    static std::mutex mutex;
    static std::string printed;
    std::lock_guard<std::mutex> lock(mutex);
    if (printed != info_.path + info_.hash) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(), info_.Brief().c_str());
      printed = info_.path + info_.hash;
    }
  }

  std::string Name() const override { return name_; }
  bool RequiresDepth() const override { return false; }

  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& cam1_from_cam0_init) override {
    const auto t0 = std::chrono::steady_clock::now();
    RegistrationResult result;
    result.cam1_from_cam0 = cam1_from_cam0_init;
    const bool mono = options_.mode == DepthMode::kMono;
    auto finish = [&](RegistrationResult& r) {
      r.summary.time_ms = std::chrono::duration<double, std::milli>(
                              std::chrono::steady_clock::now() - t0)
                              .count();
      return r;
    };
    if (!mono && pair.v0.depth.empty()) {
      result.summary.termination = TerminationType::kFailure;
      result.summary.message = "RGB-D mode but v0 has no depth";
      return finish(result);
    }
    try {
      at::set_num_threads(options_.num_threads);
      torch::NoGradGuard no_grad;
      const NetworkConfig& c = model_->config();
      const PairBatch batch =
          MakePairBatch({&pair}, c.input_width, c.input_height, torch::kCPU);
      const torch::Tensor init =
          tg::PosesToTensor({cam1_from_cam0_init}, batch.pose_gt.options());
      RegistrationOptions ro;
      ro.iterations_per_level = options_.iterations_per_level;
      ro.initial_lambda = lambda_;
      ro.adaptive_lambda = false;
      ro.differentiable = false;
      ro.refine_depth_weights = mono;
      ro.min_valid_pixels = 8;
      PipelineOptions po;
      po.mono = mono;
      po.learned_jacobian = learned_jacobian_;
      po.solver = ro;
      po.adaptive_fine_levels = adaptive_fine_levels_;
      const PipelineOutput out = RunPipeline(model_, batch, init, po);
      result.cam1_from_cam0 =
          tg::TensorToPoses(out.lm.cam1_from_cam0.to(torch::kFloat64))[0];
      if (!out.lm.summaries.empty()) result.summary = out.lm.summaries[0];
      if (mono) {
        result.depth0 = StoredDepth(out.depth_final, pair);
        result.initial_depth0 = StoredDepth(out.depth_init, pair);
      } else {
        result.depth0 = pair.v0.depth;
      }
    } catch (const std::exception& e) {
      result.cam1_from_cam0 = cam1_from_cam0_init;
      result.summary.termination = TerminationType::kFailure;
      result.summary.message = std::string(name_) + ": " + e.what();
    }
    return finish(result);
  }

 private:
  std::string name_;
  MethodOptions options_;
  RegNetModel model_{nullptr};
  ModelInfo info_;
  bool learned_jacobian_ = false;
  double lambda_ = 1e-2;
  bool adaptive_fine_levels_ = false;
};

}  // namespace

std::unique_ptr<RegistrationMethod> CreateLearnedMethod(
    const std::string& name, const MethodOptions& options) {
  REGNET_CHECK(IsLearnedMethodName(name))
      << "not a learned method: '" << name << "'";
  return std::make_unique<LearnedMethod>(name, options);
}

}  // namespace regnet
