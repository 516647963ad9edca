#pragma once

#include <memory>
#include <string>

#include "loaders/io/dataset.h"

namespace regnet {

// The plain directory format: one subdirectory per pair,
//
//   DIR/<pair>/v0.png, v1.png      RGB8
//   DIR/<pair>/v0_depth.exr, ...   v1_depth.exr: float32, one channel "Y",
//                                  camera z in metres, 0 = invalid
//   DIR/<pair>/v0_depth.png, ...   v1_depth.png: uint16 millimetres, a
//                                  convenience copy (0 = invalid or > 65.535 m)
//   DIR/<pair>/cameras.json        {"v0": {"K": 3x3, "R": 3x3, "t": 3},
//                                   "v1": {...},
//                                   "cam1_from_cam0": {"R": 3x3, "t": 3}}
//
// R, t are cam_from_world (X_cam = R X_world + t), K = [[fx, skew, cx],
// [0, fy, cy], [0, 0, 1]] in this project's continuous pixel coordinates,
// matrices as lists of rows. Doubles are printed so that they read back
// bit-identically. cam1_from_cam0 is derived (written for convenience); the
// reader checks it agrees with v0 and v1 when present.
//
// <pair> is the pair name escaped by EscapePairName: DeMoN names such as
// "group/1" become one directory "group%2F1".

// Opens a directory written by CreateDirectoryWriter (or made by hand in the
// same layout). Pairs are the subdirectories holding cameras.json (names
// starting with "." are skipped: they are writers' temporaries), in byte order
// of the unescaped pair names. ReadPair prefers v*_depth.exr and falls back to
// v*_depth.png (millimetres) only when the EXR is absent. Bad input throws
// regnet::Error naming the file.
std::unique_ptr<PairDataset> OpenDirectoryDataset(const std::string& dir);

// A writer of the directory format. Pairs go to a temporary directory beside
// `dir` that is renamed to `dir` on Commit(); each pair is itself written to a
// temporary subdirectory first, so a failed Write leaves no partial pair. `dir`
// must not exist or be an empty directory. Write is thread-safe; a pair name
// written twice is an error. Committing no pairs gives an empty directory (an
// empty shard of an array job), which OpenDirectoryDataset refuses as "no
// pairs". A view with no depth (empty Frame::depth) is written as all-invalid
// depth. `options` holds nothing the directory format uses (it is lossless).
std::unique_ptr<PairWriter> CreateDirectoryWriter(
    const std::string& dir, const WriteOptions& options = {});

// A pair name as one safe directory name: every byte outside [A-Za-z0-9_.-]
// becomes "%XX" (two upper-case hex digits), and so does a leading "." (so no
// pair name maps to ".", ".." or a hidden directory): "group/1" ->
// "group%2F1". Throws on "".
std::string EscapePairName(const std::string& name);
// The inverse of EscapePairName; "%" not followed by two hex digits stays as it
// is, so hand-made directory names read back unchanged.
std::string UnescapePairName(const std::string& directory_name);

}  // namespace regnet
