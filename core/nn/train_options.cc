// The torch-free parts of core/nn/trainer.h (the pair sources and
// TrainOptions), for code outside libregnet_learned.so that prepares training.
#include "core/nn/trainer.h"
#include "core/util/check.h"

namespace regnet {

ConcatPairSource::ConcatPairSource(
    std::vector<std::unique_ptr<PairSource>> sources)
    : sources_(std::move(sources)) {}

size_t ConcatPairSource::NumPairs() const {
  size_t n = 0;
  for (const auto& s : sources_) n += s->NumPairs();
  return n;
}

ImagePair ConcatPairSource::Read(size_t index) const {
  for (const auto& s : sources_) {
    if (index < s->NumPairs()) return s->Read(index);
    index -= s->NumPairs();
  }
  REGNET_THROW() << "pair index out of range";
}

int64_t TrainOptions::TotalSteps() const {
  return stage_steps[0] + stage_steps[1] + stage_steps[2] + stage_steps[3];
}

void TrainOptions::Check() const {
  NetworkConfig::Preset(config);
  for (int64_t s : stage_steps)
    REGNET_CHECK(s >= 0) << "stage steps must be >= 0";
  REGNET_CHECK(TotalSteps() > 0) << "training needs at least one step";
  REGNET_CHECK(batch_size >= 1)
      << "batch size must be >= 1, got " << batch_size;
  REGNET_CHECK(learning_rate > 0) << "learning rate must be > 0";
  REGNET_CHECK(lm_iterations >= 1) << "lm_iterations must be >= 1";
  REGNET_CHECK(lm_lambda >= 0) << "lm_lambda must be >= 0";
  REGNET_CHECK(bootstrap_fraction >= 0 && bootstrap_fraction <= 1)
      << "bootstrap_fraction must be in [0, 1]";
  REGNET_CHECK(depth_stage_lambda >= 0) << "depth_stage_lambda must be >= 0";
  REGNET_CHECK(max_pixel_error_percent > 0)
      << "max_pixel_error_percent must be > 0";
  REGNET_CHECK(max_rotation_deg >= 0 && max_translation_ratio >= 0)
      << "distortion bounds must be >= 0";
  REGNET_CHECK(val_fraction >= 0 && val_fraction < 1)
      << "val fraction must be in [0, 1), got " << val_fraction;
  REGNET_CHECK(weight_average_decay >= 0 && weight_average_decay < 1)
      << "weight average decay must be in [0, 1), got " << weight_average_decay;
  REGNET_CHECK(max_val_pairs >= 0 && val_every >= 0 && checkpoint_every >= 0)
      << "val / checkpoint intervals must be >= 0";
  REGNET_CHECK(init_path.empty() || resume_path.empty())
      << "a run either resumes a checkpoint or starts from a model, not both";
  REGNET_CHECK(num_threads >= 1) << "threads must be >= 1";
  distributed.Check();
}

}  // namespace regnet
