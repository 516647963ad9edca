#pragma once

// Training RegNet through the differentiable LM (paper Sec. 3.4). Torch-free
// API; the implementation (core/trainer.cc) is LibTorch.
//
// Schedule (the paper's hierarchical training): stage s = 0..3 trains with the
// pyramid levels 0..s (coarsest first) for stage_steps[s] batches:
//   stage 0: level 0 only, with the JPN's Jacobian (or the numerical one for a
//            `learned-feature` model), the LM from the distorted ground truth;
//   stages 1, 2: levels 0..s, numerical Jacobian at levels >= 1;
//   stage 3: levels 0..3 in monocular mode: depth from the depth-basis network,
//            its weights refined jointly with the pose at level 3, and the cost
//            of Eq. 9 (for the depth network only unless
//            depth_stage_trains_features; then an RGB-D pass over levels 0..3
//            trains the features and the JPN, and validates the stage).
// Every batch: features of both images (FLN), LM with fixed lambda and
// lm_iterations per level (the same solver as inference, differentiable), then
// the loss on the poses after the stage's levels.
//
// Loss (Eq. 8), normalised so numbers read as image-width percentages, per
// pair:
//   L = mean over valid v0 pixels x (on the level-3 grid) of
//       rho( 100 |tau(x, T, D) - tau(x, T*, D*)| / W ),
// rho(e) = e^2 for e <= e_max, 2 e_max e - e_max^2 beyond (Huber-like, so
// far-off poses still get a gradient), e_max = max_pixel_error_percent: the
// squared reprojection error in % of the image width; a point behind v1 under T
// counts e_max^2. The stage's loss is L(final level) + 0.5 * mean L(earlier
// levels of the stage). While bootstrapping (the first bootstrap_fraction of
// every stage's steps) each pair contributes log(L + 1), afterwards L. Stage 3:
// C = lambda L + BerHu(D1, D*) + BerHu(D0, D*) (Eq. 9; D0 the network's depth,
// D1 after the joint refinement).

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/image_pair.h"
#include "core/geometry/pose_distortion.h"
#include "core/nn/distributed.h"
#include "core/nn/network_config.h"

namespace regnet {

// Where training pairs come from (tools adapt a PairDataset; tests use memory).
// Read may be called from the training thread only.
class PairSource {
 public:
  virtual ~PairSource() = default;
  virtual size_t NumPairs() const = 0;
  virtual ImagePair Read(size_t index) const = 0;
};

// Pairs held in memory.
class VectorPairSource : public PairSource {
 public:
  explicit VectorPairSource(std::vector<ImagePair> pairs)
      : pairs_(std::move(pairs)) {}
  size_t NumPairs() const override { return pairs_.size(); }
  ImagePair Read(size_t index) const override { return pairs_.at(index); }

 private:
  std::vector<ImagePair> pairs_;
};

// Several sources one after another (--data A.h5,B.h5).
class ConcatPairSource : public PairSource {
 public:
  explicit ConcatPairSource(std::vector<std::unique_ptr<PairSource>> sources);
  size_t NumPairs() const override;
  ImagePair Read(size_t index) const override;

 private:
  std::vector<std::unique_ptr<PairSource>> sources_;
};

struct TrainOptions {
  // Named network configuration (NetworkConfig::Preset).
  std::string config = "cpu";
  // kLearnedPose: RegNet (FLN + JPN); kNumerical: the `learned-feature` model;
  // kLearnedFeatureGradient: the df/du, df/dv ablation.
  JacobianMode jacobian_mode = JacobianMode::kLearnedPose;
  // Batches per stage (see the schedule above); 0 skips a stage.
  std::array<int64_t, 4> stage_steps = {400, 200, 200, 200};
  // Pairs per batch on each rank (a step trains distributed.world_size *
  // batch_size pairs).
  int batch_size = 4;
  // Adam learning rate (paper: 1e-4).
  double learning_rate = 1e-4;
  // LM iterations per level during training and validation.
  int lm_iterations = 5;
  // Fixed LM damping (Marquardt, lambda * diag(J^T J)); stored in the model so
  // the learned methods run the solver exactly as it was trained.
  double lm_lambda = 1e-2;
  // Levels >= 1 take only steps that lower their cost (adaptive lambda, see
  // PipelineOptions); stored in the model for inference.
  bool adaptive_fine_levels = true;
  // Cut the gradient of the pose entering each level >= 1 (PipelineOptions).
  bool detach_between_levels = true;
  // Fraction of every stage trained with log(L + 1) before switching to L.
  double bootstrap_fraction = 0.5;
  // lambda of Eq. 9 (weight of the reprojection loss at stage 3).
  double depth_stage_lambda = 0.1;
  // Stage 3 as the paper writes it: the monocular cost of Eq. 9 updates every
  // network. False: it updates only the depth-basis network, and the features
  // and the JPN learn from an RGB-D pass over levels 0..3 of the same pairs
  // (the levels the RGB-D methods run), so that the depth network's early,
  // poor depth cannot undo what stages 0-2 taught the shared features.
  bool depth_stage_trains_features = false;
  // e_max of the loss: quadratic below, linear above (in % of the width).
  double max_pixel_error_percent = 100.0;
  // Initial-pose distortion bounds (pose_distortion.h); the paper preset by
  // default.
  double max_rotation_deg = DistortionOptions::Paper().max_rotation_deg;
  double max_translation_ratio =
      DistortionOptions::Paper().max_translation_ratio;
  // Draw a new distortion every time a pair is used (false: trial 0 always, for
  // tests on a fixed batch).
  bool vary_distortion = true;
  // Held-out fraction of the pairs (chosen by a seeded permutation), at most
  // max_val_pairs of them; validation every val_every steps (0 = only at the
  // end).
  double val_fraction = 0.05;
  int max_val_pairs = 64;
  int val_every = 200;
  // Keep an exponential moving average of the weights with this decay
  // (core/nn/weight_average.h; 0 = off): validation and the model file then
  // use the average, and the run also writes its last checkpoint (the last
  // weights themselves). 0.99 averages about the last 100 steps.
  double weight_average_decay = 0.0;
  // Checkpoint (model file + ".adam" optimiser state, + ".average" with
  // weight averaging) every checkpoint_every steps to checkpoint_path ("" =
  // output path + ".ckpt"); 0 = never.
  int checkpoint_every = 500;
  std::string checkpoint_path;
  // Continue from a checkpoint written by a run with the same options.
  std::string resume_path;
  // Start from this model's weights (same config and Jacobian mode) with a
  // fresh optimiser and the whole schedule: fine-tuning ("" = the seeded
  // initialisation). Its hash is recorded in the new model's metadata.
  std::string init_path;
  // Seeds the weights, the data order, the split and the distortions.
  uint64_t seed = 0;
  // LibTorch intra-op threads.
  int num_threads = 1;
  // LibTorch device ("cpu", "cuda", ...).
  std::string device = "cpu";
  // CSV log of the curves ("" = none).
  std::string log_path;
  // Free text recorded in the model's metadata (what data it was trained on).
  std::string data_description;
  // No progress bar / messages.
  bool quiet = false;
  // The data-parallel run this process is a rank of (one rank: none). Rank r
  // trains slots r * batch_size ... of every step's world_size * batch_size
  // pairs, the gradients are averaged over the ranks before each Adam step,
  // validation is split over the ranks and rank 0 alone writes checkpoints,
  // the log and the model. A resumed run may have another world size; every
  // rank reads the checkpoint.
  DistributedOptions distributed;

  int64_t TotalSteps() const;
  void Check() const;
};

// One validation pass.
struct ValidationRecord {
  int64_t step = 0;
  int stage = 0;
  int num_pairs = 0;
  // Mean reprojection error (docs/PROTOCOL.md section 3, % of width, on the
  // level-3 grid) before and after the LM, and the success ratio (< 5 %).
  double initial_error_percent = 0.0;
  double final_error_percent = 0.0;
  double success_ratio = 0.0;
};

struct TrainSummary {
  int64_t steps = 0;  // batches run in this call (excluding resumed ones)
  int64_t pairs = 0;  // pairs seen in this call, by all ranks
  double wall_seconds = 0.0;
  double pairs_per_second = 0.0;
  // Time spent in the gradient all-reduce (waiting for the slowest rank
  // included); 0 for one rank.
  double all_reduce_seconds = 0.0;
  // Mean training loss (as optimised) of the first and last 10 % of each stage.
  std::vector<double> stage_first_loss;
  std::vector<double> stage_last_loss;
  // Loss of every step, in order.
  std::vector<double> losses;
  std::vector<ValidationRecord> validations;
  std::string model_path;  // empty on ranks other than 0
  std::string model_hash;
};

// Trains a fresh model (or continues options.resume_path) on `data` and writes
// it to `out_path` (with its configuration, metadata and hash). Throws
// regnet::Error for bad options, too few pairs, unreadable data, or (ranks of
// a distributed run) a rendezvous that did not complete or a rank that died.
TrainSummary Train(const PairSource& data, const TrainOptions& options,
                   const std::string& out_path);

}  // namespace regnet
