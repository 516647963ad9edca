#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "loaders/io/dataset.h"
#include "viz/figure_output.h"

namespace regnet {

// Parses argv with `app` and runs `body`. `--help` prints the help and returns
// 0; a parse error prints CLI11's message and returns its code; a regnet::Error
// or any other exception from body becomes one line "regnet <command>: error:
// <what>" on stderr and exit code 1 (std::bad_alloc says "out of memory" and
// names the size-like flags given). SIGINT and SIGTERM remove the outputs
// being written and exit with 130 and 143 (core/util/temporary_files.h).
// Every subcommand goes through here.
int RunCommand(CLI::App& app, int argc, char** argv,
               const std::function<int()>& body);

// The bounds of the integer options that several commands share. Each command
// declares those flags with the Add...Option functions below, and checks them
// with CheckInRange, so a flag accepts the same values everywhere and its
// --help says which.
struct IntRange {
  int64_t min;
  int64_t max;
};
// --jobs: pairs or images processed in parallel.
constexpr IntRange kJobsRange{1, 1024};
// --threads: CPU threads of one method, solver or network.
constexpr IntRange kThreadsRange{1, 1024};
// --iters (and --iterations): LM iterations per pyramid level.
constexpr IntRange kItersRange{0, 100000};
// --trials: distorted starts per pair; beyond this a run takes days per pair.
constexpr IntRange kTrialsRange{0, 10000};
// --pairs N of synth: pairs rendered.
constexpr IntRange kPairCountRange{1, 100000000};
// --grid: cells per landscape axis (odd, so that the ground truth is a cell).
constexpr IntRange kGridRange{3, 1001};
// --size WxH: each side at most kMaxSizeSide and at most kMaxSizePixels in all
// (a 4-level pyramid of float images of that size already takes gigabytes).
constexpr int kMaxSizeSide = 16384;
constexpr int64_t kMaxSizePixels = int64_t{1} << 26;

// Throws regnet::Error "FLAG must be in [min, max], got VALUE" unless value is
// in `range`.
void CheckInRange(const std::string& flag, int64_t value, IntRange range);

// Integer flags with their shared bounds; the help gets "an integer in [min,
// max]" appended and the default is shown.
CLI::Option* AddIntOption(CLI::App& app, const std::string& flag, int* value,
                          const std::string& help, IntRange range);
CLI::Option* AddIntOption(CLI::App& app, const std::string& flag,
                          int64_t* value, const std::string& help,
                          IntRange range);
// --seed: digits only, so that "-1" is refused instead of wrapping around to
// 2^64 - 1.
CLI::Option* AddSeedOption(CLI::App& app, uint64_t* seed,
                           const std::string& help);
// --size WxH; the command's Check() parses it with ParseSize.
CLI::Option* AddSizeOption(CLI::App& app, std::string* size,
                           const std::string& help);
// --grid: odd, in kGridRange.
CLI::Option* AddGridOption(CLI::App& app, int* grid, const std::string& help);
// Throws regnet::Error naming --grid unless it is odd and in kGridRange.
void CheckGrid(int grid);

// Parses "WxH" (positive integers, at most kMaxSizeSide per side and
// kMaxSizePixels in all) for --size; throws regnet::Error otherwise.
void ParseSize(const std::string& text, int* width, int* height);

// --force: replace existing outputs. Every command that writes a file or a
// directory declares it through here and checks its outputs with
// CheckOutputPath before any work.
void AddForceOption(CLI::App& app, bool* force);
// Throws regnet::Error naming `flag` and `path` when `path` exists (a file, or
// a directory that is not empty) and `force` is false. An empty `path` (an
// output not asked for) passes.
void CheckOutputPath(const std::string& path, const std::string& flag,
                     bool force);
// Throws regnet::Error naming `flag` unless `path` is a regular file (a FIFO
// would block the open forever). An empty `path` (an option not given) passes.
void CheckInputFile(const std::string& path, const std::string& flag);

// Parses "k/n" (1 <= k <= n) for --shard; throws regnet::Error otherwise.
struct Shard {
  int index = 1;  // k, 1-based
  int count = 1;  // n
  // True when item i (0-based) belongs to this shard: i % n == k - 1.
  bool Contains(size_t i) const {
    return static_cast<int>(i % count) == index - 1;
  }
};
Shard ParseShard(const std::string& text);

// Adds the flags of DatasetOptions (how a TUM RGB-D sequence is paired:
// --tum-stride, --tum-pairs, --tum-intrinsics) to `app`. Every command that
// reads pairs declares them through here.
void AddDatasetOptions(CLI::App& app, DatasetOptions* options);
// DatasetOptions::Check with messages that name those flags.
void CheckDatasetOptions(const DatasetOptions& options);

// True when `method` (a name or a composition "A+B") has a learned stage,
// which registers at its model's input size whatever --size says.
bool UsesModelInputSize(const std::string& method);

// The figure flags as typed: --format, --figure-size, --dpi.
struct FigureOutputFlags {
  // Comma list of png, pdf, svg.
  std::string formats = "png";
  // "17cm x 9cm", "6.5in" or "" (the figures' own pixel sizes).
  std::string size;
  // PNG resolution; 0 = 72 without --figure-size, 300 with it.
  double dpi = 0.0;

  // The options they describe; throws regnet::Error naming the flag.
  FigureOutputOptions Parse() const;
};

// Adds --format, --figure-size and --dpi to `app`. Every command that writes
// figures declares them through here.
void AddFigureOutputOptions(CLI::App& app, FigureOutputFlags* flags);

// Indices of the pairs named in `names`, in that order, or of every pair when
// `names` is empty (--pair NAME). Throws regnet::Error naming a missing pair.
std::vector<size_t> PairIndices(const PairDataset& dataset,
                                const std::vector<std::string>& names);

}  // namespace regnet
