#include "core/nn/trainer.h"

#include <torch/optim/adam.h>
#include <torch/serialize.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <numeric>
#include <random>
#include <sstream>

#include "core/geometry/pose_distortion.h"
#include "core/nn/distributed_torch.h"
#include "core/nn/regnet_model_torch.h"
#include "core/nn/torch_geometry.h"
#include "core/nn/weight_average.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "core/util/malloc_tuning.h"
#include "core/util/progress_bar.h"

namespace regnet {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

uint64_t Mix(uint64_t x) {  // SplitMix64
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Fisher-Yates with the platform-independent uniform of pose_distortion.h.
std::vector<size_t> Permutation(size_t n, uint64_t seed) {
  std::vector<size_t> p(n);
  std::iota(p.begin(), p.end(), 0);
  std::mt19937_64 rng(seed);
  for (size_t i = n; i > 1; --i) {
    const size_t j = std::min(i - 1, static_cast<size_t>(UniformUnit(rng) * i));
    std::swap(p[i - 1], p[j]);
  }
  return p;
}

// Per-pair Eq. 8 on the level-3 grid: squared error in % of the width
// (clamped), and the plain mean error in % (for reports, no gradient).
struct ReprojectionTerms {
  torch::Tensor squared;  // [B]
  torch::Tensor percent;  // [B] detached
};

ReprojectionTerms ReprojectionLoss(
    const torch::Tensor& pose, const torch::Tensor& depth,
    const torch::Tensor& pose_gt, const torch::Tensor& depth_gt,
    const torch::Tensor& K0, const torch::Tensor& K1, double max_percent) {
  const int64_t h = depth.size(2), w = depth.size(3);
  const auto opts = depth.options();
  const torch::Tensor grid = tg::PixelGrid(h, w, opts);  // [h,w,2]
  const torch::Tensor pix =
      torch::cat({grid, torch::ones({h, w, 1}, opts)}, -1);
  const torch::Tensor rays =
      torch::einsum("bij,hwj->bhwi", {torch::inverse(K0), pix});  // [B,h,w,3]
  auto project = [&](const torch::Tensor& p, torch::Tensor* z) {
    const torch::Tensor q = torch::einsum("bij,bhwj->bhwi", {K1, p});
    *z = q.select(-1, 2);
    return q.slice(-1, 0, 2) / z->clamp_min(1e-6).unsqueeze(-1);
  };
  const torch::Tensor d = depth.squeeze(1).unsqueeze(-1);
  const torch::Tensor dg = depth_gt.squeeze(1).unsqueeze(-1);
  torch::Tensor z, zg;
  const torch::Tensor uv = project(tg::TransformPoints(pose, rays * d), &z);
  const torch::Tensor uvg =
      project(tg::TransformPoints(pose_gt, rays * dg), &zg);
  const double scale = 100.0 / w;
  const double max2 = max_percent * max_percent;
  torch::Tensor e2 = (uv - uvg).square().sum(-1) * (scale * scale);  // [B,h,w]
  const torch::Tensor front = z > 1e-3;
  // Quadratic up to e_max, linear beyond (keeps a gradient for far-off poses);
  // points behind v1 cost e_max^2 (no gradient: their projection is undefined).
  const torch::Tensor far = 2 * max_percent * e2.clamp_min(max2).sqrt() - max2;
  e2 = torch::where(e2 <= max2, e2, far);
  e2 = torch::where(front, e2, torch::full_like(e2, max2));
  const torch::Tensor valid =
      ((depth_gt.squeeze(1) > 0) & (depth.squeeze(1) > 0) & (zg > 1e-6))
          .to(e2.dtype());
  const torch::Tensor count = valid.sum({1, 2}).clamp_min(1.0);
  ReprojectionTerms t;
  t.squared = (e2 * valid).sum({1, 2}) / count;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor e = torch::where(front, e2.detach().sqrt(),
                                         torch::full_like(e2, max_percent));
    t.percent = (e * valid).sum({1, 2}) / count;
  }
  return t;
}

// BerHu (reverse Huber) of D against D* over D*'s valid pixels, per pair [B];
// the threshold c = 0.2 max |D - D*| per pair (Laina et al.).
torch::Tensor BerHu(const torch::Tensor& depth, const torch::Tensor& depth_gt) {
  const torch::Tensor valid = (depth_gt > 0).to(depth.dtype());
  const torch::Tensor diff = (depth - depth_gt).abs() * valid;
  const torch::Tensor c =
      (0.2 * std::get<0>(diff.flatten(1).max(1))).detach().clamp_min(1e-6);
  const torch::Tensor cc = c.view({-1, 1, 1, 1});
  const torch::Tensor l2 = (diff.square() + cc.square()) / (2 * cc);
  const torch::Tensor berhu = torch::where(diff <= cc, diff, l2) * valid;
  return berhu.sum({1, 2, 3}) / valid.sum({1, 2, 3}).clamp_min(1.0);
}

int StageOf(const TrainOptions& o, int64_t step, int64_t* step_in_stage) {
  int64_t begin = 0;
  for (int s = 0; s < 4; ++s) {
    if (step < begin + o.stage_steps[s]) {
      *step_in_stage = step - begin;
      return s;
    }
    begin += o.stage_steps[s];
  }
  *step_in_stage = 0;
  return 3;
}

struct StepResult {
  torch::Tensor loss;             // scalar, as optimised
  torch::Tensor final_percent;    // [B] mean reprojection error % after the LM
  torch::Tensor initial_percent;  // [B] before
};

class TrainerImpl {
 public:
  // `group`: the data-parallel group (null for one rank).
  TrainerImpl(const PairSource& data, const TrainOptions& options,
              DataParallelGroup* group)
      : data_(data),
        options_(options),
        group_(group),
        device_(options.device),
        config_(NetworkConfig::Preset(options.config)) {
    config_.jacobian_mode = options.jacobian_mode;
    torch::manual_seed(options.seed);
    model_ = RegNetModel(config_);
    model_->to(device_);
    optimizer_ = std::make_unique<torch::optim::Adam>(
        model_->parameters(), torch::optim::AdamOptions(options.learning_rate));
    if (options.weight_average_decay > 0) {
      average_ = std::make_unique<WeightAverage>(model_->parameters(),
                                                 options.weight_average_decay);
    }
    // The split: a seeded permutation; the first n_val pairs are held out.
    const size_t n = data.NumPairs();
    size_t n_val = static_cast<size_t>(std::floor(options.val_fraction * n));
    n_val = std::min<size_t>(n_val, options.max_val_pairs);
    if (options.val_fraction > 0 && n_val == 0 && n >= 2) n_val = 1;
    REGNET_CHECK(n > n_val) << "training needs pairs: " << n << " pairs, "
                            << n_val << " held out for validation";
    const std::vector<size_t> perm = Permutation(n, Mix(options.seed ^ 0x5eed));
    val_.assign(perm.begin(), perm.begin() + n_val);
    train_.assign(perm.begin() + n_val, perm.end());
  }

  RegNetModel& model() { return model_; }
  torch::optim::Adam& optimizer() { return *optimizer_; }
  // The weight average (TrainOptions::weight_average_decay); null when off.
  WeightAverage* average() { return average_.get(); }
  const std::vector<size_t>& train_indices() const { return train_; }
  const std::vector<size_t>& val_indices() const { return val_; }

  // Training pair j of step `step` on this rank (epoch-wise seeded shuffles):
  // slot rank * batch_size + j of the step's world_size * batch_size pairs,
  // the pairs one rank with world_size times the batch would train.
  size_t TrainPair(int64_t step, int j) {
    const DistributedOptions& d = options_.distributed;
    const int64_t k = (step * d.world_size + d.rank) * options_.batch_size + j;
    const int64_t epoch = k / static_cast<int64_t>(train_.size());
    if (epoch != perm_epoch_) {
      perm_ = Permutation(train_.size(),
                          Mix(options_.seed + 1000003ull * (epoch + 1)));
      perm_epoch_ = epoch;
    }
    return train_[perm_[k % train_.size()]];
  }

  RegistrationOptions SolverOptions(bool train, bool depth_stage) const {
    RegistrationOptions ro;
    ro.iterations_per_level = options_.lm_iterations;
    ro.initial_lambda = options_.lm_lambda;
    ro.adaptive_lambda = false;
    ro.differentiable = train;
    ro.refine_depth_weights = depth_stage;
    ro.min_valid_pixels = 6;
    ro.record_iterations = false;
    return ro;
  }

  // Whether stage 3 has its own RGB-D pass for the features and the JPN.
  bool SplitDepthStage(int stage) const {
    return stage == 3 && !options_.depth_stage_trains_features;
  }

  // Runs the levels 0..stage on pairs, monocular (depth from the depth
  // network, the cost of Eq. 9) or RGB-D, and returns the loss terms.
  StepResult Forward(const std::vector<ImagePair>& pairs, int stage, bool mono,
                     bool bootstrap, bool train, int64_t trial) {
    std::vector<const ImagePair*> ptrs;
    for (const auto& p : pairs) ptrs.push_back(&p);
    const PairBatch batch =
        MakePairBatch(ptrs, config_.input_width, config_.input_height, device_);
    std::vector<Rigid3d> init;
    DistortionOptions dist;
    dist.max_rotation_deg = options_.max_rotation_deg;
    dist.max_translation_ratio = options_.max_translation_ratio;
    dist.seed = options_.seed;
    for (const auto& p : pairs) {
      REGNET_CHECK(!p.v0.depth.empty())
          << "pair '" << p.name << "': training needs v0's ground-truth depth";
      init.push_back(DistortedPose(p.cam1_from_cam0(),
                                   MeanValidDepth(p.v0.depth), dist, p.name,
                                   static_cast<int>(trial)));
    }
    const torch::Tensor init_t =
        tg::PosesToTensor(init, batch.pose_gt.options());
    const bool depth_stage = mono;
    PipelineOptions po;
    po.num_levels = stage + 1;
    po.mono = depth_stage;
    po.learned_jacobian = config_.has_jpn();
    po.solver = SolverOptions(train, depth_stage);
    po.adaptive_fine_levels = options_.adaptive_fine_levels;
    po.detach_between_levels = options_.detach_between_levels && train;
    const PipelineOutput out = RunPipeline(model_, batch, init_t, po);
    const int h3 = config_.LevelHeight(3), w3 = config_.LevelWidth(3);
    const double sx = double(w3) / config_.input_width;
    const double sy = double(h3) / config_.input_height;
    const torch::Tensor K0 = tg::ScaleIntrinsics(batch.K0, sx, sy);
    const torch::Tensor K1 = tg::ScaleIntrinsics(batch.K1, sx, sy);
    const torch::Tensor dgt = ResizeMap(batch.depth0, h3, w3, true);
    const double emax = options_.max_pixel_error_percent;
    auto transform = [&](const torch::Tensor& l) {
      return bootstrap ? torch::log1p(l) : l;
    };
    StepResult r;
    const int num = static_cast<int>(out.lm.level_poses.size());
    torch::Tensor loss;
    torch::Tensor earlier;
    for (int l = 0; l < num; ++l) {
      const bool last = l == num - 1;
      const torch::Tensor& d =
          depth_stage ? (last ? out.depth_final : out.depth_init) : dgt;
      ReprojectionTerms t = ReprojectionLoss(out.lm.level_poses[l], d,
                                             batch.pose_gt, dgt, K0, K1, emax);
      if (last) {
        loss = transform(t.squared);
        r.final_percent = t.percent;
      } else {
        earlier = earlier.defined() ? earlier + transform(t.squared)
                                    : transform(t.squared);
      }
    }
    if (earlier.defined()) loss = loss + 0.5 * earlier / (num - 1);
    if (depth_stage) {
      // Eq. 9: C = lambda L + BerHu(D1, D*) + BerHu(D0, D*).
      loss = options_.depth_stage_lambda * loss + BerHu(out.depth_final, dgt) +
             BerHu(out.depth_init, dgt);
    }
    r.loss = loss.mean();
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor d0 = depth_stage ? out.depth_init : dgt;
      r.initial_percent =
          ReprojectionLoss(init_t, d0, batch.pose_gt, dgt, K0, K1, emax)
              .percent;
    }
    return r;
  }

  ValidationRecord Validate(int64_t step, int stage) {
    ValidationRecord rec;
    rec.step = step;
    rec.stage = stage;
    if (val_.empty()) return rec;
    torch::NoGradGuard no_grad;
    ScopedAveragedWeights averaged(average_.get());
    model_->eval();
    // Each rank validates every world_size-th pair; the sums are added up
    // over the ranks.
    const DistributedOptions& d = options_.distributed;
    std::vector<size_t> mine;
    for (size_t i = d.rank; i < val_.size(); i += d.world_size)
      mine.push_back(val_[i]);
    double init_sum = 0, final_sum = 0, success = 0;
    for (size_t i = 0; i < mine.size(); i += options_.batch_size) {
      std::vector<ImagePair> pairs;
      for (size_t j = i; j < std::min(mine.size(), i + options_.batch_size);
           ++j) {
        pairs.push_back(data_.Read(mine[j]));
      }
      // Fixed distortions (trial -1) so that validations compare.
      const StepResult r =
          Forward(pairs, stage, stage == 3 && !SplitDepthStage(stage), false,
                  false, -1);
      const auto fin = r.final_percent.to(torch::kCPU).to(torch::kFloat64);
      const auto ini = r.initial_percent.to(torch::kCPU).to(torch::kFloat64);
      for (int64_t k = 0; k < fin.size(0); ++k) {
        const double f = fin[k].item<double>();
        init_sum += ini[k].item<double>();
        final_sum += f;
        success += f < 5.0 ? 1 : 0;
      }
    }
    model_->train();
    if (group_) {
      torch::Tensor sums =
          torch::tensor({init_sum, final_sum, success}, torch::kFloat64);
      group_->AllReduceSum(&sums);
      init_sum = sums[0].item<double>();
      final_sum = sums[1].item<double>();
      success = sums[2].item<double>();
    }
    rec.num_pairs = static_cast<int>(val_.size());
    rec.initial_error_percent = init_sum / val_.size();
    rec.final_error_percent = final_sum / val_.size();
    rec.success_ratio = success / val_.size();
    return rec;
  }

 private:
  const PairSource& data_;
  TrainOptions options_;
  DataParallelGroup* group_;
  torch::Device device_;
  NetworkConfig config_;
  RegNetModel model_{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer_;
  std::unique_ptr<WeightAverage> average_;
  std::vector<size_t> train_, val_;
  std::vector<size_t> perm_;
  int64_t perm_epoch_ = -1;
};

// `init_hash`: the hash of the --init model (read once at the start).
std::string Metadata(const TrainOptions& o, const std::string& init_hash,
                     int64_t step, double wall, const ValidationRecord* val) {
  std::ostringstream s;
  s << std::setprecision(10);
  s << "trainer=regnet train\n"
    << "config=" << o.config << "\n"
    << "jacobian=" << JacobianModeName(o.jacobian_mode) << "\n"
    << "data=" << o.data_description << "\n";
  if (!o.init_path.empty()) {
    s << "init=" << o.init_path << " (" << init_hash << ")\n";
  }
  s << "seed=" << o.seed << "\n"
    << "step=" << step << "\n"
    << "stage_steps=" << o.stage_steps[0] << "," << o.stage_steps[1] << ","
    << o.stage_steps[2] << "," << o.stage_steps[3] << "\n"
    << "batch_size=" << o.batch_size << "\n";
  if (o.distributed.IsDistributed())
    s << "world_size=" << o.distributed.world_size << "\n";
  s << "learning_rate=" << o.learning_rate << "\n"
    << "lm_iterations=" << o.lm_iterations << "\n"
    << "lm_lambda=" << o.lm_lambda << "\n"
    << "lm_adaptive_fine_levels=" << (o.adaptive_fine_levels ? 1 : 0) << "\n"
    << "detach_between_levels=" << (o.detach_between_levels ? 1 : 0) << "\n"
    << "max_pixel_error_percent=" << o.max_pixel_error_percent << "\n"
    << "depth_stage_trains_features=" << (o.depth_stage_trains_features ? 1 : 0)
    << "\n";
  if (o.weight_average_decay > 0)
    s << "weight_average_decay=" << o.weight_average_decay << "\n";
  s << "distortion=" << o.max_rotation_deg << "deg," << o.max_translation_ratio
    << "\n"
    << "wall_seconds=" << wall << "\n";
  if (val) {
    s << "val_pairs=" << val->num_pairs << "\n"
      << "val_error_percent=" << val->final_error_percent << "\n"
      << "val_success_ratio=" << val->success_ratio << "\n";
  }
  return s.str();
}

// Where a resumed run continues: the checkpoint's step and the wall time
// spent up to it.
struct ResumePoint {
  int64_t step = 0;
  double wall_seconds = 0.0;
};

// Loads the weights of the model file `path` into the trainer's model; it must
// have been trained with the run's config and Jacobian mode.
ModelInfo LoadWeights(const std::string& path, const TrainOptions& options,
                      TrainerImpl* trainer) {
  ModelInfo info;
  RegNetModel loaded = LoadModel(path, torch::Device(options.device), &info);
  REGNET_CHECK(info.config.jacobian_mode == options.jacobian_mode &&
               info.config.name == options.config)
      << path << ": model was trained with config '" << info.config.name
      << "', jacobian " << JacobianModeName(info.config.jacobian_mode)
      << "; this run asks for '" << options.config << "', "
      << JacobianModeName(options.jacobian_mode);
  torch::NoGradGuard no_grad;
  auto dst = trainer->model()->named_parameters(true);
  for (auto& item : loaded->named_parameters(true))
    dst[item.key()].copy_(item.value());
  return info;
}

// Loads options.resume_path's weights and optimiser state into the trainer.
ResumePoint Resume(const TrainOptions& options, TrainerImpl* trainer) {
  const ModelInfo info = LoadWeights(options.resume_path, options, trainer);
  CheckRegularFile(options.resume_path + ".adam");
  torch::load(trainer->optimizer(), options.resume_path + ".adam");
  ResumePoint resume;
  resume.step = std::stoll(info.MetadataValue("step"));
  const std::string wall = info.MetadataValue("wall_seconds");
  if (!wall.empty()) resume.wall_seconds = std::stod(wall);
  if (!options.quiet) {
    std::fprintf(stderr, "resuming %s at step %lld\n", info.Brief().c_str(),
                 static_cast<long long>(resume.step));
  }
  return resume;
}

// What one training step reports.
struct StepStats {
  int stage = 0;
  bool bootstrap = false;
  double loss = 0.0;
  // Mean reprojection error of the batch before and after the LM, %.
  double initial_percent = 0.0;
  double final_percent = 0.0;
};

// The CSV log of the curves (TrainOptions::log_path; none when empty),
// appended to when a run resumes.
class TrainLog {
 public:
  TrainLog(const TrainOptions& options, int64_t start_step) {
    if (options.log_path.empty()) return;
    const bool append = start_step > 0;
    log_ = std::make_unique<std::ofstream>(
        options.log_path, append ? std::ios::app : std::ios::trunc);
    REGNET_CHECK(log_->good())
        << "cannot write the training log " << options.log_path;
    if (!append) {
      *log_ << "step,stage,pairs,loss,bootstrap,train_initial_error_pct,"
               "train_final_error_pct,val_initial_error_pct,"
               "val_final_error_pct,val_success_ratio,pairs_per_s,elapsed_s\n";
    }
  }

  // One line: the step's numbers, the validation when there was one, the
  // throughput over `elapsed` seconds and the wall time including the resumed
  // part.
  void Write(int64_t step, int step_pairs, const StepStats& s,
             const ValidationRecord* v, int64_t pairs, double elapsed,
             double resumed_wall) {
    if (!log_) return;
    *log_ << step << "," << s.stage << "," << (step + 1) * step_pairs << ","
          << s.loss << "," << (s.bootstrap ? 1 : 0) << "," << s.initial_percent
          << "," << s.final_percent << ",";
    if (v) {
      *log_ << v->initial_error_percent << "," << v->final_error_percent << ","
            << v->success_ratio;
    } else {
      *log_ << ",,";
    }
    *log_ << "," << (pairs / std::max(elapsed, 1e-9)) << ","
          << elapsed + resumed_wall << "\n";
    log_->flush();
  }

 private:
  std::unique_ptr<std::ofstream> log_;
};

// Averages the gradients of `params` and the step's numbers over the ranks in
// one all-reduce, as if one rank had trained all their pairs: a parameter
// ends with a gradient when it had one on any rank (so Adam updates the same
// parameters everywhere). Returns whether any rank had a graph, and adds the
// all-reduce's time to *seconds.
bool AverageOverRanks(DataParallelGroup* group,
                      const std::vector<torch::Tensor>& params, bool has_graph,
                      StepStats* stats, double* seconds) {
  torch::NoGradGuard no_grad;
  const size_t n = params.size();
  std::vector<torch::Tensor> parts;
  // Tail: has-gradient flag per parameter, has-graph, loss, errors.
  std::vector<float> tail(n + 4);
  for (size_t i = 0; i < n; ++i) {
    const torch::Tensor& g = params[i].grad();
    tail[i] = g.defined() ? 1.0f : 0.0f;
    parts.push_back(
        g.defined() ? g.flatten()
                    : torch::zeros({params[i].numel()}, params[i].options()));
  }
  tail[n] = has_graph ? 1.0f : 0.0f;
  tail[n + 1] = static_cast<float>(stats->loss);
  tail[n + 2] = static_cast<float>(stats->initial_percent);
  tail[n + 3] = static_cast<float>(stats->final_percent);
  const auto opts = params.front().options();
  parts.push_back(torch::tensor(tail).to(opts.device(), opts.dtype()));
  torch::Tensor flat = torch::cat(parts);
  const Clock::time_point t0 = Clock::now();
  group->AllReduceSum(&flat);
  *seconds += Seconds(t0, Clock::now());
  const double w = group->world_size();
  const torch::Tensor sums =
      flat.slice(0, flat.numel() - (n + 4)).to(torch::kCPU, torch::kFloat64);
  const double* sum = sums.data_ptr<double>();
  int64_t offset = 0;
  for (size_t i = 0; i < n; ++i) {
    const torch::Tensor& p = params[i];
    if (sum[i] > 0) {
      const torch::Tensor g =
          flat.slice(0, offset, offset + p.numel()).view_as(p) / w;
      if (p.grad().defined()) {
        p.mutable_grad().copy_(g);
      } else {
        p.mutable_grad() = g.clone();
      }
    }
    offset += p.numel();
  }
  stats->loss = sum[n + 1] / w;
  stats->initial_percent = sum[n + 2] / w;
  stats->final_percent = sum[n + 3] / w;
  return sum[n] > 0;
}

// Forgets the gradients the monocular pass of a split stage 3 left on the
// features and the JPN (undefined, not zero, so that Adam leaves them alone
// unless the RGB-D pass gives them new ones).
void DropFeatureGradients(RegNetModel& model) {
  std::vector<torch::Tensor> params = model->fln()->parameters();
  if (model->jpn()) {
    for (const torch::Tensor& p : model->jpn()->parameters())
      params.push_back(p);
  }
  for (torch::Tensor& p : params) p.mutable_grad() = torch::Tensor();
}

// One batch of `stage`: reads the step's pairs, runs the pipeline (stage 3:
// monocular; split, then also RGB-D for the features), averages the gradients
// over the ranks (a group is given), takes one Adam step and checks the loss.
// The stats' errors are those of the pass that trains the features.
StepStats TrainStep(const PairSource& data, const TrainOptions& options,
                    int64_t step, int stage, bool bootstrap,
                    TrainerImpl* trainer, DataParallelGroup* group,
                    double* all_reduce_seconds) {
  std::vector<ImagePair> pairs;
  for (int j = 0; j < options.batch_size; ++j) {
    pairs.push_back(data.Read(trainer->TrainPair(step, j)));
  }
  const int64_t trial = options.vary_distortion ? step : 0;
  StepResult r =
      trainer->Forward(pairs, stage, stage == 3, bootstrap, true, trial);
  trainer->optimizer().zero_grad();
  // No graph when every pair of the batch stopped before its first step (too
  // few valid pixels): nothing to learn from this batch.
  bool learn = r.loss.requires_grad();
  if (learn) r.loss.backward();
  double loss = r.loss.item<double>();
  if (trainer->SplitDepthStage(stage)) {
    DropFeatureGradients(trainer->model());
    r = trainer->Forward(pairs, stage, false, bootstrap, true, trial);
    if (r.loss.requires_grad()) {
      r.loss.backward();
      learn = true;
    }
    loss += r.loss.item<double>();
  }
  StepStats stats;
  stats.stage = stage;
  stats.bootstrap = bootstrap;
  stats.loss = loss;
  stats.initial_percent = r.initial_percent.mean().item<double>();
  stats.final_percent = r.final_percent.mean().item<double>();
  if (group) {
    learn = AverageOverRanks(group, trainer->model()->parameters(), learn,
                             &stats, all_reduce_seconds);
  }
  if (learn) trainer->optimizer().step();
  if (trainer->average()) trainer->average()->Update();
  REGNET_CHECK(std::isfinite(stats.loss))
      << "training diverged at step " << step << " (stage " << stage
      << "): loss " << stats.loss;
  return stats;
}

void PrintValidation(const ValidationRecord& v) {
  std::fprintf(stderr,
               "\nvalidation step %lld stage %d: %d pairs, reprojection error "
               "%.2f%% -> %.2f%%, success (<5%%) %.1f%%\n",
               static_cast<long long>(v.step), v.stage, v.num_pairs,
               v.initial_error_percent, v.final_error_percent,
               100 * v.success_ratio);
}

// The progress bar's message after a step.
std::string ProgressMessage(const StepStats& s, double pairs_per_second) {
  std::ostringstream msg;
  msg << std::fixed << std::setprecision(3) << "stage " << s.stage << " loss "
      << s.loss << (s.bootstrap ? " (log)" : "") << " err "
      << std::setprecision(2) << s.initial_percent << "->" << s.final_percent
      << "% " << std::setprecision(1) << pairs_per_second << " pairs/s";
  return msg.str();
}

// The mean loss of the first and of the last 10 % of every stage that ran.
void SummariseStageLosses(const std::vector<std::vector<double>>& stage_losses,
                          TrainSummary* summary) {
  for (const auto& l : stage_losses) {
    if (l.empty()) continue;
    const size_t k = std::max<size_t>(1, l.size() / 10);
    summary->stage_first_loss.push_back(
        std::accumulate(l.begin(), l.begin() + k, 0.0) / k);
    summary->stage_last_loss.push_back(
        std::accumulate(l.end() - k, l.end(), 0.0) / k);
  }
}

// The steps of one Train call: the schedule, validation, checkpoints, the log
// and the progress bar around TrainStep.
class TrainingRun {
 public:
  // `group`: the data-parallel group (null for one rank).
  TrainingRun(const PairSource& data, const TrainOptions& options,
              const std::string& out_path, DataParallelGroup* group)
      : data_(data),
        options_(options),
        group_(group),
        writes_files_(options.distributed.rank == 0),
        trainer_(data, options, group),
        checkpoint_path_(options.checkpoint_path.empty()
                             ? out_path + ".ckpt"
                             : options.checkpoint_path) {
    if (!options.resume_path.empty()) resume_ = Resume(options, &trainer_);
    if (!options.init_path.empty()) {
      const ModelInfo init = LoadWeights(options.init_path, options, &trainer_);
      init_hash_ = init.hash;
      if (!options.quiet) {
        std::fprintf(stderr, "starting from %s\n", init.Brief().c_str());
      }
    }
    // Every rank starts from rank 0's weights (the seeded initialisation or
    // the checkpoint), whatever its LibTorch's random numbers.
    if (group_) {
      std::vector<torch::Tensor> params = trainer_.model()->parameters();
      group_->BroadcastFromRankZero(&params);
    }
    if (WeightAverage* average = trainer_.average()) StartAverage(average);
  }

  TrainSummary Run(const std::string& out_path) {
    TrainOptions log_options = options_;
    if (!writes_files_) log_options.log_path.clear();
    TrainLog log(log_options, resume_.step);
    const int step_pairs =
        options_.batch_size * options_.distributed.world_size;
    const int64_t total = options_.TotalSteps();
    ProgressBar bar("train", total - resume_.step, options_.quiet);
    t0_ = Clock::now();
    std::vector<std::vector<double>> stage_losses(4);
    for (int64_t step = resume_.step; step < total; ++step) {
      int64_t in_stage = 0;
      const int stage = StageOf(options_, step, &in_stage);
      const bool bootstrap =
          in_stage < static_cast<int64_t>(options_.bootstrap_fraction *
                                          options_.stage_steps[stage]);
      const StepStats stats =
          TrainStep(data_, options_, step, stage, bootstrap, &trainer_, group_,
                    &summary_.all_reduce_seconds);
      summary_.losses.push_back(stats.loss);
      stage_losses[stage].push_back(stats.loss);
      summary_.steps++;
      summary_.pairs += step_pairs;

      const bool stage_end = in_stage == options_.stage_steps[stage] - 1;
      const bool last = step == total - 1;
      const ValidationRecord* v = nullptr;
      if ((options_.val_every > 0 && (step + 1) % options_.val_every == 0) ||
          stage_end || last) {
        v = Validate(step, stage);
      }
      log.Write(step, step_pairs, stats, v, summary_.pairs, Elapsed(),
                resume_.wall_seconds);
      if (writes_files_ && options_.checkpoint_every > 0 &&
          (step + 1) % options_.checkpoint_every == 0 && !last) {
        SaveCheckpoint(step + 1);
      }
      bar.SetMessage(
          ProgressMessage(stats, summary_.pairs / std::max(Elapsed(), 1e-9)));
      bar.Increment();
    }
    bar.Finish();
    summary_.wall_seconds = Elapsed();
    summary_.pairs_per_second =
        summary_.pairs / std::max(summary_.wall_seconds, 1e-9);
    SummariseStageLosses(stage_losses, &summary_);
    if (writes_files_) {
      // The last weights stay resumable; the model file holds the average.
      if (trainer_.average() && options_.checkpoint_every > 0)
        SaveCheckpoint(total);
      ScopedAveragedWeights averaged(trainer_.average());
      const ModelInfo info =
          SaveModel(trainer_.model(), out_path,
                    Metadata(options_, init_hash_, total,
                             resume_.wall_seconds + summary_.wall_seconds,
                             LastValidation()));
      summary_.model_path = out_path;
      summary_.model_hash = info.hash;
    }
    // No rank reports success before the model is on disk.
    if (group_) group_->Barrier();
    return summary_;
  }

 private:
  double Elapsed() const { return Seconds(t0_, Clock::now()); }

  // The latest validation with pairs (null when there is none).
  const ValidationRecord* LastValidation() const {
    return have_val_ ? &last_val_ : nullptr;
  }

  // The average starts from the weights the run starts from; a resumed run
  // continues the checkpoint's average.
  void StartAverage(WeightAverage* average) {
    if (options_.resume_path.empty()) {
      average->Reset(resume_.step);
      return;
    }
    const std::string path = options_.resume_path + ".average";
    REGNET_CHECK(IsFile(path))
        << options_.resume_path << ": no weight average beside the checkpoint "
        << "(" << path << "); it was written by a run without weight "
        << "averaging";
    average->Load(path, resume_.step);
  }

  // Validates after step `step` and records it; returns the record.
  const ValidationRecord* Validate(int64_t step, int stage) {
    last_val_ = trainer_.Validate(step + 1, stage);
    summary_.validations.push_back(last_val_);
    have_val_ = !trainer_.val_indices().empty();
    if (!options_.quiet && have_val_) PrintValidation(last_val_);
    return &summary_.validations.back();
  }

  // The model and the optimiser state after `steps` steps. Both files are
  // replaced atomically, the optimiser state first: a run that dies meanwhile
  // leaves the previous checkpoint readable.
  void SaveCheckpoint(int64_t steps) {
    std::ostringstream adam;
    torch::save(trainer_.optimizer(), adam);
    WriteFileAtomic(checkpoint_path_ + ".adam", adam.str());
    if (trainer_.average())
      trainer_.average()->Save(checkpoint_path_ + ".average");
    SaveModel(trainer_.model(), checkpoint_path_,
              Metadata(options_, init_hash_, steps,
                       resume_.wall_seconds + Elapsed(), LastValidation()));
  }

  const PairSource& data_;
  const TrainOptions& options_;
  DataParallelGroup* group_;
  const bool writes_files_;
  TrainerImpl trainer_;
  const std::string checkpoint_path_;
  ResumePoint resume_;
  // The --init model's hash for the metadata of every file written.
  std::string init_hash_;
  Clock::time_point t0_;
  TrainSummary summary_;
  ValidationRecord last_val_;
  bool have_val_ = false;
};

}  // namespace

TrainSummary Train(const PairSource& data, const TrainOptions& options,
                   const std::string& out_path) {
  options.Check();
  REGNET_CHECK(!out_path.empty()) << "training needs an output model path";
  at::set_num_threads(options.num_threads);
  TuneMalloc();
  TrainOptions o = options;
  std::unique_ptr<DataParallelGroup> group;
  if (o.distributed.IsDistributed()) {
    // One GPU per rank of a machine.
    const torch::Device device(o.device);
    if (device.is_cuda() && !device.has_index())
      o.device = "cuda:" + std::to_string(o.distributed.local_rank);
    if (o.distributed.rank != 0) o.quiet = true;
    group = std::make_unique<DataParallelGroup>(o.distributed,
                                                torch::Device(o.device));
  }
  TrainingRun run(data, o, out_path, group.get());
  return run.Run(out_path);
}

}  // namespace regnet
