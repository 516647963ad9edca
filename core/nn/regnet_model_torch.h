#pragma once

// The whole RegNet model as one LibTorch module (FLN + optional JPN +
// depth-basis network), its file I/O, and the conversion of image pairs into
// network inputs. Internal LibTorch header of core (trainer, learned methods,
// tests).

#include <torch/nn.h>

#include <string>
#include <vector>

#include "core/geometry/image_pair.h"
#include "core/nn/depth_network.h"
#include "core/nn/feature_network.h"
#include "core/nn/jacobian_network.h"
#include "core/nn/network_config.h"
#include "core/nn/regnet_model.h"
#include "core/nn/torch_lm_solver.h"

namespace regnet {

class RegNetModelImpl : public torch::nn::Module {
 public:
  // Fresh networks with LibTorch's default initialisation (seed it with
  // torch::manual_seed first for reproducible weights).
  explicit RegNetModelImpl(const NetworkConfig& config);

  const NetworkConfig& config() const { return config_; }
  FeatureNetwork& fln() { return fln_; }
  // Null when config().has_jpn() is false.
  JacobianNetwork& jpn() { return jpn_; }
  DepthNetwork& depth() { return depth_; }

 private:
  NetworkConfig config_;
  FeatureNetwork fln_{nullptr};
  JacobianNetwork jpn_{nullptr};
  DepthNetwork depth_{nullptr};
};
TORCH_MODULE(RegNetModel);

// Writes the model (see core/regnet_model.h for the format) atomically to
// `path` and returns its info (with the hash of the written bytes). The
// parameters are saved as float32 on the CPU whatever the model's device.
ModelInfo SaveModel(RegNetModel& model, const std::string& path,
                    const std::string& metadata = "");
// Loads a model file onto `device`; `info` (optional) receives its config, hash
// and metadata.
RegNetModel LoadModel(const std::string& path, const torch::Device& device,
                      ModelInfo* info = nullptr);

// A batch of pairs at the network's input size.
struct PairBatch {
  torch::Tensor image0;   // [B,3,H,W] float RGB in [0,1] (v0, the paper's I1)
  torch::Tensor image1;   // [B,3,H,W] (v1, I2)
  torch::Tensor depth0;   // [B,1,H,W] v0's depth, 0 = invalid (zeros if absent)
  torch::Tensor K0;       // [B,3,3] v0 intrinsics at the input size
  torch::Tensor K1;       // [B,3,3] v1 intrinsics at the input size
  torch::Tensor pose_gt;  // [B,4,4] ground truth cam1_from_cam0
  std::vector<double> scale_x;  // input width / stored width of v0, per pair
  std::vector<double> scale_y;
};

// Resizes each pair to width x height (area averaging for integer downscales,
// bilinear otherwise; depth: valid-weighted area averaging or nearest) and
// scales the cameras with PinholeCamera::Scaled. Every tensor has `dtype` and
// lives on `device`. Throws regnet::Error naming the pair for an empty image.
PairBatch MakePairBatch(const std::vector<const ImagePair*>& pairs, int width,
                        int height, const torch::Device& device,
                        torch::Dtype dtype = torch::kFloat32);

// Resizes a [B,C,H,W] map to height x width the same way (depth = true: 0 is
// invalid and excluded from averages).
torch::Tensor ResizeMap(const torch::Tensor& map, int height, int width,
                        bool depth);

// How RunPipeline runs the solver.
struct PipelineOptions {
  // Pyramid levels to run, coarsest first (1..4; training stage s runs s + 1).
  int num_levels = 4;
  // Monocular: depth from the depth-basis network instead of the pair's D0.
  bool mono = false;
  // The JPN's Jacobian at level 0 (the model must have a JPN); false = the
  // numerical Jacobian everywhere (`regnet-nj`, `learned-feature`).
  bool learned_jacobian = true;
  // The solver of every level (iterations, lambda, differentiable, ...).
  RegistrationOptions solver;
  // Levels >= 1 accept a step only when it lowers their feature-metric cost
  // (adaptive lambda), whatever solver.adaptive_lambda says; level 0 keeps
  // solver's mode. Fixed-lambda Gauss-Newton on the numerical Jacobian of
  // half-trained features throws poses far off, and the reprojection loss of
  // those outliers then dominates training (docs/ARCHITECTURE.md).
  bool adaptive_fine_levels = false;
  // Training: stop the gradient of the pose entering each level >= 1, so the
  // loss of a finer level trains that level's features (and the shared
  // encoder) and not, through a long LM chain, the coarser ones (the paper
  // trains each layer "to refine the results" of the previous one).
  bool detach_between_levels = false;
};

// The registration pipeline shared by training and the learned methods (one
// implementation): features of both images (FLN), per-level LmLevels (level l
// at input / 2^(5 - l), intrinsics scaled), depth from the pair (RGB-D) or from
// the depth-basis network (monocular; at the finest level the bases and weights
// go to the solver, which refines w jointly with the pose when
// solver.refine_depth_weights), the JPN's Jacobian at level 0 when
// learned_jacobian, numerical elsewhere, and SolveLm level by level.
struct PipelineOutput {
  LmOutput lm;
  // [B,1,Hf,Wf] the depth the levels started from, on the finest (level-3)
  // grid Hf x Wf (RGB-D: the pair's depth; monocular: ReLU(w0^T B) of the
  // depth network).
  torch::Tensor depth_init;
  // [B,1,Hf,Wf] the depth after the solve (monocular with refinement: ReLU(w1^T
  // B); otherwise depth_init).
  torch::Tensor depth_final;
};
PipelineOutput RunPipeline(RegNetModel& model, const PairBatch& batch,
                           const torch::Tensor& init,
                           const PipelineOptions& options);

}  // namespace regnet
