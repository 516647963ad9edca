// Trains RegNet's networks (core/nn/trainer.h) on datasets and / or synthetic
// pairs made in memory by the synth generator.
#include "tools/train_command.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/methods/learned_library.h"
#include "core/nn/distributed.h"
#include "core/nn/network_config.h"
#include "core/nn/regnet_model.h"
#include "core/nn/trainer.h"
#include "core/util/check.h"
#include "core/util/string_util.h"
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

// A count of --stage-steps: digits only.
int64_t ParseStageSteps(const std::string& text, const std::string& list) {
  REGNET_CHECK(!text.empty() && text.size() <= 18 &&
               std::all_of(text.begin(), text.end(),
                           [](char ch) { return ch >= '0' && ch <= '9'; }))
      << "--stage-steps needs four counts S0,S1,S2,S3, got '" << list << "'";
  return std::stoll(text);
}

std::vector<uint64_t> ParseSeeds(const std::string& text) {
  std::vector<uint64_t> seeds;
  for (const std::string& t : SplitList(text)) {
    // Digits only: std::stoull would wrap "-1" around to 2^64 - 1.
    const bool digits =
        t.size() <= 19 && std::all_of(t.begin(), t.end(), [](char ch) {
          return ch >= '0' && ch <= '9';
        });
    REGNET_CHECK(digits) << "--synth-seed: '" << t
                         << "' is not a non-negative integer";
    seeds.push_back(std::stoull(t));
  }
  REGNET_CHECK(!seeds.empty()) << "--synth-seed needs at least one seed";
  return seeds;
}

// The trainer's options: options.train with the Jacobian, the schedule and the
// solver flags.
TrainOptions TrainerOptions(const TrainCommandOptions& options) {
  TrainOptions o = options.train;
  o.adaptive_fine_levels = !options.fixed_lambda_fine;
  o.detach_between_levels = !options.no_detach;
  o.jacobian_mode = ParseJacobianMode(options.jacobian);
  const int64_t steps = options.steps;
  if (steps > 0) {
    REGNET_CHECK(options.stage_steps.empty())
        << "give --steps or --stage-steps, not both";
    o.stage_steps = {steps * 4 / 10, steps * 2 / 10, steps * 2 / 10, 0};
    o.stage_steps[3] =
        steps - o.stage_steps[0] - o.stage_steps[1] - o.stage_steps[2];
  } else if (!options.stage_steps.empty()) {
    const std::vector<std::string> parts = SplitList(options.stage_steps);
    REGNET_CHECK(parts.size() == 4)
        << "--stage-steps needs four counts S0,S1,S2,S3, got '"
        << options.stage_steps << "'";
    for (int i = 0; i < 4; ++i)
      o.stage_steps[i] = ParseStageSteps(parts[i], options.stage_steps);
  }
  return o;
}

// The pair sources of the run and their description for the model's metadata.
ConcatPairSource OpenSources(const TrainCommandOptions& options,
                             std::string* description) {
  std::vector<std::unique_ptr<PairSource>> sources;
  std::ostringstream text;
  for (const std::string& path : SplitList(options.data)) {
    auto dataset = OpenDataset(path, options.dataset);
    text << (text.tellp() > 0 ? "; " : "") << path << " ("
         << dataset->NumPairs() << " pairs)";
    sources.push_back(std::make_unique<DatasetPairSource>(std::move(dataset)));
  }
  if (options.synth > 0) {
    const NetworkConfig config = NetworkConfig::Preset(options.train.config);
    SynthOptions so;
    so.width = config.input_width;
    so.height = config.input_height;
    so.motion = SynthMotionPreset::ByName(options.synth_motion);
    sources.push_back(std::make_unique<SynthPairSource>(
        options.synth, ParseSeeds(options.synth_seed), so));
    text << (text.tellp() > 0 ? "; " : "") << "synth " << options.synth
         << " pairs seed(s) " << options.synth_seed << " motion "
         << options.synth_motion << " " << so.width << "x" << so.height;
  }
  REGNET_CHECK(!sources.empty())
      << "no training data: give --data and/or --synth";
  *description = text.str();
  return ConcatPairSource(std::move(sources));
}

void PrintSummary(const TrainSummary& s, const std::string& out) {
  std::printf("trained %lld batches (%lld pairs) in %.1f s, %.2f pairs/s\n",
              static_cast<long long>(s.steps), static_cast<long long>(s.pairs),
              s.wall_seconds, s.pairs_per_second);
  if (s.all_reduce_seconds > 0) {
    std::printf("gradient all-reduce: %.2f ms per step\n",
                1e3 * s.all_reduce_seconds / std::max<int64_t>(s.steps, 1));
  }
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
  std::printf("%s\n", GetLearnedLibrary().ReadModelInfo(out).Brief().c_str());
}

// The data-parallel flags; each overrides its environment variable.
void AddDistributedOptions(CLI::App& app, DistributedOptions* d) {
  app.add_option("--world-size", d->world_size,
                 "number of ranks of a data-parallel run (default: "
                 "WORLD_SIZE, else 1)");
  app.add_option("--rank", d->rank,
                 "this process's rank in [0, world size) (default: RANK)");
  app.add_option("--local-rank", d->local_rank,
                 "this process's rank on its machine, picks cuda:N (default: "
                 "LOCAL_RANK)");
  app.add_option("--master-addr", d->master_addr,
                 "host of rank 0 (default: MASTER_ADDR)");
  app.add_option("--master-port", d->master_port,
                 "port of rank 0's rendezvous store (default: MASTER_PORT, "
                 "else 29500)");
  app.add_option("--dist-timeout", d->timeout_seconds,
                 "seconds a rank waits for the rendezvous or for the other "
                 "ranks before it ends the run with an error")
      ->capture_default_str();
}

// The environment's rendezvous (torchrun, Slurm) with the given flags on top.
DistributedOptions DistributedFromEnvironment(const CLI::App& app,
                                              const DistributedOptions& flags) {
  DistributedOptions d;
  ReadDistributedEnvironment(&d);
  auto given = [&](const char* name) { return app.count(name) > 0; };
  if (given("--world-size")) d.world_size = flags.world_size;
  if (given("--rank")) d.rank = flags.rank;
  if (given("--local-rank")) d.local_rank = flags.local_rank;
  if (given("--master-addr")) d.master_addr = flags.master_addr;
  if (given("--master-port")) d.master_port = flags.master_port;
  d.timeout_seconds = flags.timeout_seconds;
  d.Check();
  return d;
}

}  // namespace

void TrainCommandOptions::Check() const {
  REGNET_CHECK(!out.empty()) << "--out is required";
  REGNET_CHECK(!data.empty() || synth > 0)
      << "no training data: give --data and/or --synth";
  CheckInRange("--synth", synth, {0, kPairCountRange.max});
  REGNET_CHECK(steps >= 0) << "--steps must be >= 0, got " << steps;
  if (synth > 0) {
    ParseSeeds(synth_seed);
    SynthMotionPreset::ByName(synth_motion);
  }
  const TrainOptions& t = train;
  REGNET_CHECK(t.batch_size >= 1)
      << "--batch must be >= 1, got " << t.batch_size;
  REGNET_CHECK(t.learning_rate > 0)
      << "--lr must be > 0, got " << t.learning_rate;
  REGNET_CHECK(t.lm_iterations >= 1)
      << "--lm-iterations must be >= 1, got " << t.lm_iterations;
  REGNET_CHECK(t.lm_lambda >= 0)
      << "--lm-lambda must be >= 0, got " << t.lm_lambda;
  REGNET_CHECK(t.max_pixel_error_percent > 0)
      << "--max-error must be > 0, got " << t.max_pixel_error_percent;
  REGNET_CHECK(t.bootstrap_fraction >= 0 && t.bootstrap_fraction <= 1)
      << "--bootstrap must be in [0, 1], got " << t.bootstrap_fraction;
  REGNET_CHECK(t.val_fraction >= 0 && t.val_fraction < 1)
      << "--val-fraction must be in [0, 1), got " << t.val_fraction;
  REGNET_CHECK(t.max_val_pairs >= 0)
      << "--max-val-pairs must be >= 0, got " << t.max_val_pairs;
  REGNET_CHECK(t.val_every >= 0)
      << "--val-every must be >= 0, got " << t.val_every;
  REGNET_CHECK(t.checkpoint_every >= 0)
      << "--checkpoint-every must be >= 0, got " << t.checkpoint_every;
  CheckInRange("--threads", t.num_threads, kThreadsRange);
  TrainerOptions(*this).Check();
  CheckDatasetOptions(dataset);
  CheckInputFile(t.resume_path, "--resume");
  CheckInputFile(t.init_path, "--init");
  CheckOutputPath(out, "--out", force);
  // A resumed run continues its own checkpoint and appends to its log.
  if (t.resume_path.empty()) {
    CheckOutputPath(t.log_path, "--log", force);
    if (t.checkpoint_every > 0) {
      CheckOutputPath(
          t.checkpoint_path.empty() ? out + ".ckpt" : t.checkpoint_path,
          "--checkpoint", force);
    }
  }
}

TrainSummary TrainCommand(const TrainCommandOptions& options) {
  options.Check();
  TrainOptions o = TrainerOptions(options);
  ConcatPairSource source = OpenSources(options, &o.data_description);
  const DistributedOptions& d = o.distributed;
  if (!o.quiet && d.rank == 0) {
    std::fprintf(stderr,
                 "training %s (%s, jacobian %s) on %s: %lld batches of %d x "
                 "%d ranks, seed %llu, %d threads per rank\n",
                 options.out.c_str(), o.config.c_str(),
                 JacobianModeName(o.jacobian_mode), o.data_description.c_str(),
                 static_cast<long long>(o.TotalSteps()), o.batch_size,
                 d.world_size, static_cast<unsigned long long>(o.seed),
                 o.num_threads);
  }
  const TrainSummary summary =
      GetLearnedLibrary().Train(source, o, options.out);
  if (d.rank == 0) PrintSummary(summary, options.out);
  return summary;
}

int RunTrain(int argc, char** argv) {
  CLI::App app{
      "Train RegNet's networks (FLN + JPN + depth basis) through the "
      "differentiable LM, with the paper's hierarchical schedule (level 0 "
      "with the JPN, then levels 1, 2 with the numerical Jacobian, then "
      "level 3 with depth).",
      "regnet train"};
  TrainCommandOptions options;
  TrainOptions& o = options.train;
  app.add_option("--config", o.config,
                 "network configuration: paper, cpu, tiny")
      ->capture_default_str();
  app.add_option("--data", options.data,
                 "training data: DeMoN .h5 files (comma-separated)");
  app.add_option("--synth", options.synth,
                 "also train on N synthetic pairs rendered in memory at the "
                 "config's input size");
  app.add_option("--synth-seed", options.synth_seed,
                 "seed of the synthetic pairs, or a comma list of seeds "
                 "(pairs are split round robin over them)")
      ->capture_default_str();
  app.add_option("--synth-motion", options.synth_motion,
                 "motion preset of synthetic pairs")
      ->capture_default_str();
  app.add_option("--jacobian", options.jacobian,
                 "learned (RegNet, JPN), numerical (the learned-feature "
                 "model) or feature-gradient (JPN predicts df/du, df/dv)")
      ->capture_default_str();
  app.add_option("--out", options.out, "output model file (.pt)")->required();
  app.add_option("--steps", options.steps,
                 "total batches, split 40/20/20/20 % over the four stages "
                 "(default: --stage-steps)");
  app.add_option("--stage-steps", options.stage_steps,
                 "batches per stage S0,S1,S2,S3 (default 400,200,200,200)");
  app.add_option("--batch", o.batch_size, "pairs per batch")
      ->capture_default_str();
  app.add_option("--lr", o.learning_rate, "Adam learning rate")
      ->capture_default_str();
  app.add_option("--lm-iterations", o.lm_iterations, "LM iterations per level")
      ->capture_default_str();
  app.add_option("--lm-lambda", o.lm_lambda, "fixed LM damping")
      ->capture_default_str();
  app.add_flag("--fixed-lambda-fine", options.fixed_lambda_fine,
               "levels >= 1 also take every step with the fixed damping "
               "(default: they accept only steps that lower their cost)");
  app.add_flag("--no-detach", options.no_detach,
               "let the loss of a finer level train the coarser levels "
               "through the pose it starts from");
  app.add_flag("--joint-depth-stage", o.depth_stage_trains_features,
               "stage 3's monocular cost (Eq. 9) also trains the features "
               "and the JPN, as in the paper (default: only the depth "
               "network; an RGB-D pass over all levels trains the features)");
  app.add_option("--max-error", o.max_pixel_error_percent,
                 "loss: reprojection error (% of width) beyond which it grows "
                 "linearly instead of quadratically")
      ->capture_default_str();
  app.add_option("--bootstrap", o.bootstrap_fraction,
                 "fraction of each stage trained with log(L + 1)")
      ->capture_default_str();
  app.add_option("--average-decay", o.weight_average_decay,
                 "keep an exponential moving average of the weights with this "
                 "decay (0.99: about the last 100 steps) for validation and "
                 "the model file; 0 = the last weights")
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
  app.add_option("--init", o.init_path,
                 "start from this model's weights with a fresh optimiser and "
                 "the whole schedule (fine-tuning)");
  AddSeedOption(app, &o.seed,
                "seed of weights, data order, split, distortions");
  AddIntOption(app, "--threads", &o.num_threads, "LibTorch threads",
               kThreadsRange);
  app.add_option("--device", o.device, "LibTorch device")
      ->capture_default_str();
  app.add_option("--log", o.log_path, "CSV log of the training curves");
  AddDatasetOptions(app, &options.dataset);
  app.add_flag("--quiet", o.quiet, "no progress bar");
  AddForceOption(app, &options.force);
  DistributedOptions flags;
  AddDistributedOptions(app, &flags);
  return RunCommand(app, argc, argv, [&]() {
    o.distributed = DistributedFromEnvironment(app, flags);
    TrainCommand(options);
    return 0;
  });
}

}  // namespace regnet
