#pragma once

#include <memory>
#include <string>

#include "loaders/io/dataset.h"

namespace regnet {

// Opens a DeMoN .h5 file (layout: docs/DATA_FORMATS.md, after DeMoN's
// multivih5datareaderop). Top-level groups are scenes; names starting
// with "." are reserved and skipped. Each scene's frames/t0 attribute
// viewpoint_pairs [a0 b0 a1 b1 ...] lists its pairs (absent: [0 1]); a scene
// with one pair is named after its group, one with several pairs yields
// "<group>/<i>". A view with a `sub_views` attribute > 1 stores image and depth
// as groups of datasets "0", "1", ...: sub-view 0 is read (the camera is
// shared). Depth with depth_metric "ray_length" is converted to camera z; 0 /
// NaN / inf / negative depth becomes 0. Only metadata is read at open; ReadPair
// streams one pair. ReadPair is thread-safe: HDF5 calls run under one
// process-wide lock, WebP / LZ4 decoding outside it.
std::unique_ptr<PairDataset> OpenDemonH5Dataset(const std::string& path);

}  // namespace regnet
