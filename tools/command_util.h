#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "loaders/io/dataset.h"
#include "viz/figure_output.h"

namespace regnet {

// Parses argv with `app` and runs `body`. `--help` prints the help and returns
// 0; a parse error prints CLI11's message and returns its code; a regnet::Error
// or any other exception from body becomes one line "regnet <command>: error:
// <what>" on stderr and exit code 1. Every subcommand goes through here.
int RunCommand(CLI::App& app, int argc, char** argv,
               const std::function<int()>& body);

// Parses "WxH" (positive integers) for --size; throws regnet::Error otherwise.
void ParseSize(const std::string& text, int* width, int* height);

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
