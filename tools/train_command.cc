// `regnet train`: trains RegNet's networks (core/trainer.h) on DeMoN-format
// files and / or synthetic pairs made in memory by the synth generator.

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/nn/network_config.h"
#include "core/nn/regnet_model.h"
#include "core/nn/trainer.h"
#include "core/util/check.h"
#include "loaders/io/dataset.h"
#include "loaders/synth/synth_generator.h"
#include "tools/command_util.h"
#include "tools/commands.h"

namespace regnet {
namespace {

class DatasetPairSource : public PairSource {
 public:
  explicit DatasetPairSource(std::unique_ptr<PairDataset> dataset)
      : dataset_(std::move(dataset)) {}
  size_t NumPairs() const override { return dataset_->NumPairs(); }
  ImagePair Read(size_t index) const override {
    return dataset_->ReadPair(index);
  }

 private:
  std::unique_ptr<PairDataset> dataset_;
};

// Synthetic pairs rendered on demand from one or more generator seeds, round
// robin: pair i is pair i / K of seed i % K (K seeds), a function of (seeds, i)
// only. Several seeds mean several texture banks, so a model does not learn
// the 96 textures of one seed.
class SynthPairSource : public PairSource {
 public:
  SynthPairSource(int64_t count, const std::vector<uint64_t>& seeds,
                  const SynthOptions& options)
      : count_(count) {
    for (uint64_t seed : seeds)
      generators_.push_back(std::make_unique<SynthGenerator>(seed, options));
  }
  size_t NumPairs() const override { return static_cast<size_t>(count_); }
  ImagePair Read(size_t index) const override {
    const size_t k = generators_.size();
    return generators_[index % k]->Generate(static_cast<int64_t>(index / k));
  }

 private:
  int64_t count_;
  std::vector<std::unique_ptr<SynthGenerator>> generators_;
};

std::vector<std::string> SplitComma(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

int RunTrain(int argc, char** argv) {
  CLI::App app{
      "Train RegNet's networks (FLN + JPN + depth basis) through the "
      "differentiable "
      "LM, with the paper's hierarchical schedule (level 0 with the JPN, then "
      "levels "
      "1, 2 with the numerical Jacobian, then level 3 with depth).",
      "regnet train"};
  TrainOptions o;
  std::string data, out, jacobian = "learned", stage_steps, device = "cpu";
  int64_t synth = 0, steps = 0;
  std::string synth_seed = "1";
  std::string synth_motion = "demon";
  app.add_option("--config", o.config,
                 "network configuration: paper, cpu, tiny")
      ->capture_default_str();
  app.add_option("--data", data,
                 "training data: DeMoN .h5 files (comma-separated)");
  app.add_option("--synth", synth,
                 "also train on N synthetic pairs rendered in memory at the "
                 "config's input size");
  app.add_option(
         "--synth-seed", synth_seed,
         "seed of the synthetic pairs, or a comma list of seeds (pairs are "
         "split round robin over them)")
      ->capture_default_str();
  app.add_option("--synth-motion", synth_motion,
                 "motion preset of synthetic pairs")
      ->capture_default_str();
  app.add_option(
         "--jacobian", jacobian,
         "learned (RegNet, JPN), numerical (the learned-feature model) or "
         "feature-gradient (JPN predicts df/du, df/dv)")
      ->capture_default_str();
  app.add_option("--out", out, "output model file (.pt)")->required();
  app.add_option("--steps", steps,
                 "total batches, split 40/20/20/20 % over the four stages "
                 "(default: --stage-steps)");
  app.add_option("--stage-steps", stage_steps,
                 "batches per stage S0,S1,S2,S3 (default 400,200,200,200)");
  app.add_option("--batch", o.batch_size, "pairs per batch")
      ->capture_default_str();
  app.add_option("--lr", o.learning_rate, "Adam learning rate")
      ->capture_default_str();
  app.add_option("--lm-iterations", o.lm_iterations, "LM iterations per level")
      ->capture_default_str();
  app.add_option("--lm-lambda", o.lm_lambda, "fixed LM damping")
      ->capture_default_str();
  bool fixed_fine = false, no_detach = false;
  app.add_flag("--fixed-lambda-fine", fixed_fine,
               "levels >= 1 also take every step with the fixed damping "
               "(default: they accept only steps that lower their cost)");
  app.add_flag("--no-detach", no_detach,
               "let the loss of a finer level train the coarser levels "
               "through the pose it starts from");
  app.add_option("--max-error", o.max_pixel_error_percent,
                 "loss: reprojection error (% of width) beyond which it grows "
                 "linearly instead of quadratically")
      ->capture_default_str();
  app.add_option("--bootstrap", o.bootstrap_fraction,
                 "fraction of each stage trained with log(L + 1)")
      ->capture_default_str();
  app.add_option("--val-fraction", o.val_fraction,
                 "held-out fraction of the pairs")
      ->capture_default_str();
  app.add_option("--max-val-pairs", o.max_val_pairs,
                 "at most this many held out")
      ->capture_default_str();
  app.add_option("--val-every", o.val_every,
                 "validate every K batches (0 = at stage ends)")
      ->capture_default_str();
  app.add_option("--checkpoint-every", o.checkpoint_every,
                 "checkpoint every K batches (0 = never)")
      ->capture_default_str();
  app.add_option("--checkpoint", o.checkpoint_path,
                 "checkpoint path (default OUT.ckpt)");
  app.add_option("--resume", o.resume_path, "continue from a checkpoint");
  app.add_option("--seed", o.seed,
                 "seed of weights, data order, split, distortions")
      ->capture_default_str();
  app.add_option("--threads", o.num_threads, "LibTorch threads")
      ->capture_default_str();
  app.add_option("--device", device, "LibTorch device")->capture_default_str();
  app.add_option("--log", o.log_path, "CSV log of the training curves");
  app.add_flag("--quiet", o.quiet, "no progress bar");

  return RunCommand(app, argc, argv, [&]() -> int {
    o.device = device;
    o.adaptive_fine_levels = !fixed_fine;
    o.detach_between_levels = !no_detach;
    o.jacobian_mode = ParseJacobianMode(jacobian);
    const NetworkConfig config = NetworkConfig::Preset(o.config);
    if (steps > 0) {
      REGNET_CHECK(stage_steps.empty())
          << "give --steps or --stage-steps, not both";
      o.stage_steps = {steps * 4 / 10, steps * 2 / 10, steps * 2 / 10, 0};
      o.stage_steps[3] =
          steps - o.stage_steps[0] - o.stage_steps[1] - o.stage_steps[2];
    } else if (!stage_steps.empty()) {
      const std::vector<std::string> parts = SplitComma(stage_steps);
      REGNET_CHECK(parts.size() == 4)
          << "--stage-steps needs four counts S0,S1,S2,S3, got '" << stage_steps
          << "'";
      for (int i = 0; i < 4; ++i) o.stage_steps[i] = std::stoll(parts[i]);
    }
    std::vector<std::unique_ptr<PairSource>> sources;
    std::ostringstream description;
    for (const std::string& path : SplitComma(data)) {
      auto dataset = OpenDataset(path);
      description << (description.tellp() > 0 ? "; " : "") << path << " ("
                  << dataset->NumPairs() << " pairs)";
      sources.push_back(
          std::make_unique<DatasetPairSource>(std::move(dataset)));
    }
    if (synth > 0) {
      SynthOptions so;
      so.width = config.input_width;
      so.height = config.input_height;
      so.motion = SynthMotionPreset::ByName(synth_motion);
      std::vector<uint64_t> seeds;
      for (const std::string& t : SplitComma(synth_seed)) {
        // Digits only: std::stoull would wrap "-1" around to 2^64 - 1.
        const bool digits =
            t.size() <= 19 && std::all_of(t.begin(), t.end(), [](char ch) {
              return ch >= '0' && ch <= '9';
            });
        REGNET_CHECK(digits)
            << "--synth-seed: '" << t << "' is not a non-negative integer";
        seeds.push_back(std::stoull(t));
      }
      REGNET_CHECK(!seeds.empty()) << "--synth-seed needs at least one seed";
      sources.push_back(std::make_unique<SynthPairSource>(synth, seeds, so));
      description << (description.tellp() > 0 ? "; " : "") << "synth " << synth
                  << " pairs seed(s) " << synth_seed << " motion "
                  << synth_motion << " " << so.width << "x" << so.height;
    }
    REGNET_CHECK(!sources.empty())
        << "no training data: give --data and/or --synth";
    o.data_description = description.str();
    ConcatPairSource source(std::move(sources));
    if (!o.quiet) {
      std::fprintf(
          stderr,
          "training %s (%s, jacobian %s) on %s: %lld batches of %d, "
          "seed %llu, %d threads\n",
          out.c_str(), o.config.c_str(), JacobianModeName(o.jacobian_mode),
          o.data_description.c_str(), static_cast<long long>(o.TotalSteps()),
          o.batch_size, static_cast<unsigned long long>(o.seed), o.num_threads);
    }
    const TrainSummary s = Train(source, o, out);
    std::printf("trained %lld batches (%lld pairs) in %.1f s, %.2f pairs/s\n",
                static_cast<long long>(s.steps),
                static_cast<long long>(s.pairs), s.wall_seconds,
                s.pairs_per_second);
    for (size_t i = 0; i < s.stage_first_loss.size(); ++i) {
      std::printf("stage loss %zu: %.4f -> %.4f\n", i, s.stage_first_loss[i],
                  s.stage_last_loss[i]);
    }
    if (!s.validations.empty()) {
      const ValidationRecord& v = s.validations.back();
      std::printf(
          "validation (%d pairs): reprojection error %.2f%% -> %.2f%%, "
          "success %.1f%%\n",
          v.num_pairs, v.initial_error_percent, v.final_error_percent,
          100 * v.success_ratio);
    }
    std::printf("%s\n", ReadModelInfo(out).Brief().c_str());
    return 0;
  });
}

}  // namespace regnet
