#pragma once

// What a RegNet model file is, without LibTorch: its configuration, its content
// hash and the training metadata it carries. Tools print ModelInfo::Brief()
// when they load a model. The networks themselves are in
// core/regnet_model_torch.h.
//
// File format: a LibTorch serialize archive (torch::serialize::OutputArchive, a
// zip) holding the parameters and buffers of the model module under "fln.",
// "jpn." and "depth.", plus two strings: "regnet_config"
// (NetworkConfig::ToString()) and "regnet_metadata" (free "key=value" lines
// written by the trainer: data, seed, steps, ...). The hash is FNV-1a 64 of the
// file's bytes, as 16 hex digits.

#include <cstdint>
#include <string>

#include "core/nn/network_config.h"
#include "core/util/fnv1a.h"

namespace regnet {

struct ModelInfo {
  // The file it was read from (or written to).
  std::string path;
  // HashFileHex(path).
  std::string hash;
  NetworkConfig config;
  // The trainer's "key=value" lines (may be empty).
  std::string metadata;

  // "model PATH: config cpu, jacobian learned-pose, hash 0123456789abcdef".
  std::string Brief() const;
  // The value of `key` in metadata, or "" when absent.
  std::string MetadataValue(const std::string& key) const;
};

// Reads a model file's config, metadata and hash (without building the
// networks). Throws regnet::Error naming the path when it is not a RegNet
// model.
ModelInfo ReadModelInfo(const std::string& path);

}  // namespace regnet
