#pragma once

#include <memory>
#include <string>

#include "loaders/io/dataset.h"

namespace regnet {

// Writes pairs into a new DeMoN .h5 file with the datatypes of DeMoN's own
// files (docs/DATA_FORMATS.md): per pair a group /<name>/frames/t0 with
// viewpoint_pairs int32 [0 1]; per view image (int8 WebP bytes, format "webp"),
// depth (int8 raw LZ4 block of float16, format "lz4half", depth_metric
// "camera_z", extents int32 [h w]) and camera (float64[17]: fx fy skew cx cy, R
// column-major, t; format "pinhole"). All string attributes are fixed-length
// NULLPAD ASCII of the value's length, as in the real files -- except
// camera/format, which the real files store as a variable-length string: fixed
// length keeps HDF5's global heap (unchecked, and a crash in HDF5 1.10 when
// corrupt) out of the file. The file uses the HDF5 1.8 format (checksummed
// metadata; DeMoN's reader used HDF5 1.8). A view without depth is written as
// all-invalid (0) depth. Pair names become group names: '/' is replaced by '_'
// and a leading '.' (a reserved name in DeMoN files) gets a '_' prefix;
// duplicates are an error. The file is written under a temporary name and
// renamed on Commit(); an uncommitted writer removes it. Write is thread-safe
// and encodes outside the process-wide HDF5 lock; Encode (WebP, LZ4; any
// thread) and WriteEncoded (HDF5, in the caller's order) split it in two.
std::unique_ptr<PairWriter> CreateDemonH5Writer(
    const std::string& path, const WriteOptions& options = {});

// The group name CreateDemonH5Writer uses for a pair name.
std::string DemonGroupName(const std::string& pair_name);

}  // namespace regnet
