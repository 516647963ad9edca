#pragma once

#include <cstdint>
#include <string>

#include "core/nn/trainer.h"
#include "loaders/io/dataset.h"

namespace regnet {

// `regnet train --out MODEL.pt`: RegNet's networks on files and / or
// synthetic pairs.
struct TrainCommandOptions {
  // The trainer's options that flags set one to one: --config, --batch, --lr,
  // --lm-iterations, --lm-lambda, --max-error, --bootstrap, --val-fraction,
  // --max-val-pairs, --val-every, --checkpoint-every, --checkpoint, --resume,
  // --seed, --threads, --device, --log, --quiet, and the data-parallel run
  // (--world-size, --rank, --local-rank, --master-addr, --master-port,
  // --dist-timeout over WORLD_SIZE, RANK, LOCAL_RANK, MASTER_ADDR,
  // MASTER_PORT). The rest of TrainOptions comes from the fields below.
  TrainOptions train;
  // Training data (--data): datasets, comma separated.
  std::string data;
  // Also train on this many synthetic pairs rendered in memory at the
  // configuration's input size (--synth); 0 = none.
  int64_t synth = 0;
  // Seed of the synthetic pairs, or a comma list of seeds over which the
  // pairs are split round robin (--synth-seed).
  std::string synth_seed = "1";
  // Motion preset of the synthetic pairs (--synth-motion).
  std::string synth_motion = "demon";
  // learned, numerical or feature-gradient (--jacobian).
  std::string jacobian = "learned";
  // Total batches, split 40/20/20/20 % over the four stages (--steps); 0 =
  // stage_steps.
  int64_t steps = 0;
  // Batches per stage "S0,S1,S2,S3" (--stage-steps); "" = the trainer's
  // default.
  std::string stage_steps;
  // Levels >= 1 also take every step with the fixed damping
  // (--fixed-lambda-fine).
  bool fixed_lambda_fine = false;
  // Let the loss of a finer level train the coarser levels through the pose it
  // starts from (--no-detach).
  bool no_detach = false;
  // The output model file (--out).
  std::string out;
  // Replace an existing --out, --log or checkpoint (--force); without it they
  // are refused, except the checkpoint and log that a --resume run continues.
  bool force = false;
  // How TUM sequences are paired (--tum-*).
  DatasetOptions dataset;

  void Check() const;
};

// Trains the model, writes it to options.out and prints the throughput, the
// loss of every stage, the last validation and the model's summary on stdout.
TrainSummary TrainCommand(const TrainCommandOptions& options);

}  // namespace regnet
